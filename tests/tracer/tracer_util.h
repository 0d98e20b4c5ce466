// Helpers of the tracer suites: temporary folders, running the hbig
// program, small glTF files, and rendering a file in-process.
#pragma once

#include "render/camera.h"
#include "render/session.h"
#include "scenegen/mesh_builder.h"
#include "util/image_io.h"

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace hbig::test {

/// A fresh, empty folder under HBIG_TEST_TMP named after the running test.
std::filesystem::path fresh_dir();

/// Runs `hbig args...`; returns the exit status, stderr in *err.
int run_hbig(const std::string& args, std::string* err = nullptr);

void write_text(const std::filesystem::path& file, const std::string& text);
void write_bytes(const std::filesystem::path& file, const std::vector<unsigned char>& bytes);

/// Writes a width x height image of channels interleaved values (format
/// from the file's extension, through util/image_io.h); false, with
/// OpenImageIO's reason in *why, when it fails.
bool write_test_image(const std::filesystem::path& file, int width, int height, int channels, PixelFormat format, const void* data,
                      std::string* why = nullptr);

/// Appends bytes of float data to the model's buffer 0 as a new buffer view
/// and an accessor of type (TINYGLTF_TYPE_VEC2, ...) and count; its index.
int add_float_accessor(tinygltf::Model& m, const void* data, std::size_t bytes, int type, std::size_t count);

/// Base64 of bytes (for data: URIs).
std::string base64(const std::vector<unsigned char>& bytes);

/// A GLB container around json and bin (padded as the format wants).
std::vector<unsigned char> make_glb(const std::string& json, const std::vector<unsigned char>& bin);

/// Renders file in-process through the render session with the given light
/// strategy (CPU build; decals, if any, through hbig).
struct RenderRequest {
    std::string strategy = "brute";
    Frame frame;
    IntegratorSettings integrator;
    unsigned threads = 0;
    LightSamplingChoice sampling{"all", std::nullopt, false};  ///< the light sampler and its options (the tests' default: the paper's)
    std::optional<float> cutoff = 5.0f / 256.0f;  ///< none: the light sampler's own
    std::uint32_t resolution = 512;
    bool sort_on = false, hierarchy_on = false;
};
RenderJob render_job(const std::filesystem::path& file, const RenderRequest& request);
RenderImage render_file(const std::filesystem::path& file, const RenderRequest& request);

/// Mean of the red channel over the image.
double mean_red(const RenderImage& img);
/// RMSE over the RGB channels.
double rmse(const RenderImage& a, const RenderImage& b);
/// A grey diffuse plane y = 0 of 40 x 40 under n lights (points and spots
/// facing down, no range) at heights 0.5 to 4, a camera looking down at it;
/// written to dir/lit_plane.glb, whose path it returns.
std::filesystem::path lit_plane(const std::filesystem::path& dir, int n);
/// 32 x 32 at the pixel centres, direct light only, no cutoff, hbig.
RenderRequest plane_request();

/// A Cornell box with 2,048 scattered lights (plus its own), written to
/// dir/many.glb; returns that path.
std::filesystem::path many_lights_scene(const std::filesystem::path& dir);
/// The shipped Cornell box with 512 scattered lights (seed 3) that carry
/// their radius as glTF range, written to dir/ranged.glb; returns that path.
std::filesystem::path ranged_lights_scene(const std::filesystem::path& dir);

/// Every layer of a equals b's, bit for bit (what names the case).
void expect_same_image(const RenderImage& a, const RenderImage& b, const std::string& what);

/// Count of files in dir (to check that nothing partial was left).
std::size_t file_count(const std::filesystem::path& dir);

/// Calls fn(x, y, ray, p) for every pixel centre of a size x size view of
/// camera whose ray meets the plane y = 0 at p with |p.x| and |p.z| at most
/// half_extent (the closed-form plane tests).
template <class Fn>
void for_each_plane_pixel(const PerspectiveCamera& camera, int size, float half_extent, Fn&& fn)
{
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const Ray ray = camera.generate(float(x) + 0.5f, float(y) + 0.5f);
            if (ray.direction.y >= 0) continue;
            const glm::vec3 p = ray.origin + ray.direction * (-ray.origin.y / ray.direction.y);
            if (std::fabs(p.x) > half_extent || std::fabs(p.z) > half_extent) continue;
            fn(x, y, ray, p);
        }
}

}  // namespace hbig::test
