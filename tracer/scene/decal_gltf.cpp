#include "scene/decal_gltf.h"

#include "scene/gltf_nodes.h"
#include "scene/texture_transform.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace hbig {
namespace {

using json::element;
using json::element_type;

/// tinygltf drops null, [] and {} from what it reads: they count as absent.
bool absent(const element& e)
{
    switch (e.type()) {
        case element_type::NULL_VALUE: return true;
        case element_type::ARRAY: return json::as_array(e).size() == 0;
        case element_type::OBJECT: return json::as_object(e).size() == 0;
        default: return false;
    }
}

/// ext[key] unless absent.
std::optional<element> field(const element& ext, const char* key)
{
    std::optional<element> v = json::member(ext, key);
    if (v && absent(*v)) return std::nullopt;
    return v;
}

bool is_number(const element& v)
{
    return v.is_int64() || v.is_uint64() || v.is_double();
}

/// A finite number, or the reason it is not (key names it).
std::optional<double> number(const element& v, const char* key, std::string* why)
{
    if (!is_number(v)) {
        *why = std::string(key) + " must be a number";
        return std::nullopt;
    }
    const double x = v.get_double().value_unsafe();
    if (!std::isfinite(x) || !std::isfinite(float(x))) {
        *why = std::string(key) + " is not finite";
        return std::nullopt;
    }
    return x;
}

/// An integer literal within int range (a JSON number without fraction or
/// exponent), else nullopt.
std::optional<std::int64_t> integer(const element& v)
{
    if (v.is_int64()) return v.get_int64().value_unsafe();
    if (v.is_uint64()) return std::numeric_limits<std::int64_t>::max();  // beyond any int
    return std::nullopt;
}

bool read_factor(const element& ext, glm::vec4& out, std::string* why)
{
    const std::optional<element> f = field(ext, "baseColorFactor");
    if (!f) return true;
    std::vector<element> values;
    if (f->is_array())
        for (const element x : json::as_array(*f))
            if (!absent(x)) values.push_back(x);
    if (!f->is_array() || values.size() != 4) {
        *why = "baseColorFactor must have 4 numbers";
        return false;
    }
    for (int k = 0; k < 4; ++k) {
        const std::optional<double> x = number(values[std::size_t(k)], "baseColorFactor", why);
        if (!x) return false;
        out[k] = float(*x);
    }
    return true;
}

/// roughnessFactor / metallicFactor: absent, or a finite number clamped to [0, 1].
bool read_unit(const element& ext, const char* key, std::optional<float>& out, std::string* why)
{
    const std::optional<element> v = field(ext, key);
    if (!v) return true;
    const std::optional<double> x = number(*v, key, why);
    if (!x) return false;
    out = std::clamp(float(*x), 0.0f, 1.0f);
    return true;
}

bool read_order(const element& ext, int& out, std::string* why)
{
    const std::optional<element> v = field(ext, "order");
    if (!v) return true;
    const std::optional<double> x = number(*v, "order", why);
    if (!x) return false;
    if (*x != std::floor(*x) || std::fabs(*x) > double(std::numeric_limits<int>::max())) {
        *why = "order must be an integer";
        return false;
    }
    out = int(*x);
    return true;
}

bool read_texture(const tinygltf::Model& model, const element& ext, DecalDesc& d, std::string* why)
{
    const std::optional<element> info = field(ext, "baseColorTexture");
    if (!info) return true;
    const std::optional<element> index_field = info->is_object() ? field(*info, "index") : std::nullopt;
    const std::optional<std::int64_t> index = index_field ? integer(*index_field) : std::nullopt;
    if (!index) {
        *why = "baseColorTexture needs an integer index";
        return false;
    }
    if (*index < 0 || std::uint64_t(*index) >= model.textures.size()) {
        const std::string text = index_field->is_uint64() ? std::to_string(index_field->get_uint64().value_unsafe())
                                                          : std::to_string(*index);
        *why = "baseColorTexture.index " + text + " names no texture (" + std::to_string(model.textures.size()) + " defined)";
        return false;
    }
    if (model.textures[std::size_t(*index)].source < 0) {
        *why = "baseColorTexture.index " + std::to_string(*index) + " is a texture without an image";
        return false;
    }
    if (const std::optional<element> tc = field(*info, "texCoord"))
        if (const std::optional<std::int64_t> t = integer(*tc))
            d.tex_coord = int(std::clamp<std::int64_t>(*t, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
    const std::optional<element> extensions = field(*info, "extensions");
    const std::optional<element> transform =
        extensions && extensions->is_object() ? field(*extensions, kTextureTransformExtension) : std::nullopt;
    if (transform) {
        // Rare: read as the materials' textureInfo is, through tinygltf's Value.
        TextureTransformError error;
        const std::optional<TextureTransform> t = read_texture_transform(gltf_value(*transform), &error);
        if (!t) {
            *why = std::string("baseColorTexture.extensions.") + kTextureTransformExtension + (error.field.empty() ? "" : ".") +
                   error.field + " " + error.what;
            return false;
        }
        d.decal.has_uv_transform = true;
        d.decal.uv_transform = t->matrix();
    }
    d.texture = int(*index);
    return true;
}

}  // namespace

std::optional<DecalDesc> read_decal(const tinygltf::Model& model, const element& ext, std::size_t node,
                                    std::string_view name, const glm::dmat4& world, std::string* why)
{
    if (!ext.is_object()) {
        *why = "the extension must be an object";
        return std::nullopt;
    }
    DecalDesc d;
    Decal& decal = d.decal;
    decal.node = std::uint32_t(node);
    decal.path = "nodes[" + std::to_string(node) + "]";
    decal.name = name.empty() ? decal.path : std::string(name);
    if (!read_factor(ext, decal.base_color, why) || !read_unit(ext, "roughnessFactor", decal.roughness, why) ||
        !read_unit(ext, "metallicFactor", decal.metallic, why) || !read_order(ext, decal.order, why) ||
        !read_texture(model, ext, d, why))
        return std::nullopt;
    if (std::optional<std::string> bad = set_decal_transform(decal, world)) {
        *why = *bad;
        return std::nullopt;
    }
    return d;
}

}  // namespace hbig
