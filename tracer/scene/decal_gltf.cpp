#include "scene/decal_gltf.h"

#include "scene/texture_transform.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hbig {
namespace {

/// A finite number at obj[key], or the reason it is not.
std::optional<double> number(const tinygltf::Value& v, const char* key, std::string* why)
{
    if (!v.IsNumber()) {
        *why = std::string(key) + " must be a number";
        return std::nullopt;
    }
    const double x = v.GetNumberAsDouble();
    if (!std::isfinite(x) || !std::isfinite(float(x))) {
        *why = std::string(key) + " is not finite";
        return std::nullopt;
    }
    return x;
}

bool read_factor(const tinygltf::Value& ext, glm::vec4& out, std::string* why)
{
    if (!ext.Has("baseColorFactor")) return true;
    const tinygltf::Value& f = ext.Get("baseColorFactor");
    if (!f.IsArray() || f.ArrayLen() != 4) {
        *why = "baseColorFactor must have 4 numbers";
        return false;
    }
    for (int k = 0; k < 4; ++k) {
        const std::optional<double> x = number(f.Get(k), "baseColorFactor", why);
        if (!x) return false;
        out[k] = float(*x);
    }
    return true;
}

/// roughnessFactor / metallicFactor: absent, or a finite number clamped to [0, 1].
bool read_unit(const tinygltf::Value& ext, const char* key, std::optional<float>& out, std::string* why)
{
    if (!ext.Has(key)) return true;
    const std::optional<double> x = number(ext.Get(key), key, why);
    if (!x) return false;
    out = std::clamp(float(*x), 0.0f, 1.0f);
    return true;
}

bool read_order(const tinygltf::Value& ext, int& out, std::string* why)
{
    if (!ext.Has("order")) return true;
    const std::optional<double> x = number(ext.Get("order"), "order", why);
    if (!x) return false;
    if (*x != std::floor(*x) || std::fabs(*x) > double(std::numeric_limits<int>::max())) {
        *why = "order must be an integer";
        return false;
    }
    out = int(*x);
    return true;
}

bool read_texture(const tinygltf::Model& model, const tinygltf::Value& ext, DecalDesc& d, std::string* why)
{
    if (!ext.Has("baseColorTexture")) return true;
    const tinygltf::Value& info = ext.Get("baseColorTexture");
    if (!info.IsObject() || !info.Has("index") || !info.Get("index").IsInt()) {
        *why = "baseColorTexture needs an integer index";
        return false;
    }
    const int index = info.Get("index").GetNumberAsInt();
    if (index < 0 || std::size_t(index) >= model.textures.size()) {
        *why = "baseColorTexture.index " + std::to_string(index) + " names no texture (" + std::to_string(model.textures.size()) +
               " defined)";
        return false;
    }
    if (model.textures[std::size_t(index)].source < 0) {
        *why = "baseColorTexture.index " + std::to_string(index) + " is a texture without an image";
        return false;
    }
    if (info.Has("texCoord") && info.Get("texCoord").IsInt()) d.tex_coord = info.Get("texCoord").GetNumberAsInt();
    if (info.Has("extensions") && info.Get("extensions").IsObject() && info.Get("extensions").Has(kTextureTransformExtension)) {
        TextureTransformError error;
        const std::optional<TextureTransform> t = read_texture_transform(info.Get("extensions").Get(kTextureTransformExtension), &error);
        if (!t) {
            *why = std::string("baseColorTexture.extensions.") + kTextureTransformExtension + (error.field.empty() ? "" : ".") +
                   error.field + " " + error.what;
            return false;
        }
        d.decal.has_uv_transform = true;
        d.decal.uv_transform = t->matrix();
    }
    d.texture = index;
    return true;
}

}  // namespace

std::optional<DecalDesc> read_decal(const tinygltf::Model& model, const tinygltf::Value& ext, std::size_t node,
                                    std::string_view name, const glm::dmat4& world, std::string* why)
{
    if (!ext.IsObject()) {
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
