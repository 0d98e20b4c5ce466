// hbig bench dynamic: the paper's argument (a structure cheap enough to
// rebuild every frame) measured in a shot. The atrium with N scattered
// lights is animated (hbig scene animate: every light drifts, spots sweep,
// the camera moves); for each frame of the sequence the lights' boxes (the
// cutoff radius of `all`, as the lookups of the render see them) are rebuilt
// by every light structure, side by side: the HBIG on the CPU into its own
// storage (Grid::rebuild), the HBIG on the GPU into its grid with the
// builder's buffers kept (GpuBuilder::build), grid:32 and Embree's BVH (each
// into its own arrays and Embree scene, Lookup::rebuild, as a sequence's
// frames rebuild them); beside them the frame's render
// time with the default options, and the totals over the sequence. Each
// frame's rebuilt HBIGs (CPU and GPU) must equal a fresh CPU build word for
// word (the study exits 1 otherwise). Then the meshes: the plain scene's
// every vertex moved each frame, the Embree scene updated as a sequence
// updates it, made anew, and refitted (study_meshes). Writes
// PREFIX.csv, PREFIX.json, PREFIX_rebuild.png (per frame, the largest count)
// and PREFIX_sequence.png (the sequence's rebuild total per count).
#include "bench/frames.h"
#include "bench/study.h"

#include "lights/light_set.h"
#include "lookup/registry.h"
#include "render/session.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/scenes.h"

#include "embree/embree.h"
#include "render/scene_geometry.h"
#include "shading/rng.h"

#include <hbig/gpu.h>
#include <hbig/stopwatch.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>

namespace hbig::bench {
namespace {

struct DynamicOptions : RenderStudyOptions {
    std::vector<std::uint32_t> counts{4096, 65536};
    int frames = 12;
    double fps = 24.0;
};

/// The scattered atrium with n lights and n decals, animated; made once under work.
std::filesystem::path shot_scene(const DynamicOptions& o, std::uint32_t n)
{
    const std::filesystem::path lit = scattered_scene(o.work, o.scene, n, n);
    const std::filesystem::path shot = lit.parent_path() / (lit.stem().string() + "_shot.glb");
    if (std::filesystem::exists(shot)) return shot;
    tinygltf::Model model = load_gltf_model(lit);
    animate_scene(model, load_scene(lit), ShotOptions{});
    write_gltf_model(model, shot);
    return shot;
}

/// A scene's meshes in one Embree scene of the given qualities (the scene's,
/// and each geometry's: RTC_BUILD_QUALITY_REFIT under a LOW scene is Embree's
/// refit of each mesh's BVH when only its vertices change).
EmbreeScene mesh_scene(const EmbreeDevice& device, const Scene& scene, RTCBuildQuality scene_quality, RTCBuildQuality geometry_quality)
{
    EmbreeScene rtc(rtcNewScene(device.get()));
    rtcSetSceneFlags(rtc.get(), RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(rtc.get(), scene_quality);
    for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
        const TriangleMesh& mesh = scene.meshes[m];
        EmbreeGeometry g(rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
        rtcSetGeometryBuildQuality(g.get(), geometry_quality);
        void* v = rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, sizeof(glm::vec3), mesh.positions.size());
        void* i = rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, sizeof(glm::uvec3), mesh.triangles.size());
        std::memcpy(v, mesh.positions.data(), mesh.positions.size() * sizeof(glm::vec3));
        std::memcpy(i, mesh.triangles.data(), mesh.triangles.size() * sizeof(glm::uvec3));
        rtcCommitGeometry(g.get());
        rtcAttachGeometryByID(rtc.get(), g.get(), unsigned(m));
    }
    rtcCommitScene(rtc.get());
    device.check("Embree scene build");
    return rtc;
}

/// Every mesh's vertices written into rtc's buffers and the scene recommitted.
void rewrite_vertices(const EmbreeDevice& device, RTCScene rtc, const Scene& scene)
{
    for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
        RTCGeometry g = rtcGetGeometry(rtc, unsigned(m));
        std::memcpy(rtcGetGeometryBufferData(g, RTC_BUFFER_TYPE_VERTEX, 0), scene.meshes[m].positions.data(),
                    scene.meshes[m].positions.size() * sizeof(glm::vec3));
        rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
        rtcCommitGeometry(g);
    }
    rtcCommitScene(rtc);
    device.check("Embree scene update");
}

