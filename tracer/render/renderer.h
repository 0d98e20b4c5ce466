// render/renderer.h - the image: tiles rendered in parallel (TBB), each
// pixel a pure function of (scene, options, seed), so the result is the same
// for any thread count, tile order or exact lookup strategy (DESIGN.md §7).
#pragma once

#include "render/image.h"
#include "render/integrator.h"
#include "render/job.h"

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

namespace hbig {

/// The renderer's tiles are kRenderTile x kRenderTile pixels (from the
/// crop's corner); each is rendered by one thread, its pixels row by row.
inline constexpr int kRenderTile = 16;

struct RenderCounters {
    PathCounters paths;
    std::uint64_t camera_rays = 0;
    /// A per-pass light sampler's passes (LightSampler::make_pass) and the
    /// wall time of making them, ms: the rebuilds between the passes.
    std::uint32_t light_passes = 0;
    double light_pass_ms = 0;
    std::optional<LookupStats> light_pass_stats;  ///< the last pass's (LightPass::lookup_stats)
};

/// Renders job.frame (its window of the whole quilt; every view when the
/// window is empty) with job.integrator's settings on job.threads, calling
/// job.progress now and then (from a worker thread, never concurrently).
/// views holds job.frame's view_cols x view_rows cameras (row-major, e.g.
/// from quilt_cameras), each made for one view's frame. The random streams
/// are keyed by the pixel's place in the whole quilt. Throws nothing but
/// std::bad_alloc. The job's scene, lookups and sampling are not read: the
/// caller built them into scene, geometry and sources.
RenderImage render_image(const Scene& scene, const SceneGeometry& geometry, const ShadingSources& sources,
                         std::span<const PerspectiveCamera> views, const RenderJob& job, RenderCounters& counters);

/// The same for a frame of one view.
RenderImage render_image(const Scene& scene, const SceneGeometry& geometry, const ShadingSources& sources,
                         const PerspectiveCamera& camera, const RenderJob& job, RenderCounters& counters);

}  // namespace hbig
