#include "output/render_stats.h"

#include <cstdlib>
#include <fstream>

#include "output/exr_output.h"

namespace hbig {

namespace {

/// This process's peak resident memory so far, MiB (VmHWM in
/// /proc/self/status: its own address space since exec, unlike
/// getrusage's maxrss, which starts from its parent's size at exec); 0
/// where there is none.
double peak_memory_mib()
{
    std::ifstream in("/proc/self/status");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("VmHWM:", 0) == 0) return std::strtod(line.c_str() + 6, nullptr) / 1024.0;  // kB
    return 0;
}

nlohmann::json phases(const LookupStats& s)
{
    return {{"sort", s.phases.sort_ms}, {"ranges", s.phases.ranges_ms}, {"bitmask", s.phases.bitmask_ms}, {"hierarchy", s.phases.hierarchy_ms}};
}

}  // namespace

nlohmann::json render_stats(const RenderJob& job, const RenderResult& r)
{
    const Frame& f = job.frame;
    const PathCounters& c = r.counters.paths;
    const std::optional<LookupStats>& ls = r.lights.stats;
    const std::optional<LookupStats>& ds = r.decals.stats;
    // Per shading point, counting at least one (a frame that hit nothing has 0s).
    const double shading = double(std::max<std::uint64_t>(c.shading_points, 1));
    nlohmann::json j;
    j["scene"] = job.scene_file.empty() ? r.scene : job.scene_file.string();
    j["width"] = f.full_width();
    j["height"] = f.full_height();
    j["views"] = {f.view_cols, f.view_rows};
    j["view_offset"] = f.view_offset;
    j["shadows"] = job.integrator.shadows;
    j["shade_candidates"] = job.light_sampling.shade_candidates;
    j["window"] = {r.image.bounds.x0, r.image.bounds.x1, r.image.bounds.y0, r.image.bounds.y1};
    j["spp"] = f.spp;
    j["threads"] = job.threads;
    j["seed"] = f.seed;
    j["strategy"] = r.lights.strategy;
    j["build"] = ls ? ls->backend : "none";
    j["light_sampling"] = r.light_sampling;
    j["light_samples"] = r.light_samples;
    j["light_cutoff"] = r.light_cutoff;
    j["light_units"] = light_units_name(r.light_units);
    j["unbiased"] = r.unbiased;
    if (!r.unbiased) j["bias"] = r.bias;
    j["max_depth"] = job.integrator.max_depth;
    j["triangles"] = r.triangles;
    j["lights"] = r.lights_in_scene;
    j["directional_lights"] = r.directional_lights;
    j["environment"] = r.environment.empty() ? "none" : r.environment;
    j["light_entries"] = r.lights.entries;
    j["lights_culled"] = r.lights.culled;
    j["lookup_bytes"] = ls ? ls->memory_bytes : 0;
    j["time_ms"] = {{"load", r.times.load}, {"bvh", r.times.bvh}, {"lights_build", r.times.lights}, {"render", r.times.render},
                    {"total", r.times.total}};
    j["cpu_time_ms"] = {{"render", r.times.render_cpu}};
    if (r.counters.light_passes > 0) {
        // A per-pass sampler's rebuilds between passes, inside the render's time.
        j["light_passes"] = r.counters.light_passes;
        j["time_ms"]["light_pass_builds"] = r.counters.light_pass_ms;
    }
    if (ls) j["lookup_phases_ms"] = phases(*ls);
    j["decals"] = r.decals_in_scene;
    j["decal_strategy"] = r.decals.strategy;
    if (r.decals_in_scene) {
        j["decal_entries"] = r.decals.entries;
        j["decals_culled"] = r.decals.culled;
        j["decal_build"] = ds ? ds->backend : "none";
        j["decal_lookup_bytes"] = ds ? ds->memory_bytes : 0;
        j["time_ms"]["decals_build"] = r.times.decals;
        j["time_ms"]["decals_prepare"] = r.decals.prepare_ms;
        j["time_ms"]["decals_lookup_build"] = r.decals.structure_ms;
        if (ds) {
            j["decal_lookup_phases_ms"] = phases(*ds);
            j["decal_lookup_phases_ms"]["build"] = ds->build_ms;
        }
        j["decal_candidates_per_shading_point"] = double(c.decal_candidates) / shading;
        j["decals_applied_per_shading_point"] = double(c.decals_applied) / shading;
        j["decals_dropped"] = c.decals_dropped;
    }
    j["camera_rays"] = r.counters.camera_rays;
    j["shading_points"] = c.shading_points;
    j["shadow_rays"] = c.shadow_rays;
    j["candidates_per_shading_point"] = double(c.candidates) / shading;
    j["in_range_per_shading_point"] = double(c.in_range) / shading;
    j["light_lookups_reused"] = double(c.lookups_reused) / shading;  // the previous point's cell: its candidates kept
    if (const FrameProfile& p = c.profile; p.total > 0) {
        // Shares of the path tracing time (--profile), every thread's.
        const double t = double(p.total);
        j["profile_share"] = {{"rays", double(p.rays) / t},       {"light_lookup", double(p.lookup) / t},
                              {"decals", double(p.decals) / t},   {"shadow_rays", double(p.shadows) / t},
                              {"shading", double(p.shading()) / t}};
    }
    if (const double peak = peak_memory_mib(); peak > 0) j["peak_memory_mib"] = peak;
    return j;
}

}  // namespace hbig