/// Wall time of closest-hit queries for rays, ms (the cost of a BVH's quality).
double trace_ms(RTCScene rtc, const std::vector<Ray>& rays, unsigned threads)
{
    Stopwatch clock;
    tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : int(threads));
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            for (std::size_t k = r.begin(); k != r.end(); ++k) {
                RTCRayHit rh = closest_hit_query(rays[k]);
                rtcIntersect1(rtc, &context, &rh);
            }
        });
    });
    return clock.ms();
}

/// Deformed meshes: the scene's every vertex moved each frame (a travelling
/// wave of 1e-3 of the scene's size), and the Embree scene updated three
/// ways: the vertices rewritten and each mesh's BVH rebuilt at the render's
/// quality (what a sequence does, PreparedScene::update), a whole new
/// Embree scene, and a refit (a two-level LOW scene whose meshes refit).
/// The refit's cost is paid in tracing: rays are traced against each.
void study_meshes(const DynamicOptions& o, unsigned threads, const std::string& machine, Table& table, Ratios& ratios)
{
    std::filesystem::path base = o.scene;
    if (base.empty()) {  // the atrium, as scattered_scene makes it
        base = std::filesystem::path(o.work) / "atrium.glb";
        if (!std::filesystem::exists(base)) write_gltf_model(make_atrium(), base);
    }
    const Scene rest = load_scene(base);
    std::size_t vertices = 0;
    for (const TriangleMesh& m : rest.meshes) vertices += m.positions.size();
    const glm::vec3 lo{rest.bounds.lo.x, rest.bounds.lo.y, rest.bounds.lo.z};
    const glm::vec3 size = glm::vec3{rest.bounds.hi.x, rest.bounds.hi.y, rest.bounds.hi.z} - lo;
    const float amplitude = 1e-3f * std::max({size.x, size.y, size.z});
    const auto pose = [&](int f) {
        Scene s = rest;
        for (TriangleMesh& m : s.meshes)
            for (glm::vec3& p : m.positions) p.y += amplitude * std::sin(0.7f * p.x + 0.5f * p.z + 0.6f * float(f));
        return s;
    };
    // Rays from inside the scene's box in every direction (a fixed sequence).
    std::vector<Ray> rays(std::size_t(1) << 19);
    Rng rng(7, 0, 0, 0);
    for (Ray& r : rays) {
        r.origin = lo + size * glm::vec3(rng.uniform(), rng.uniform(), rng.uniform());
        const float z = 2.0f * rng.uniform() - 1.0f, phi = 6.2831853f * rng.uniform(), s = std::sqrt(std::max(0.0f, 1.0f - z * z));
        r.direction = {s * std::cos(phi), s * std::sin(phi), z};
    }
    const EmbreeDevice device(threads);
    PreparedScene prepared(pose(0), threads);
    EmbreeScene refit = mesh_scene(device, pose(0), RTC_BUILD_QUALITY_LOW, RTC_BUILD_QUALITY_REFIT);
    std::map<std::string, std::vector<double>> ms;
    std::cout << "meshes: " << rest.meshes.size() << " meshes, " << vertices << " vertices, every vertex moving\n"
              << std::left << std::setw(8) << "frame" << std::right << std::setw(14) << "rebuild ms" << std::setw(14) << "fresh ms"
              << std::setw(14) << "refit ms" << std::setw(16) << "trace ms" << std::setw(16) << "trace refit ms" << "\n";
    for (int f = 1; f <= o.frames; ++f) {
        Scene next = pose(f);
        Stopwatch clock;
        {
            EmbreeScene fresh = mesh_scene(device, next, RTC_BUILD_QUALITY_HIGH, RTC_BUILD_QUALITY_MEDIUM);
            ms["fresh"].push_back(clock.ms());
        }
        clock.restart();
        rewrite_vertices(device, refit.get(), next);
        ms["refit"].push_back(clock.ms());
        const PreparedScene::Update u = prepared.update(std::move(next), false);
        ms["rebuild"].push_back(u.ms);
        ms["trace"].push_back(trace_ms(prepared.geometry().rtc(), rays, threads));
        ms["trace refit"].push_back(trace_ms(refit.get(), rays, threads));
        std::cout << std::left << std::setw(8) << f << std::right << std::fixed << std::setprecision(2) << std::setw(14)
                  << ms["rebuild"].back() << std::setw(14) << ms["fresh"].back() << std::setw(14) << ms["refit"].back() << std::setw(16)
                  << ms["trace"].back() << std::setw(16) << ms["trace refit"].back() << "\n";
        for (const char* k : {"rebuild", "fresh", "refit", "trace", "trace refit"})
            table.add({machine, threads, 0u, "meshes", vertices, f, k, "cpu", rest.meshes.size(), ms[k].back(), 0.0, 0.0, true});
    }
    ratios.add(vertices, "meshes: new Embree scene / update (meshes rebuilt)", median(ms["fresh"]) / median(ms["rebuild"]));
    ratios.add(vertices, "meshes: refit / update (meshes rebuilt)", median(ms["refit"]) / median(ms["rebuild"]));
    ratios.add(vertices, "meshes: tracing, refit scene / rebuilt scene",
               median(ms["trace refit"]) / median(ms["trace"]));
    std::cout << "\n";
}

