// scene/texture_transform.h - the KHR_texture_transform extension of a glTF
// textureInfo: offset, rotation, scale and a texCoord override, combined as
// the extension says into T * R * S acting on (u, v, 1):
//
//   T = [1 0 ox; 0 1 oy; 0 0 1], R = [c s 0; -s c 0; 0 0 1], S = diag(sx, sy, 1)
//
// with c = cos(rotation), s = sin(rotation) (rows as written).
#pragma once

#include <tiny_gltf.h>

#include <glm/glm.hpp>

#include <optional>
#include <string>

namespace hbig {

/// The extension's name.
inline constexpr const char* kTextureTransformExtension = "KHR_texture_transform";

struct TextureTransform {
    glm::vec2 offset{0.0f}, scale{1.0f};
    float rotation = 0.0f;  ///< radians, counter-clockwise in UV space
    int tex_coord = -1;     ///< the override; -1: none (the textureInfo's own applies)
    /// T * R * S.
    glm::mat3 matrix() const;
};

/// A malformed field: which one (relative to the extension object, e.g.
/// "offset") and what is wrong with it.
struct TextureTransformError {
    std::string field, what;
};

/// Reads the extension object ext. offset and scale must be arrays of two
/// finite numbers, rotation a finite number, texCoord a non-negative
/// integer; absent fields take their defaults. Returns the first malformed
/// field in *error (and nullopt) otherwise.
std::optional<TextureTransform> read_texture_transform(const tinygltf::Value& ext, TextureTransformError* error);

}  // namespace hbig
