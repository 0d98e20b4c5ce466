// Helpers of the decal suites: a diffuse plane y = 0 seen from straight
// above, decal nodes lying on it, rendering in-process with chosen light
// and decal strategies, and reading a pixel's world point. Temporary
// folders and running hbig come from the tracer suites' helpers.
#pragma once

#include "tracer_util.h"

#include "render/renderer.h"
#include "scenegen/decals.h"

#include <glm/glm.hpp>

#include <tiny_gltf.h>

#include <filesystem>
#include <string>
#include <vector>

namespace hbig::test {

/// The whole file as bytes.
std::string read_file(const std::filesystem::path& file);

inline constexpr float kPlaneHalf = 10.0f;          ///< the plane spans [-10, 10]^2 in x, z
inline constexpr glm::vec3 kPlaneColor{0.5f};       ///< its base colour

inline constexpr float kCeilingHeight = 12.0f;

/// The plane (normals up), a camera 8 m above the origin looking straight
/// down (image right = +x, image down = +z) and one point light 4 m up;
/// with ceiling, a second plane at kCeilingHeight (out of view).
tinygltf::Model plane_model(bool ceiling = false);

/// A decal lying on the plane: centre (x, 0, z), half-size s in x and z,
/// half-depth d along y; local +Z = world +Y (facing the plane) unless
/// flipped; local +Y = world -Z (so image row 0 lies towards +z).
glm::mat4 plane_decal(float x, float z, float s, float d = 0.5f, bool flipped = false);

/// A 2x2 texture, nearest filtered: first row red, green; second blue, white.
int add_quadrant_texture(tinygltf::Model& model);

struct DecalRenderRequest {
    std::string lights = "brute", decals = "brute";
    int size = 48;  ///< square image
    int spp = 1;
    bool jitter = false;  ///< false: one sample through each pixel centre
    int max_depth = 0;
    bool gpu = false;  ///< HBIG built on the GPU (falls back to the CPU)
    Toggle sort = Toggle::Auto, hierarchy = Toggle::Auto;
    std::uint32_t resolution = 512;
    std::uint64_t seed = 0;
};
RenderImage render_decals(const std::filesystem::path& file, const DecalRenderRequest& request);

/// The points of the plane y = 0 seen through each pixel's centre, row-major.
std::vector<glm::vec3> plane_points(const std::filesystem::path& file, int size);

/// Albedo of pixel (x, y).
glm::vec3 albedo(const RenderImage& image, int x, int y);

}  // namespace hbig::test
