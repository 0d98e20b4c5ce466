// scenegen/scenes.h - the built-in scenes and light scattering (`hbig scene`).
// Every generator is deterministic: the same arguments give the same bytes.
#pragma once

#include "scene/scene.h"

#include <tiny_gltf.h>

#include <cstdint>

namespace hbig {

/// A Sponza-like atrium, about 30 x 18 x 13 m (x along the nave, y up):
/// floor, two storeys of arched colonnades along both long sides, side-aisle
/// walls, end walls, hanging cloths, an open roof, a camera looking down the
/// nave; more than 100,000 triangles; no lights.
tinygltf::Model make_atrium();

/// A 1 m Cornell box (open front, red left, green right, two blocks), a
/// camera and one point light under the ceiling.
tinygltf::Model make_cornell();

/// Adds n coloured point lights (no range: their radius follows the cutoff
/// rule) at random points of the scene's open space (inside: five of the six
/// axis rays hit geometry; at least min(0.25 m, 2% of the diagonal) from any
/// surface), with a seed. Their
/// intensity is chosen so that a point of the open space is reached by
/// about `reach` lights on average; ranged: each carries that radius as its
/// glTF range. Throws SceneError if the scene has no
/// geometry or no open space is found.
void scatter_lights(tinygltf::Model& model, const Scene& scene, std::uint32_t n, std::uint64_t seed, float reach, float cutoff,
                    bool ranged = false);

/// What `hbig scene animate` adds (animate_scene).
struct ShotOptions {
    float seconds = 8.0f;          ///< the shot's length (every path closes over it)
    float drift = 0.8f;            ///< metres a point light drifts from its place, at most about
    float decal_drift = 0.2f;      ///< metres a decal slides in its plane, about (0: decals stay)
    std::uint32_t spots = 16;      ///< new spot lights sweeping from above
    float spot_intensity = 30.0f;  ///< W/sr (written as candela)
    float sweep = 0.6f;            ///< radians a spot swings each way
    float dolly = 6.0f, pan = 0.25f;  ///< the first camera's move: metres along its view, radians about up
    std::uint64_t seed = 1;
};

/// Adds the animation "shot" to model (scene: its loaded rest pose): every
/// point light drifts on a smooth closed path (CUBICSPLINE translation, a
/// key each 0.5 s, tangents the path's derivative), `spots` new spot lights
/// high in the scene sweep about horizontal axes (LINEAR rotation, a key
/// each 0.25 s), every HBIG_decal node slides in its own plane (CUBICSPLINE
/// translation; a matrix node turned into TRS first), and the first camera
/// dollies and pans (CUBICSPLINE, eased). Frame 0 is the rest pose (up to
/// that matrix-to-TRS rounding). Returns how many lights and decals it animates.
std::size_t animate_scene(tinygltf::Model& model, const Scene& scene, const ShotOptions& options);

/// A colour of hue h in [0, 1) and saturation s (max component 1).
glm::vec3 hue_color(float h, float s);

/// Adds n HBIG_decal nodes (and four project-made textures, embedded) on
/// the scene's surfaces, with a seed: stacks of 6 decals around
/// area-weighted points, aligned to the surface normal, with random size
/// (0.3-1.2% of the scene's diagonal), rotation, colour, alpha, texture
/// (or none), order (0-3) and sometimes roughness (scenegen/decal_scatter.cpp).
/// Throws SceneError if the scene has no surface.
void scatter_decals(tinygltf::Model& model, const Scene& scene, std::uint32_t n, std::uint64_t seed);

}  // namespace hbig
