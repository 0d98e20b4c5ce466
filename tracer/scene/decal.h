// scene/decal.h - one projected decal (DESIGN.md §6, the HBIG_decal
// extension): the node's world transform applied to the cube [-1, 1]^3,
// projected along the node's local -Z onto surfaces that face it.
//
// A decal *applies* at a surface point p with (view-facing) normal n when p
// lies in its closed oriented box (local coordinates in [-1, 1]^3, and in
// its world box) and n . (local +Z in world) > 0. Its UV there is
// local (x, y) * 0.5 + 0.5, read as a glTF texture coordinate (v = 0 is the
// image's first row, which therefore lies along local y = -1).
#pragma once

#include <hbig/types.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <string>

namespace hbig {

/// The glTF node extension that makes a node a decal.
inline constexpr const char* kDecalExtension = "HBIG_decal";

struct Decal {
    std::string name;        ///< the node's name, or its path
    std::string path;        ///< e.g. "nodes[7]"
    std::uint32_t node = 0;  ///< glTF node index: ties of `order` blend in node order
    int order = 0;           ///< blend order, ascending
    glm::mat4 world_to_local{1.0f};        ///< inverse of the node's world transform
    glm::vec3 projector_axis{0, 0, 1};     ///< unit world direction of local +Z
    glm::vec4 base_color{1.0f};            ///< baseColorFactor (linear RGBA)
    int base_color_texture = -1;           ///< index into Scene::textures (sRGB decoded), -1: none
    /// The texture's KHR_texture_transform (T * R * S on (u, v, 1)), applied to the decal UV.
    bool has_uv_transform = false;
    glm::mat3 uv_transform{1.0f};
    std::optional<float> roughness, metallic;  ///< replace the surface's value where set
    /// World box of the oriented box, rounded outwards to float: computed
    /// once at load time, the lookup's entry.
    Box bounds{};

    /// p in the decal's local frame (float arithmetic, the same for every strategy).
    glm::vec3 to_local(glm::vec3 p) const { return glm::vec3(world_to_local * glm::vec4(p, 1.0f)); }
    /// True when a local point lies in the closed cube [-1, 1]^3 (NaN never does).
    static bool inside(glm::vec3 l)
    {
        return l.x >= -1.0f && l.x <= 1.0f && l.y >= -1.0f && l.y <= 1.0f && l.z >= -1.0f && l.z <= 1.0f;
    }
    /// True when a surface with unit normal n faces the projector.
    bool faces(glm::vec3 n) const { return glm::dot(n, projector_axis) > 0.0f; }
    /// The decal UV of a local point.
    static glm::vec2 uv(glm::vec3 l) { return glm::vec2(l.x, l.y) * 0.5f + 0.5f; }
};

/// Fills the geometric part of d (world_to_local, projector_axis, bounds)
/// from the node's world transform. Returns a reason (for a warning) when
/// the transform is singular, non-finite or its box exceeds float range;
/// d is then unchanged.
std::optional<std::string> set_decal_transform(Decal& d, const glm::dmat4& world);

}  // namespace hbig
