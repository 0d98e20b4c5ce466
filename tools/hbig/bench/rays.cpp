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
    const RTCScene rtc = geometry.rtc();
    const PerspectiveCamera camera(scene.camera, frame.width, frame.height);
    const std::vector<glm::ivec2> pixels = tiled_pixels(frame.width, frame.height);
    std::vector<Ray> rays;
    rays.reserve(pixels.size());
    for (glm::ivec2 p : pixels) rays.push_back(camera.generate(float(p.x) + 0.5f, float(p.y) + 0.5f));
    std::cout << "hbig bench rays: " << machine << ", one thread, " << o.lights << " lights, " << frame.width << "x" << frame.height
              << " camera rays in 16x16 tiles, median of " << o.repeats << "\n";

    // --- camera rays ---
    std::vector<Found> bare(rays.size()), packets(rays.size());
    RTCIntersectContext rtc_context;
    const double bare_ms = timed(o.repeats, [&] {
        for (std::size_t i = 0; i < rays.size(); ++i) {
            rtcInitIntersectContext(&rtc_context);
            RTCRayHit rh = closest_hit_query(rays[i]);
            rtcIntersect1(rtc, &rtc_context, &rh);
            bare[i] = {rh.hit.geomID, rh.hit.primID, rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? 0.0f : rh.ray.tfar};
        }
    });
    // 4 x 4 pixel packets: the tiles' rows are 16 pixels, so a packet is
    // four consecutive rows' runs of four (frame edges: fewer lanes).
    const std::vector<std::array<std::int32_t, 16>> groups = [&] {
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
    }();
    const double packet_ms = timed(o.repeats, [&] {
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
                    packets[std::size_t(i)] = {rh.hit.geomID[k], rh.hit.primID[k],
                                               rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID ? 0.0f : rh.ray.tfar[k]};
        }
    });
    std::vector<SurfaceHit> hits(rays.size());
    std::vector<std::uint8_t> hit(rays.size());
    const double tracer_ms = timed(o.repeats, [&] {
        for (std::size_t i = 0; i < rays.size(); ++i) hit[i] = geometry.intersect(rays[i], hits[i], 0);
    });
    const double camera_ms = timed(o.repeats, [&] {
        for (std::size_t i = 0; i < rays.size(); ++i)
            hit[i] = geometry.intersect(camera.generate(float(pixels[i].x) + 0.5f, float(pixels[i].y) + 0.5f), hits[i], 0);
    });
    std::size_t same_packets = 0, same_tracer = 0, camera_hits = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
        same_packets += packets[i] == bare[i];
        same_tracer += (hit[i] != 0) == (bare[i].geom != RTC_INVALID_GEOMETRY_ID) && (!hit[i] || hits[i].t == bare[i].t);
        camera_hits += hit[i];
    }

    // --- shadow rays: the first hits' lights in range above the surface ---
    const Strategies st = strategies(o);
    const EntrySets sets = build_entry_sets(scene.scene, lookup_choice(st), o.threads());
    const LightSet* set = sets.lights->light_set();  // the default sampler's
    std::vector<SceneGeometry::ShadowRay> shadow;
    std::vector<std::size_t> point_begin{0};
    {
        std::vector<std::uint32_t> scratch, in_range;
        for (std::size_t i = 0; i < rays.size(); ++i) {
            if (!hit[i] || !set) continue;
            SurfaceHit h = hits[i];
            if (glm::dot(h.ng, rays[i].direction) > 0.0f) h.ng = -h.ng;
            set->in_range(h.p, scratch, in_range);
            for (std::uint32_t l : in_range) {
                const glm::vec3 target = set->shading(l).position;
                if (!(glm::dot(h.ng, target - h.p) > 0.0f)) continue;
                const glm::vec3 org = offset_ray_origin(h, target - h.p);
                shadow.push_back({org, target - org, kShadowEnd, RayKey(shadow.size())});
            }
            point_begin.push_back(shadow.size());
        }
    }
    std::vector<std::uint8_t> bare_occ(shadow.size()), one_occ(shadow.size()), batch_occ(shadow.size());
    const double shadow_bare_ms = timed(o.repeats, [&] {
        for (std::size_t i = 0; i < shadow.size(); ++i) {
            rtcInitIntersectContext(&rtc_context);
            const SceneGeometry::ShadowRay& s = shadow[i];
            RTCRay r{s.origin.x, s.origin.y, s.origin.z, 0.0f, s.d.x, s.d.y, s.d.z, 0.0f, s.tfar, ~0u, 0u, 0u};
            rtcOccluded1(rtc, &rtc_context, &r);
            bare_occ[i] = r.tfar < 0.0f;
        }
    });
    const double shadow_one_ms = timed(o.repeats, [&] {
        for (std::size_t i = 0; i < shadow.size(); ++i) one_occ[i] = geometry.occluded(shadow[i].origin, shadow[i].d, shadow[i].tfar, shadow[i].key);
    });
    const double shadow_batch_ms = timed(o.repeats, [&] {
        for (std::size_t p = 0; p + 1 < point_begin.size(); ++p)
            geometry.occluded(std::span(shadow).subspan(point_begin[p], point_begin[p + 1] - point_begin[p]), batch_occ.data() + point_begin[p]);
    });
    std::size_t same_one = 0, same_batch = 0, occluded = 0;
    for (std::size_t i = 0; i < shadow.size(); ++i) {
        same_one += one_occ[i] == bare_occ[i];
        same_batch += batch_occ[i] == bare_occ[i];
        occluded += bare_occ[i];
    }

    Table table({"machine", "threads", "strategy", "builder", "resolution", "lights", "rays", "variant", "ms", "mrays_per_s", "over_bare",
                 "same_as_bare"});
    const auto mrays = [](std::size_t n, double ms) { return ms > 0 ? double(n) / ms / 1e3 : 0.0; };
    const std::string builder = set && set->entries().lookup() ? set->entries().lookup()->stats().backend : "cpu";
    std::cout << "\n" << std::left << std::setw(44) << "variant" << std::right << std::setw(10) << "rays" << std::setw(10) << "ms"
              << std::setw(10) << "Mrays/s" << std::setw(11) << "/ bare" << std::setw(12) << "same hits\n";
    const auto row = [&](const std::string& variant, std::size_t n, double ms, double base_ms, std::size_t same) {
        table.add({machine, 1, std::string(kSubject), builder, st.hbig.resolution, o.lights, n, variant, ms, mrays(n, ms),
                   base_ms > 0 ? ms / base_ms : 0.0, n ? double(same) / double(n) : 1.0});
        std::cout << std::left << std::setw(44) << variant << std::right << std::fixed << std::setprecision(2) << std::setw(10) << n
                  << std::setw(10) << ms << std::setw(10) << mrays(n, ms) << std::setw(10) << (base_ms > 0 ? ms / base_ms : 0.0) << "x"
                  << std::setw(10) << std::setprecision(4) << (n ? 100.0 * double(same) / double(n) : 100.0) << "%\n";
    };
    row("camera: embree rtcIntersect1 (bare)", rays.size(), bare_ms, bare_ms, rays.size());
    row("camera: embree rtcIntersect16, 4x4 packets", rays.size(), packet_ms, bare_ms, same_packets);
    row("camera: tracer intersect (hit record)", rays.size(), tracer_ms, bare_ms, same_tracer);
    row("camera: tracer ray from camera + intersect", rays.size(), camera_ms, bare_ms, same_tracer);
    row("shadow: embree rtcOccluded1 (bare)", shadow.size(), shadow_bare_ms, shadow_bare_ms, shadow.size());
    row("shadow: tracer occluded, one by one", shadow.size(), shadow_one_ms, shadow_bare_ms, same_one);
    row("shadow: tracer occluded, batched per point", shadow.size(), shadow_batch_ms, shadow_bare_ms, same_batch);
    std::cout << "  " << camera_hits << " of " << rays.size() << " camera rays hit; " << shadow.size() << " shadow rays from "
              << point_begin.size() - 1 << " points (" << std::setprecision(2)
              << (point_begin.size() > 1 ? double(shadow.size()) / double(point_begin.size() - 1) : 0.0) << " a point), "
              << occluded << " occluded\n";
    std::cout << "  camera: tracer intersect / bare rtcIntersect1 " << ratio_text(tracer_ms, bare_ms) << "; bare rtcIntersect1 / rtcIntersect16 "
              << ratio_text(bare_ms, packet_ms) << "\n";
    std::cout << "  shadow: one by one / batched " << ratio_text(shadow_one_ms, shadow_batch_ms) << "; batched / bare rtcOccluded1 "
              << ratio_text(shadow_batch_ms, shadow_bare_ms) << "\n";

    nlohmann::json context = o.context();
    context["lights"] = o.lights;
    context["frame"] = frame_json(frame);
    context["repeats"] = o.repeats;
    context["camera_hits"] = camera_hits;
    context["shadow_points"] = point_begin.size() - 1;
    context["shadow_occluded"] = occluded;
    context["ratios"] = {{"camera_tracer_over_bare", bare_ms > 0 ? tracer_ms / bare_ms : 0.0},
                         {"camera_bare_over_packets", packet_ms > 0 ? bare_ms / packet_ms : 0.0},
                         {"shadow_one_over_batched", shadow_batch_ms > 0 ? shadow_one_ms / shadow_batch_ms : 0.0},
                         {"shadow_batched_over_bare", shadow_bare_ms > 0 ? shadow_batch_ms / shadow_bare_ms : 0.0}};
    Output out(o);
    out.write(table, context);
    // The variants must agree: the tracer and the batches exactly (packets
    // may round a hit distance differently, so they are only reported).
    if (same_tracer != rays.size() || same_one != shadow.size() || same_batch != shadow.size()) {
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
