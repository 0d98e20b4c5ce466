#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <hbig/stopwatch.h>

#include <atomic>
#include <cassert>
#include <limits>
#include <mutex>

namespace hbig {
namespace {

constexpr int kTile = kRenderTile;

struct Accumulator {
    glm::vec3 radiance{0.0f}, albedo{0.0f}, normal{0.0f}, sun{0.0f}, environment{0.0f};
    double depth = 0;
    std::uint32_t hits = 0;
    std::uint64_t candidates = 0, in_range = 0;
    std::uint64_t decals = 0, decals_dropped = 0;
};

}  // namespace

RenderImage render_image(const Scene& scene, const SceneGeometry& geometry, const ShadingSources& sources,
                         const PerspectiveCamera& camera, const RenderJob& job, RenderCounters& counters)
{
    assert(job.frame.view_cols == 1 && job.frame.view_rows == 1);
    return render_image(scene, geometry, sources, std::span<const PerspectiveCamera>(&camera, 1), job, counters);
}

RenderImage render_image(const Scene& scene, const SceneGeometry& geometry, const ShadingSources& sources,
                         std::span<const PerspectiveCamera> views, const RenderJob& job, RenderCounters& counters)
{
    const Frame& frame = job.frame;
    const int view_w = frame.width, view_h = frame.height, width = frame.full_width();
    assert(views.size() == std::size_t(frame.view_cols) * std::size_t(frame.view_rows));
    RenderImage img;
    img.full_width = width;
    img.full_height = frame.full_height();
    img.bounds = frame.window.width() > 0 ? frame.window : PixelBounds{0, width, 0, frame.full_height()};
    const PixelBounds b = img.bounds;
    const std::size_t pixels = std::size_t(b.width()) * std::size_t(b.height());
    img.rgba.assign(pixels * 4, 0.0f);
    img.albedo.assign(pixels * 3, 0.0f);
    img.normal.assign(pixels * 3, 0.0f);
    img.depth.assign(pixels, 0.0f);
    img.candidates.assign(pixels, 0.0f);
    img.in_range.assign(pixels, 0.0f);
    if (sources.decals) {
        img.decals.assign(pixels, 0.0f);
        img.decals_dropped.assign(pixels, 0.0f);
    }
    if (!scene.directional_lights.empty()) img.sun.assign(pixels * 3, 0.0f);
    if (sources.environment) img.environment.assign(pixels * 3, 0.0f);

    const Integrator integrator(scene, geometry, sources, job.integrator);
    counters = RenderCounters{};
    const int tiles_x = (b.width() + kTile - 1) / kTile, tiles_y = (b.height() + kTile - 1) / kTile;
    const int tiles = tiles_x * tiles_y;
    std::atomic<int> done{0};
    std::mutex progress_mutex;

    // A per-pass light sampler (one whose structures change from pass to
    // pass) gets the frame pass by pass: every pixel's sample s, then s + 1,
    // each pass's state made before it; its pixels' sums wait in partial
    // between passes. Any other renders every sample of a pixel at once. A
    // pixel adds its samples in the same order either way.
    const LightSampler* sampler = sources.lights;
    const bool by_pass = sampler && sampler->per_pass();
    const int group = by_pass ? 1 : frame.spp;
    const int groups = (frame.spp + group - 1) / group;
    std::vector<Accumulator> partial(by_pass ? pixels : 0);

    // One scratch per thread, kept across its tiles: no allocation per tile,
    // and the candidate caches stay warm (they are exact whatever they hold).
    // Counters likewise: a tile's, added to its thread's, summed once at the end.
    tbb::enumerable_thread_specific<PathScratch> scratches;
    tbb::enumerable_thread_specific<PathCounters> thread_counters;
    const auto render_tile = [&](int tile, int s0, int s1, const LightPass* pass) {
        PathScratch& scratch = scratches.local();
        PathCounters pc;  // on this thread's stack: no cache line shared with another thread's counters
        const std::uint64_t hits_before = scratch.lights.cache_hits();
        const int tx = tile % tiles_x, ty = tile / tiles_x;
        for (int y = b.y0 + ty * kTile; y < std::min(b.y1, b.y0 + (ty + 1) * kTile); ++y)
            for (int x = b.x0 + tx * kTile; x < std::min(b.x1, b.x0 + (tx + 1) * kTile); ++x) {
                // The pixel key is its place in the full frame: crops render the same pixels.
                const std::uint64_t key = std::uint64_t(y) * std::uint64_t(width) + std::uint64_t(x);
                const int vc = x / view_w, vr = y / view_h;
                const PerspectiveCamera& camera = views[std::size_t(vr) * std::size_t(frame.view_cols) + std::size_t(vc)];
                const float fx = float(x - vc * view_w), fy = float(y - vr * view_h);
                const std::size_t i = std::size_t(y - b.y0) * std::size_t(b.width()) + std::size_t(x - b.x0);
                Accumulator acc = by_pass ? partial[i] : Accumulator{};
                for (int s = s0; s < s1; ++s) {
                    Rng rng(frame.seed, key, std::uint32_t(s), 0);
                    const float jx = frame.jitter ? rng.uniform() : 0.5f, jy = frame.jitter ? rng.uniform() : 0.5f;
                    const Ray ray = camera.generate(fx + jx, fy + jy);
                    const PathSample ps = integrator.trace(ray, camera, {frame.seed, key, std::uint32_t(s), pass}, scratch, pc);
                    acc.radiance += ps.radiance;
                    acc.candidates += ps.candidates;
                    acc.in_range += ps.in_range;
                    acc.decals += ps.decals;
                    acc.decals_dropped += ps.decals_dropped;
                    acc.sun += ps.sun;
                    acc.environment += ps.environment;
                    if (ps.hit) {
                        ++acc.hits;
                        acc.albedo += ps.albedo;
                        acc.normal += ps.normal;
                        acc.depth += double(ps.depth);
                    }
                }
                if (s1 < frame.spp) {
                    partial[i] = acc;
                    continue;
                }
                const float inv = 1.0f / float(frame.spp);
                const float inv_hits = acc.hits ? 1.0f / float(acc.hits) : 0.0f;
                for (int c = 0; c < 3; ++c) {
                    img.rgba[i * 4 + std::size_t(c)] = acc.radiance[c] * inv;
                    img.albedo[i * 3 + std::size_t(c)] = acc.albedo[c] * inv_hits;
                    img.normal[i * 3 + std::size_t(c)] = acc.normal[c] * inv_hits;
                    if (!img.sun.empty()) img.sun[i * 3 + std::size_t(c)] = acc.sun[c] * inv;
                    if (!img.environment.empty()) img.environment[i * 3 + std::size_t(c)] = acc.environment[c] * inv;
                }
                img.rgba[i * 4 + 3] = float(acc.hits) * inv;
                img.depth[i] = acc.hits ? float(acc.depth / double(acc.hits)) : std::numeric_limits<float>::infinity();
                img.candidates[i] = float(acc.candidates) * inv;
                img.in_range[i] = float(acc.in_range) * inv;
                if (!img.decals.empty()) {
                    img.decals[i] = float(acc.decals) * inv;
                    img.decals_dropped[i] = float(acc.decals_dropped) * inv;
                }
            }
        pc.lookups_reused += scratch.lights.cache_hits() - hits_before;
        thread_counters.local() += pc;
        const int d = ++done;
        if (job.progress) {
            std::lock_guard<std::mutex> lock(progress_mutex);
            job.progress(double(d) / double(tiles * groups));
        }
    };

    tbb::task_arena arena(job.threads ? int(job.threads) : tbb::task_arena::automatic);
    for (int s0 = 0; s0 < frame.spp; s0 += group) {
        const int s1 = std::min(frame.spp, s0 + group);
        std::unique_ptr<const LightPass> pass;
        if (by_pass) {
            const Stopwatch clock;
            arena.execute([&] { pass = sampler->make_pass(frame.seed, std::uint32_t(s0)); });
            counters.light_pass_ms += clock.ms();
            ++counters.light_passes;
            if (pass) counters.light_pass_stats = pass->lookup_stats();
        }
        arena.execute([&] {
            tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& r) {
                for (int t = r.begin(); t != r.end(); ++t) render_tile(t, s0, s1, pass.get());
            });
        });
    }
    for (const PathCounters& pc : thread_counters) counters.paths += pc;
    counters.camera_rays = std::uint64_t(pixels) * std::uint64_t(frame.spp);
    return img;
}

}  // namespace hbig
