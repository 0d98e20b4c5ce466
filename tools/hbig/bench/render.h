// bench/render.h - what the rendering studies of `hbig bench` (lights,
// decals, ablation, error) share: scenes made once and cached in a work
// folder, one in-process render of a scene with a given lookup strategy and
// frame, and image errors against a reference. Everything is measured in
// this process, side by side, on the same loaded scene and Embree BVH.
#pragma once

#include "render/session.h"

#include <filesystem>
#include <memory>
#include <string>

namespace hbig::bench {

/// The scene file `base` with `lights` scattered lights and `decals`
/// scattered decals (seed 1), made once under work and reused; base empty:
/// the built-in atrium (also made once); ranged: the lights carry their
/// radius as glTF range. Returns its path.
std::filesystem::path scattered_scene(const std::filesystem::path& work, const std::filesystem::path& base, std::uint32_t lights,
                                      std::uint32_t decals, bool ranged = false);

/// A scene loaded once, with its BVH (render/session.h) and camera (the
/// first, or one that frames it).
struct LoadedScene {
    explicit LoadedScene(const std::filesystem::path& file, unsigned threads);
    LoadedScene(Scene loaded, unsigned threads);
    std::shared_ptr<const PreparedScene> prepared;
    const Scene& scene;
    Camera camera;
};

/// s moved by offset on every axis, in float as a scene file would hold it:
/// vertices, lights and cameras (not decals: s must have none).
Scene translated(const Scene& s, float offset);

/// The frame of a study: one view or a quilt, and the integrator's options.
struct Frame {
    int width = 320, height = 180;  ///< of one view
    int cols = 1, rows = 1;         ///< quilt views
    float offset = 0.1f;
    int spp = 1;
    std::uint64_t seed = 0;
    IntegratorSettings integrator;
    /// The paper's method unless a study says otherwise (the figures are `all`'s).
    LightSamplingChoice light_sampling{"all", std::nullopt, false};
    unsigned threads = 2;
};

/// A multi-view frame as the paper's forward case: direct light at the first
/// hit, no shadow rays, every candidate shaded.
Frame multiview_frame(int view_width, int view_height, int cols, int rows, unsigned threads);

/// The lookups to build and their options.
struct Strategies {
    std::string lights = "hbig", decals;  ///< decals empty: no decal lookup (none is built)
    Backend backend = Backend::Cpu;
    std::string vk_device;  ///< Vulkan device of GPU builds (empty: HBIG_VK_DEVICE, else the first)
    BuildOptions hbig;      ///< resolution, sort, hierarchy (bounds are the scene's)
    std::optional<float> cutoff = 5.0f / 256.0f;  ///< none: the light sampler's own choice
    int build_repeats = 3;  ///< builds timed (median) before the one rendered with
    /// Points whose light lookups (the raw query, one thread) are timed
    /// apart from the render; nullptr: none.
    const std::vector<glm::vec3>* query_points = nullptr;
};

struct RenderRun {
    RenderImage image;
    RenderCounters counters;
    double lights_build_ms = 0, decals_build_ms = 0, render_ms = 0;
    double query_ms = 0;  ///< the raw light queries of Strategies::query_points
    LookupStats lights_stats, decals_stats;
    std::size_t light_entries = 0, decal_entries = 0;
    float light_cutoff = 0;  ///< the one the light sampler used
    double candidates_per_point() const;
    double in_range_per_point() const;
    double decal_candidates_per_point() const;
    double decals_applied_per_point() const;
};

/// The first hits of the frame's camera rays through pixel centres (every view).
std::vector<glm::vec3> first_hits(const LoadedScene& s, const Frame& frame);

/// What the session builds for these strategies: lights and decals specs,
/// builder, Vulkan device, HBIG options and the light cutoff.
LookupChoice lookup_choice(const Strategies& strategies);

/// The pixels of a width x height frame in the order the renderer visits
/// them: its kRenderTile x kRenderTile tiles row by row, each tile's pixels
/// row by row.
std::vector<glm::ivec2> tiled_pixels(int width, int height);

/// The shading points of a path-traced frame as the tracer visits them at
/// depth 1, one sample through each pixel centre: the renderer's tiles in
/// order, each pixel's first hit followed by the hit of one cosine-sampled
/// bounce from it (seeded; the tracer's own bounce follows its BSDF).
std::vector<glm::vec3> renderer_points(const LoadedScene& s, const Frame& frame);

/// Builds the strategies over s (timed, build_repeats times) and renders
/// frame once through the render session.
RenderRun render_with(const LoadedScene& s, const Strategies& strategies, const Frame& frame);

/// The beauty's difference to a reference of the same size.
struct ImageError {
    double differing_fraction = 0;  ///< pixels with any RGB difference
    double rmse = 0;                ///< over RGB values
    bool identical = false;         ///< every layer equal, bit for bit
};
ImageError image_error(const RenderImage& image, const RenderImage& reference);

}  // namespace hbig::bench
