#include "scene/texture_transform.h"

#include <cmath>
#include <limits>

namespace hbig {
namespace {

bool finite_number(const tinygltf::Value& v, float* out)
{
    if (!v.IsNumber()) return false;
    const double x = v.GetNumberAsDouble();
    if (!std::isfinite(x) || !std::isfinite(float(x))) return false;
    *out = float(x);
    return true;
}

bool pair(const tinygltf::Value& v, glm::vec2* out)
{
    if (!v.IsArray() || v.ArrayLen() != 2) return false;
    for (int k = 0; k < 2; ++k)
        if (!finite_number(v.Get(k), &(*out)[k])) return false;
    return true;
}

}  // namespace

glm::mat3 TextureTransform::matrix() const
{
    const float c = std::cos(rotation), s = std::sin(rotation);
    // glm is column-major: each mat3 below is written column by column.
    const glm::mat3 t(1, 0, 0, 0, 1, 0, offset.x, offset.y, 1);
    const glm::mat3 r(c, -s, 0, s, c, 0, 0, 0, 1);
    const glm::mat3 sc(scale.x, 0, 0, 0, scale.y, 0, 0, 0, 1);
    return t * r * sc;
}

std::optional<TextureTransform> read_texture_transform(const tinygltf::Value& ext, TextureTransformError* error)
{
    if (!ext.IsObject()) {
        *error = {"", "must be an object"};
        return std::nullopt;
    }
    TextureTransform out;
    if (ext.Has("offset") && !pair(ext.Get("offset"), &out.offset)) {
        *error = {"offset", "must be an array of 2 finite numbers"};
        return std::nullopt;
    }
    if (ext.Has("scale") && !pair(ext.Get("scale"), &out.scale)) {
        *error = {"scale", "must be an array of 2 finite numbers"};
        return std::nullopt;
    }
    if (ext.Has("rotation") && !finite_number(ext.Get("rotation"), &out.rotation)) {
        *error = {"rotation", "must be a finite number"};
        return std::nullopt;
    }
    if (ext.Has("texCoord")) {
        const tinygltf::Value& v = ext.Get("texCoord");
        const double x = v.IsNumber() ? v.GetNumberAsDouble() : -1.0;
        if (!(x >= 0 && x == std::floor(x) && x <= double(std::numeric_limits<int>::max()))) {
            *error = {"texCoord", "must be a non-negative integer"};
            return std::nullopt;
        }
        out.tex_coord = int(x);
    }
    return out;
}

}  // namespace hbig
