// render/renderer.h - the image: tiles rendered in parallel (TBB), each
// pixel a pure function of (scene, options, seed), so the result is the same
// for any thread count, tile order or exact lookup strategy (DESIGN.md §7).
#pragma once

#include "render/integrator.h"

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace hbig {

/// A pixel rectangle [x0, x1) x [y0, y1) of the full frame.
struct PixelBounds {
    int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    int width() const { return x1 - x0; }
    int height() const { return y1 - y0; }
};

struct RenderSettings {
    int width = 640, height = 360;  ///< the full frame (a quilt: all its views)
    /// A quilt of view_cols x view_rows views, each (width / view_cols) x
    /// (height / view_rows) pixels, tiled row-major from the top-left.
    int view_cols = 1, view_rows = 1;
    PixelBounds bounds;             ///< empty: the full frame
    int spp = 16;
    std::uint64_t seed = 0;
    unsigned threads = 0;  ///< 0: all cores
    bool jitter = true;    ///< false: every sample through the pixel centre
    IntegratorSettings integrator;
    /// Called now and then with the fraction done (from a worker thread,
    /// never concurrently).
    std::function<void(double)> progress;
};

/// The rendered window, one float array per layer, row-major.
struct RenderImage {
    int full_width = 0, full_height = 0;
    PixelBounds bounds;
    std::vector<float> rgba;              ///< 4 per pixel; alpha = fraction of samples that hit
    std::vector<float> albedo, normal;    ///< 3 per pixel, averaged over hitting samples
    std::vector<float> depth;             ///< averaged over hitting samples; +inf where none hit
    std::vector<float> candidates, in_range;  ///< averaged over samples
    /// Decals applied / dropped by a lossy lookup at the first hit, averaged
    /// over samples; empty when the scene has no decals.
    std::vector<float> decals, decals_dropped;
};

struct RenderCounters {
    PathCounters paths;
    std::uint64_t camera_rays = 0;
};

/// Renders one view; throws nothing but std::bad_alloc.
RenderImage render_image(const Scene& scene, const SceneGeometry& geometry, const LightSet& lights,
                         const PerspectiveCamera& camera, const RenderSettings& settings, RenderCounters& counters);

/// Renders a quilt: views holds view_cols x view_rows cameras (row-major,
/// e.g. from quilt_cameras), each made for one view's frame; width and
/// height are multiples of view_cols and view_rows. The random streams are
/// keyed by the pixel's place in the whole quilt.
RenderImage render_image(const Scene& scene, const SceneGeometry& geometry, const LightSet& lights,
                         std::span<const PerspectiveCamera> views, const RenderSettings& settings, RenderCounters& counters);

}  // namespace hbig