int run_dynamic(DynamicOptions o)
{
    if (o.quick) {
        o.counts = {256, 1024};
        o.frames = 3;
    }
    const std::string machine = machine_name();
    const unsigned threads = o.threads();
    LookupOptions lo = o.lookup;
    lo.hbig.threads = threads;
    const BuildOptions& hbig = lo.hbig;
    // The GPU builder, made once (its pipelines and buffers kept frame to frame).
    std::unique_ptr<GpuContext> context;
    std::unique_ptr<GpuBuilder> builder;
    try {
        GpuContextOptions g;
        g.device = lo.vk_device;
        context = std::make_unique<GpuContext>(g);
        builder = std::make_unique<GpuBuilder>(*context);
    } catch (const GpuUnavailable& e) {
        std::cerr << "hbig bench dynamic: no Vulkan device (" << e.what() << "); the GPU builder is left out\n";
    }
    const std::vector<std::string> labels = builder ? std::vector<std::string>{"hbig cpu", "hbig gpu", "grid:32", "embree"}
                                                    : std::vector<std::string>{"hbig cpu", "grid:32", "embree"};
    const Frame frame = path_frame(o);
    std::cout << "hbig bench dynamic: " << machine << ", " << threads << " threads, " << o.frames << " frames at " << o.fps
              << " fps of the animated atrium; per frame the lights' boxes rebuilt by each structure, beside the frame's render ("
              << frame.width << "x" << frame.height << ", " << frame.spp << " spp, depth " << frame.integrator.max_depth
              << ", the default light sampling)" << (builder ? ", GPU: " + context->device().name : std::string()) << "\n\n";
    Table table({"machine", "threads", "resolution", "kind", "count", "frame", "strategy", "builder", "entries", "rebuild_ms", "render_ms",
                 "pose_ms", "hbig_as_fresh"});
    std::size_t mismatches = 0;
    Curves per_frame, totals;
    Ratios ratios(60);
    std::cout << std::left << std::setw(8) << "kind" << std::setw(8) << "count" << std::setw(7) << "frame" << std::right;
    for (const std::string& l : labels) std::cout << std::setw(12) << l;
    std::cout << std::setw(12) << "render ms" << "\n";
    for (const std::uint32_t n : o.counts) {
        const GltfScene file(shot_scene(o, n));
        const bool static_geometry = !file.moves_geometry();
        std::shared_ptr<PreparedScene> prepared;
        std::map<std::string, Grid> grids;  ///< "lights cpu", ...: rebuilt in place frame after frame
        std::map<std::string, std::unique_ptr<Lookup>> lookups;  ///< "lights grid:32", ...: the same
        std::map<std::string, std::map<std::string, std::vector<double>>> rebuilds;  // kind, strategy
        std::map<std::string, bool> identical;
        std::vector<double> renders;
        std::optional<EntrySets> sets;  ///< the render's, rebuilt frame after frame
        std::map<std::string, std::vector<double>> sets_ms;  ///< "fresh", "in place": making them per frame
        for (int f = 0; f < o.frames; ++f) {
            Stopwatch clock;
            Scene posed = file.scene_at(double(f) / o.fps, {}, !(prepared && static_geometry));
            if (!prepared) prepared = std::make_shared<PreparedScene>(std::move(posed), threads);
            else prepared->update(std::move(posed), static_geometry);
            const double pose_ms = clock.ms();
            // The boxes the render's lookups hold: every light's at the paper's
            // cutoff, every decal's box.
            LookupOptions boxes_only = lo;
            boxes_only.backend = Backend::Cpu;
            const LightSet set(prepared->scene(), kDefaultLightCutoff, Strategy("brute"), boxes_only);
            std::map<std::string, std::vector<Box>> boxes;
            for (std::uint32_t e = 0; e < set.entries().size(); ++e) boxes["lights"].push_back(set.entries().box(e));
            for (const Decal& d : prepared->scene().decals) boxes["decals"].push_back(d.bounds);
            std::map<std::string, std::map<std::string, double>> ms;  // kind, strategy
            for (const char* kind : {"lights", "decals"}) {
                const std::vector<Box>& b = boxes[kind];
                if (b.empty()) continue;
                Grid& cpu_grid = grids[std::string(kind) + " cpu"];
                Grid& gpu_grid = grids[std::string(kind) + " gpu"];
                if (f == 0) {  // the first frame warms each builder up, untimed
                    cpu_grid.rebuild(b, hbig);
                    if (builder) builder->build(b, hbig, gpu_grid);
                }
                clock.restart();
                cpu_grid.rebuild(b, hbig);
                ms[kind]["hbig cpu"] = clock.ms();
                if (builder) {
                    clock.restart();
                    builder->build(b, hbig, gpu_grid);
                    ms[kind]["hbig gpu"] = clock.ms();
                }
                // The rebuilt grids are the very grid a fresh build makes, word for word.
                const Grid fresh = Grid::build(b, hbig);
                const auto same = [&](const Grid& g) {
                    return std::ranges::equal(g.bitmask(), fresh.bitmask()) && std::ranges::equal(g.hierarchy(), fresh.hierarchy()) &&
                           std::ranges::equal(g.order(), fresh.order());
                };
                identical[kind] = same(cpu_grid) && (!builder || same(gpu_grid));
                if (!identical[kind]) mismatches += 1;
                // The others likewise into their own memory (Lookup::rebuild),
                // made on the first frame, untimed, as the HBIG's warm-up.
                for (const char* spec : {"grid:32", "embree"}) {
                    LookupOptions l = lo;
                    l.backend = Backend::Cpu;
                    std::unique_ptr<Lookup>& lookup = lookups[std::string(kind) + " " + spec];
                    if (!lookup) lookup = make_lookup(Strategy(spec), b, l);
                    clock.restart();
                    if (!lookup->rebuild(b, l)) lookup = make_lookup(Strategy(spec), b, l);
                    ms[kind][spec] = clock.ms();
                }
            }
            // The frame as a sequence renders it (the default, unbiased sampler).
            RenderJob job;
            job.scene = prepared;
            job.frame.width = frame.width;
            job.frame.height = frame.height;
            job.frame.spp = frame.spp;
            job.frame.seed = std::uint64_t(f);
            job.integrator = frame.integrator;
            job.threads = threads;
            job.lookups.options = lo;
            job.lookups.options.backend = Backend::Cpu;
            // Its light sampler and decal set, as a sequence keeps them:
            // rebuilt into the last frame's memory, timed beside sets made anew.
            clock.restart();
            {
                const EntrySets fresh = build_entry_sets(prepared->scene(), job.lookups, threads, job.light_sampling);
                sets_ms["fresh"].push_back(clock.ms());
            }
            clock.restart();
            if (!sets) sets = build_entry_sets(prepared->scene(), job.lookups, threads, job.light_sampling);
            else rebuild_entry_sets(*sets, prepared->scene(), job.lookups, threads, job.light_sampling);
            sets_ms["in place"].push_back(clock.ms());
            const RenderResult r = render(job, *sets);
            renders.push_back(r.times.render);
            for (const char* kind : {"lights", "decals"}) {
                if (boxes[kind].empty()) continue;
                std::cout << std::left << std::setw(8) << kind << std::setw(8) << n << std::setw(7) << f << std::right << std::fixed
                          << std::setprecision(2);
                for (const std::string& l : labels) {
                    const double v = ms[kind][l];
                    std::cout << std::setw(12) << v;
                    rebuilds[kind][l].push_back(v);
                    const bool gpu = l == "hbig gpu";
                    table.add({machine, threads, hbig.resolution, kind, n, f, l.substr(0, l.find(' ')), gpu ? "gpu" : "cpu",
                               boxes[kind].size(), v, r.times.render, pose_ms, identical[kind]});
                    if (n == o.counts.back()) per_frame[std::string(kind) + ": " + l].emplace_back(f, v);
                }
                std::cout << std::setw(12) << r.times.render << "\n";
            }
        }
        const double render = median(renders);
        // The first frame makes its sets either way; after it, a sequence rebuilds them in place.
        const std::vector<double> later_fresh(sets_ms["fresh"].begin() + 1, sets_ms["fresh"].end()),
            later_in_place(sets_ms["in place"].begin() + 1, sets_ms["in place"].end());
        if (!later_in_place.empty()) {
            std::cout << "light sampler and decal set per frame (median after the first): made anew " << std::fixed << std::setprecision(2)
                      << median(later_fresh) << " ms, rebuilt in place " << median(later_in_place) << " ms\n";
            ratios.add(n, "sampler + decal set per frame: anew / in place", median(later_fresh) / median(later_in_place));
        }
        for (const char* kind : {"lights", "decals"}) {
            auto& by = rebuilds[kind];
            if (by.empty()) continue;
            const double subject = median(by["hbig cpu"]);
            for (const std::string& l : labels) {
                double total = 0;
                for (double v : by[l]) total += v;
                totals[std::string(kind) + ": " + l].emplace_back(n, total);
                ratios.add(n, std::string(kind) + " rebuild per frame, median: " + l + " / hbig cpu", median(by[l]) / subject);
                ratios.add(n, std::string(kind) + " rebuild per frame / render per frame: " + l, median(by[l]) / render);
            }
        }
        std::cout << "\n";
    }
    study_meshes(o, threads, machine, table, ratios);
    Output out(o);
    out.plot("rebuild", "Structures rebuilt every frame, " + std::to_string(o.counts.back()) + " moving lights and decals", "frame",
             "rebuild (ms)", per_frame, false, true);
    out.plot("sequence", "Rebuilds over a " + std::to_string(o.frames) + "-frame sequence", "moving lights (and as many decals)", "total rebuild (ms)", totals,
             true, true);
    nlohmann::json info = o.context();
    info["frames"] = o.frames;
    info["fps"] = o.fps;
    info["frame"] = frame_json(frame);
    out.write(table, info, {{"ratios", ratios.json()}});
    if (mismatches) {
        std::cerr << "hbig bench dynamic: " << mismatches << " frames whose rebuilt HBIG differs from a fresh build\n";
        return 1;
    }
    return 0;
}

}  // namespace

void add_dynamic_study(CLI::App* cmd, int& status)
{
    DynamicOptions& o = study_options(cmd, status, &run_dynamic);
    add_render_study_options(cmd, o, LookupOptionSet::Build | LookupOptionSet::Resolution | LookupOptionSet::Toggles);
    cmd->add_option("--counts", o.counts, "Moving light counts")->capture_default_str();
    cmd->add_option("--frames", o.frames, "Frames of the sequence")->check(CLI::Range(1, 10000))->capture_default_str();
    cmd->add_option("--fps", o.fps, "Frames per second")->check(CLI::Range(1e-3, 1e6))->capture_default_str();
}

}  // namespace hbig::bench
