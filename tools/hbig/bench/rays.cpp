// hbig bench rays: what the tracer's rays cost against Embree alone, on one
// thread, over the same rays of the atrium's path-traced frame. Camera rays
// through the pixel centres, in the renderer's 16 x 16 tiles: a bare
// rtcIntersect1 loop, rtcIntersect16 over 4 x 4 pixel packets, the tracer's
// SceneGeometry::intersect (the hit record the integrator shades: position,
// error bound, normals, UVs, colour), and the renderer's camera ray (the ray
// made from the camera, then intersect). Shadow rays of the first hits, one
// to each light in range above the surface as the integrator spawns them: a
// bare rtcOccluded1 loop, SceneGeometry::occluded ray by ray, and batched per
// shading point (Embree packets). Each figure is the median of --repeats;
// the study checks that every variant found the same hits and occluders.
// Writes PREFIX.csv and PREFIX.json.
#include "bench/frames.h"

#include <hbig/stopwatch.h>

#include "render/camera.h"
#include "render/integrator.h"
#include "lights/light_set.h"
#include "render/scene_geometry.h"

#include <embree3/rtcore.h>

#include <array>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <tuple>

namespace hbig::bench {
namespace {

struct RaysOptions : RenderStudyOptions {
    std::uint32_t lights = 65536;
    int repeats = 5;
};

/// The median over repeats of the milliseconds run() takes.
template <class F>
double timed(int repeats, F&& run)
{
    std::vector<double> ms;
    for (int r = 0; r < repeats; ++r) {
        Stopwatch clock;
        run();
        ms.push_back(clock.ms());
    }
    return median(ms);
}

/// What a camera variant found per ray: the primitive hit and the distance.
struct Found {
    std::uint32_t geom = RTC_INVALID_GEOMETRY_ID, prim = 0;
    float t = 0;
    bool operator==(const Found&) const = default;
};

/// The frame's camera rays through the pixel centres, in the renderer's tiles.
struct CameraRays {
    std::vector<glm::ivec2> pixels;  ///< tiled_pixels
    std::vector<Ray> rays;           ///< one per pixel
};

CameraRays camera_rays(const PerspectiveCamera& camera, const Frame& frame)
{
    CameraRays c;
    c.pixels = tiled_pixels(frame.width, frame.height);
    c.rays.reserve(c.pixels.size());
    for (glm::ivec2 p : c.pixels) c.rays.push_back(camera.generate(float(p.x) + 0.5f, float(p.y) + 0.5f));
    return c;
}

/// The camera variants' median times and how many rays each found as the bare loop did.
struct CameraFigures {
    double bare_ms = 0, packet_ms = 0, tracer_ms = 0, camera_ms = 0;
    std::size_t same_packets = 0, same_tracer = 0;
    std::size_t hits = 0;  ///< rays that hit
    /// The tracer's hit records, and whether each ray hit: the shadow rays start there.
    std::vector<SurfaceHit> hit_records;
    std::vector<std::uint8_t> hit;
};

/// The bare rtcIntersect1 loop over the rays: its median ms; found gets each ray's hit.
double time_rtc_intersect1(RTCScene rtc, const std::vector<Ray>& rays, int repeats, std::vector<Found>& found)
{
    RTCIntersectContext rtc_context;
    return timed(repeats, [&] {
        for (std::size_t i = 0; i < rays.size(); ++i) {
            rtcInitIntersectContext(&rtc_context);
            RTCRayHit rh = closest_hit_query(rays[i]);
            rtcIntersect1(rtc, &rtc_context, &rh);
            found[i] = {rh.hit.geomID, rh.hit.primID, rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? 0.0f : rh.ray.tfar};
        }
    });
}

/// 4 x 4 pixel packets of the tiled pixels: each lane's index into pixels,
/// -1 for none. The tiles' rows are 16 pixels, so a packet is four
/// consecutive rows' runs of four (frame edges: fewer lanes).
std::vector<std::array<std::int32_t, 16>> packet_groups(const std::vector<glm::ivec2>& pixels)
{
    std::vector<std::array<std::int32_t, 16>> g;
    std::map<std::tuple<int, int>, std::size_t> index;
    for (std::size_t i = 0; i < pixels.size(); ++i) {
        const int x = pixels[i].x, y = pixels[i].y;
        const auto key = std::tuple(y / 4, x / 4);
        auto [it, fresh] = index.try_emplace(key, g.size());
        if (fresh) {
            g.emplace_back();
            g.back().fill(-1);
        }
        g[it->second][std::size_t((y % 4) * 4 + x % 4)] = std::int32_t(i);
    }
    return g;
}

/// The rtcIntersect16 loop over the packets: its median ms; found gets each ray's hit.
double time_rtc_intersect16(RTCScene rtc, const std::vector<Ray>& rays, const std::vector<std::array<std::int32_t, 16>>& groups,
                            int repeats, std::vector<Found>& found)
{
    RTCIntersectContext rtc_context;
    return timed(repeats, [&] {
        for (const auto& group : groups) {
            rtcInitIntersectContext(&rtc_context);
            rtc_context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
            alignas(64) int valid[16];
            alignas(64) RTCRayHit16 rh;
            for (int k = 0; k < 16; ++k) {
                const std::int32_t i = group[std::size_t(k)];
                const Ray& r = rays[std::size_t(i < 0 ? group[0] : i)];
                valid[k] = i < 0 ? 0 : -1;
                rh.ray.org_x[k] = r.origin.x;
                rh.ray.org_y[k] = r.origin.y;
                rh.ray.org_z[k] = r.origin.z;
                rh.ray.dir_x[k] = r.direction.x;
                rh.ray.dir_y[k] = r.direction.y;
                rh.ray.dir_z[k] = r.direction.z;
                rh.ray.tnear[k] = 0.0f;
                rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
                rh.ray.mask[k] = ~0u;
                rh.ray.time[k] = 0.0f;
                rh.ray.flags[k] = 0;
                rh.ray.id[k] = unsigned(k);
                rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(valid, rtc, &rtc_context, &rh);
            for (int k = 0; k < 16; ++k)
                if (const std::int32_t i = group[std::size_t(k)]; i >= 0)
                    found[std::size_t(i)] = {rh.hit.geomID[k], rh.hit.primID[k],
                                             rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID ? 0.0f : rh.ray.tfar[k]};
        }
    });
}

/// Times the camera variants in turn (bare, packets, the tracer's
/// intersect, the camera's ray then intersect) and compares their hits
/// with the bare loop's.
CameraFigures measure_camera_rays(const SceneGeometry& geometry, const PerspectiveCamera& camera, const CameraRays& c, int repeats)
{
    const std::vector<Ray>& rays = c.rays;
    CameraFigures f;
    std::vector<Found> bare(rays.size()), packets(rays.size());
    f.bare_ms = time_rtc_intersect1(geometry.rtc(), rays, repeats, bare);
    const std::vector<std::array<std::int32_t, 16>> groups = packet_groups(c.pixels);
    f.packet_ms = time_rtc_intersect16(geometry.rtc(), rays, groups, repeats, packets);
    f.hit_records.resize(rays.size());
    f.hit.resize(rays.size());
    f.tracer_ms = timed(repeats, [&] {
        for (std::size_t i = 0; i < rays.size(); ++i) f.hit[i] = geometry.intersect(rays[i], f.hit_records[i], 0);
    });
    f.camera_ms = timed(repeats, [&] {
        for (std::size_t i = 0; i < rays.size(); ++i)
            f.hit[i] = geometry.intersect(camera.generate(float(c.pixels[i].x) + 0.5f, float(c.pixels[i].y) + 0.5f), f.hit_records[i], 0);
    });
    for (std::size_t i = 0; i < rays.size(); ++i) {
        f.same_packets += packets[i] == bare[i];
        f.same_tracer += (f.hit[i] != 0) == (bare[i].geom != RTC_INVALID_GEOMETRY_ID) && (!f.hit[i] || f.hit_records[i].t == bare[i].t);
        f.hits += f.hit[i];
    }
    return f;
}

/// The first hits' shadow rays: one to each light in range above the
/// surface, as the integrator spawns them, grouped by shading point.
struct ShadowRays {
    std::vector<SceneGeometry::ShadowRay> rays;
    std::vector<std::size_t> point_begin{0};  ///< point p's rays: [point_begin[p], point_begin[p + 1])
    std::size_t points() const { return point_begin.size() - 1; }
};

/// The shadow rays of the camera rays' hits towards set's lights (none without a set).
ShadowRays shadow_rays_of(const LightSet* set, const std::vector<Ray>& rays, const CameraFigures& camera)
{
    ShadowRays shadow;
    std::vector<std::uint32_t> scratch, in_range;
    for (std::size_t i = 0; i < rays.size(); ++i) {
        if (!camera.hit[i] || !set) continue;
        SurfaceHit h = camera.hit_records[i];
        if (glm::dot(h.ng, rays[i].direction) > 0.0f) h.ng = -h.ng;
        set->in_range(h.p, scratch, in_range);
        for (std::uint32_t l : in_range) {
            const glm::vec3 target = set->shading(l).position;
            if (!(glm::dot(h.ng, target - h.p) > 0.0f)) continue;
            const glm::vec3 org = offset_ray_origin(h, target - h.p);
            shadow.rays.push_back({org, target - org, kShadowEnd, RayKey(shadow.rays.size())});
        }
        shadow.point_begin.push_back(shadow.rays.size());
    }
    return shadow;
}

/// The shadow variants' median times and how many rays each found as the bare loop did.
struct ShadowFigures {
    double bare_ms = 0, one_ms = 0, batch_ms = 0;
    std::size_t same_one = 0, same_batch = 0;
    std::size_t occluded = 0;  ///< rays the bare loop found blocked
};

/// Times the shadow variants in turn (bare rtcOccluded1, the tracer's
/// occluded one by one, batched per point) and compares them with the bare loop.
ShadowFigures measure_shadow_rays(const SceneGeometry& geometry, const ShadowRays& shadow, int repeats)
{
    const std::vector<SceneGeometry::ShadowRay>& rays = shadow.rays;
    const std::vector<std::size_t>& point_begin = shadow.point_begin;
    const RTCScene rtc = geometry.rtc();
    ShadowFigures f;
    std::vector<std::uint8_t> bare_occ(rays.size()), one_occ(rays.size()), batch_occ(rays.size());
    RTCIntersectContext rtc_context;
    f.bare_ms = timed(repeats, [&] {
        for (std::size_t i = 0; i < rays.size(); ++i) {
            rtcInitIntersectContext(&rtc_context);
            const SceneGeometry::ShadowRay& s = rays[i];
            RTCRay r{s.origin.x, s.origin.y, s.origin.z, 0.0f, s.d.x, s.d.y, s.d.z, 0.0f, s.tfar, ~0u, 0u, 0u};
            rtcOccluded1(rtc, &rtc_context, &r);
            bare_occ[i] = r.tfar < 0.0f;
        }
    });
    f.one_ms = timed(repeats, [&] {
        for (std::size_t i = 0; i < rays.size(); ++i) one_occ[i] = geometry.occluded(rays[i].origin, rays[i].d, rays[i].tfar, rays[i].key);
    });
    f.batch_ms = timed(repeats, [&] {
        for (std::size_t p = 0; p + 1 < point_begin.size(); ++p)
            geometry.occluded(std::span(rays).subspan(point_begin[p], point_begin[p + 1] - point_begin[p]), batch_occ.data() + point_begin[p]);
    });
    for (std::size_t i = 0; i < rays.size(); ++i) {
        f.same_one += one_occ[i] == bare_occ[i];
        f.same_batch += batch_occ[i] == bare_occ[i];
        f.occluded += bare_occ[i];
    }
    return f;
}

/// What every row of the table shares.
struct RowContext {
    std::string machine, builder;
    std::uint32_t resolution, lights;
};

double mrays_per_s(std::size_t n, double ms) { return ms > 0 ? double(n) / ms / 1e3 : 0.0; }

void print_variant_header()
{
    std::cout << "\n" << std::left << std::setw(44) << "variant" << std::right << std::setw(10) << "rays" << std::setw(10) << "ms"
              << std::setw(10) << "Mrays/s" << std::setw(11) << "/ bare" << std::setw(12) << "same hits\n";
}

/// Adds a variant's row to the table and prints it: n rays in ms, over the
/// bare loop's base_ms, same of them found as the bare loop found them.
void report_variant(Table& table, const RowContext& row, const std::string& variant, std::size_t n, double ms, double base_ms,
                    std::size_t same)
{
    table.add({row.machine, 1, std::string(kSubject), row.builder, row.resolution, row.lights, n, variant, ms, mrays_per_s(n, ms),
               base_ms > 0 ? ms / base_ms : 0.0, n ? double(same) / double(n) : 1.0});
    std::cout << std::left << std::setw(44) << variant << std::right << std::fixed << std::setprecision(2) << std::setw(10) << n
              << std::setw(10) << ms << std::setw(10) << mrays_per_s(n, ms) << std::setw(10) << (base_ms > 0 ? ms / base_ms : 0.0) << "x"
              << std::setw(10) << std::setprecision(4) << (n ? 100.0 * double(same) / double(n) : 100.0) << "%\n";
}

/// Adds and prints the rows of every variant, camera then shadow.
void report_variants(Table& table, const RowContext& row, const CameraFigures& c, std::size_t rays, const ShadowFigures& s,
                     std::size_t shadow_rays)
{
    print_variant_header();
    report_variant(table, row, "camera: embree rtcIntersect1 (bare)", rays, c.bare_ms, c.bare_ms, rays);
    report_variant(table, row, "camera: embree rtcIntersect16, 4x4 packets", rays, c.packet_ms, c.bare_ms, c.same_packets);
    report_variant(table, row, "camera: tracer intersect (hit record)", rays, c.tracer_ms, c.bare_ms, c.same_tracer);
    report_variant(table, row, "camera: tracer ray from camera + intersect", rays, c.camera_ms, c.bare_ms, c.same_tracer);
    report_variant(table, row, "shadow: embree rtcOccluded1 (bare)", shadow_rays, s.bare_ms, s.bare_ms, shadow_rays);
    report_variant(table, row, "shadow: tracer occluded, one by one", shadow_rays, s.one_ms, s.bare_ms, s.same_one);
    report_variant(table, row, "shadow: tracer occluded, batched per point", shadow_rays, s.batch_ms, s.bare_ms, s.same_batch);
}

void print_summary(const CameraFigures& c, std::size_t rays, const ShadowRays& shadow, const ShadowFigures& s)
{
    std::cout << "  " << c.hits << " of " << rays << " camera rays hit; " << shadow.rays.size() << " shadow rays from "
              << shadow.points() << " points (" << std::setprecision(2)
              << (shadow.point_begin.size() > 1 ? double(shadow.rays.size()) / double(shadow.points()) : 0.0) << " a point), "
              << s.occluded << " occluded\n";
    std::cout << "  camera: tracer intersect / bare rtcIntersect1 " << ratio_text(c.tracer_ms, c.bare_ms)
              << "; bare rtcIntersect1 / rtcIntersect16 " << ratio_text(c.bare_ms, c.packet_ms) << "\n";
    std::cout << "  shadow: one by one / batched " << ratio_text(s.one_ms, s.batch_ms) << "; batched / bare rtcOccluded1 "
              << ratio_text(s.batch_ms, s.bare_ms) << "\n";
}

/// The JSON's context: the options, the frame, the counts and the ratios.
nlohmann::json rays_context(const RaysOptions& o, const Frame& frame, const CameraFigures& c, const ShadowRays& shadow,
                            const ShadowFigures& s)
{
    nlohmann::json context = o.context();
    context["lights"] = o.lights;
    context["frame"] = frame_json(frame);
    context["repeats"] = o.repeats;
    context["camera_hits"] = c.hits;
    context["shadow_points"] = shadow.points();
    context["shadow_occluded"] = s.occluded;
    context["ratios"] = {{"camera_tracer_over_bare", c.bare_ms > 0 ? c.tracer_ms / c.bare_ms : 0.0},
                         {"camera_bare_over_packets", c.packet_ms > 0 ? c.bare_ms / c.packet_ms : 0.0},
                         {"shadow_one_over_batched", s.batch_ms > 0 ? s.one_ms / s.batch_ms : 0.0},
                         {"shadow_batched_over_bare", s.bare_ms > 0 ? s.batch_ms / s.bare_ms : 0.0}};
    return context;
}

int run_rays(RaysOptions o)
{
    if (o.quick) {
        o.lights = 2048;
        o.repeats = 1;
    }
    const std::string machine = machine_name();
    const Frame frame = path_frame(o);
    const LoadedScene scene(scattered_scene(o.work, o.scene, o.lights, 0), o.threads());
    const SceneGeometry& geometry = scene.prepared->geometry();
    const PerspectiveCamera camera(scene.camera, frame.width, frame.height);
    const CameraRays rays = camera_rays(camera, frame);
    std::cout << "hbig bench rays: " << machine << ", one thread, " << o.lights << " lights, " << frame.width << "x" << frame.height
              << " camera rays in 16x16 tiles, median of " << o.repeats << "\n";

    const CameraFigures camera_figures = measure_camera_rays(geometry, camera, rays, o.repeats);
    // The shadow rays: the first hits' lights in range above the surface.
    const Strategies st = strategies(o);
    const EntrySets sets = build_entry_sets(scene.scene, lookup_choice(st), o.threads(), {"all", std::nullopt, false});
    const LightSet* set = sets.lights->light_set();  // the paper's: every light within its cutoff
    const ShadowRays shadow = shadow_rays_of(set, rays.rays, camera_figures);
    const ShadowFigures shadow_figures = measure_shadow_rays(geometry, shadow, o.repeats);

    Table table({"machine", "threads", "strategy", "builder", "resolution", "lights", "rays", "variant", "ms", "mrays_per_s", "over_bare",
                 "same_as_bare"});
    const std::string builder = set && set->entries().lookup() ? set->entries().lookup()->stats().backend : "cpu";
    report_variants(table, {machine, builder, st.hbig.resolution, o.lights}, camera_figures, rays.rays.size(), shadow_figures,
                    shadow.rays.size());
    print_summary(camera_figures, rays.rays.size(), shadow, shadow_figures);
    Output out(o);
    out.write(table, rays_context(o, frame, camera_figures, shadow, shadow_figures));
    // The variants must agree: the tracer and the batches exactly (packets
    // may round a hit distance differently, so they are only reported).
    if (camera_figures.same_tracer != rays.rays.size() || shadow_figures.same_one != shadow.rays.size() ||
        shadow_figures.same_batch != shadow.rays.size()) {
        std::cerr << "hbig bench rays: the tracer's hits or occlusion differ from Embree's alone\n";
        return 1;
    }
    return 0;
}

}  // namespace

void add_rays_study(CLI::App* cmd, int& status)
{
    RaysOptions& o = study_options(cmd, status, &run_rays);
    add_render_study_options(cmd, o, {LookupOptionSet::Build | LookupOptionSet::Resolution});
    cmd->add_option("--lights", o.lights, "Scattered lights")->capture_default_str();
    cmd->add_option("--repeats", o.repeats, "Timed passes over the rays (the median is reported)")->capture_default_str()->check(CLI::Range(1, 1000));
}

}  // namespace hbig::bench
