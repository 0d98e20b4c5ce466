// render/renderer.h - the image: tiles rendered in parallel (TBB), each
// pixel a pure function of (scene, options, seed), so the result is the same
// for any thread count, tile order or exact lookup strategy (DESIGN.md §7).
#pragma once

#include "render/image.h"
#include "render/integrator.h"

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace hbig {

/// The renderer's tiles are kRenderTile x kRenderTile pixels (from the
/// crop's corner); each is rendered by one thread, its pixels row by row.
inline constexpr int kRenderTile = 16;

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

struct RenderCounters {
    PathCounters paths;
    std::uint64_t camera_rays = 0;
};

/// Renders one view; throws nothing but std::bad_alloc.
RenderImage render_image(const Scene& scene, const SceneGeometry& geometry, const ShadingSources& sources,
                         const PerspectiveCamera& camera, const RenderSettings& settings, RenderCounters& counters);

/// Renders a quilt: views holds view_cols x view_rows cameras (row-major,
/// e.g. from quilt_cameras), each made for one view's frame; width and
/// height are multiples of view_cols and view_rows. The random streams are
/// keyed by the pixel's place in the whole quilt.
RenderImage render_image(const Scene& scene, const SceneGeometry& geometry, const ShadingSources& sources,
                         std::span<const PerspectiveCamera> views, const RenderSettings& settings, RenderCounters& counters);

}  // namespace hbig
