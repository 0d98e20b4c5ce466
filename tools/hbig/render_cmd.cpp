// hbig render: path-trace a glTF scene into an OpenEXR image (DESIGN.md §7,
// §8). Bad options and scenes exit 2 with one message; an unwritable output
// exits 1 before any rendering (the temporary output file is made first).
#include "atomic_file.h"
#include "lookup/registry.h"
#include <hbig/error.h>
#include "commands.h"
#include "text_input.h"

#include "decal/decal_set.h"
#include "embree/embree.h"
#include <hbig/stopwatch.h>
#include "output/exr_output.h"
#include "render/camera.h"
#include "render/light_set.h"
#include "render/renderer.h"
#include "render/scene_geometry.h"
#include "scene/gltf_loader.h"
#include "scene/light.h"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <unistd.h>

namespace hbig {
namespace {

struct RenderOptions {
    std::string scene, output, res = "640x360", camera, lights = "hbig", decals = "hbig", build = "gpu", sort = "auto", hierarchy = "auto",
                                 light_sampling = "all", cropwindow, pixelbounds, aov = "all", stats, views = "1x1", shadows = "on";
    int spp = 16, max_depth = 5;
    unsigned threads = 0;
    std::uint64_t seed = 0;
    std::uint32_t resolution = kDefaultResolution;
    float cutoff = kDefaultLightCutoff, view_offset = 0.1f;
    bool quiet = false, half = false, shade_candidates = false;
};

Toggle parse_toggle(const std::string& v) { return v == "on" ? Toggle::On : v == "off" ? Toggle::Off : Toggle::Auto; }

void print_notice(const std::string& s) { std::cerr << "hbig render: " << s << "\n"; }

/// "WxH" with 1 <= W, H <= limit; what names the option in the message.
std::pair<int, int> parse_size(const std::string& s, const char* what, int limit)
{
    const std::size_t x = s.find('x');
    int w = 0, h = 0;
    const auto number = [](std::string_view t, int& v) {
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        return ec == std::errc() && end == t.data() + t.size();
    };
    if (x == std::string::npos || !number(std::string_view(s).substr(0, x), w) || !number(std::string_view(s).substr(x + 1), h) ||
        w < 1 || h < 1 || w > limit || h > limit)
        throw Error(std::string(what) + " '" + s + "': expected " + (std::string(what) == "--views" ? "CxR" : "WxH") +
                         " with 1 <= each <= " + std::to_string(limit));
    return {w, h};
}

/// The pixel window from --cropwindow (fractions, pbrt's rounding) or --pixelbounds.
PixelBounds parse_window(const RenderOptions& o, int w, int h)
{
    if (!o.cropwindow.empty() && !o.pixelbounds.empty()) throw Error("--cropwindow and --pixelbounds exclude each other");
    if (!o.cropwindow.empty()) {
        const std::vector<float> c = parse_float_list(o.cropwindow, 4, "--cropwindow");
        if (!(c[0] >= 0 && c[0] < c[1] && c[1] <= 1 && c[2] >= 0 && c[2] < c[3] && c[3] <= 1))
            throw Error("--cropwindow: need 0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1");
        PixelBounds b{int(std::ceil(float(w) * c[0])), int(std::ceil(float(w) * c[1])), int(std::ceil(float(h) * c[2])),
                      int(std::ceil(float(h) * c[3]))};
        if (b.width() < 1 || b.height() < 1) throw Error("--cropwindow: the window holds no pixel");
        return b;
    }
    if (!o.pixelbounds.empty()) {
        const std::vector<float> c = parse_float_list(o.pixelbounds, 4, "--pixelbounds");
        for (float v : c)
            if (v != std::floor(v)) throw Error("--pixelbounds: expected integers x0,x1,y0,y1");
        PixelBounds b{int(c[0]), int(c[1]), int(c[2]), int(c[3])};
        if (!(b.x0 >= 0 && b.x0 < b.x1 && b.x1 <= w && b.y0 >= 0 && b.y0 < b.y1 && b.y1 <= h))
            throw Error("--pixelbounds: need 0 <= x0 < x1 <= " + std::to_string(w) + " and 0 <= y0 < y1 <= " +
                             std::to_string(h));
        return b;
    }
    return {0, w, 0, h};
}

ExrLayers parse_aov(const std::string& list)
{
    if (list == "all") return {};
    ExrLayers l{false, false, false, false};
    l.decals = false;
    if (list == "none") return l;
    std::stringstream ss(list);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (item == "albedo") l.albedo = true;
        else if (item == "normal" || item == "N") l.normal = true;
        else if (item == "z" || item == "Z" || item == "depth") l.depth = true;
        else if (item == "lights") l.lights = true;
        else if (item == "decals") l.decals = true;
        else throw Error("--aov: unknown layer '" + item + "' (known: albedo, normal, z, lights, decals, all, none)");
    }
    return l;
}

const Camera& choose_camera(const Scene& scene, const std::string& wanted, Camera& fallback)
{
    if (wanted.empty()) {
        if (!scene.cameras.empty()) return scene.cameras[0];
        fallback = default_camera(scene.bounds);
        return fallback;
    }
    for (const Camera& c : scene.cameras)
        if (c.name == wanted) return c;
    std::size_t index = 0;
    const auto [end, ec] = std::from_chars(wanted.data(), wanted.data() + wanted.size(), index);
    if (ec == std::errc() && end == wanted.data() + wanted.size() && index < scene.cameras.size()) return scene.cameras[index];
    std::string names;
    for (const Camera& c : scene.cameras) names += (names.empty() ? "" : ", ") + c.name;
    throw Error(scene.source + ": no camera '" + wanted + "' (cameras: " + (names.empty() ? "none" : names) + ")");
}

/// A progress bar on a terminal, else a plain line every 10% (render farms parse them).
class Progress {
public:
    explicit Progress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
    void operator()(double f)
    {
        if (quiet_) return;
        const double elapsed = clock_.ms() / 1000.0;
        const double remaining = f > 0 ? elapsed * (1.0 - f) / f : 0.0;
        if (tty_) {
            if (elapsed - last_ < 0.1 && f < 1.0) return;
            last_ = elapsed;
            constexpr int kWidth = 40;
            const int filled = int(f * kWidth);
            std::fprintf(stderr, "\r[%s%s] %3d%%  elapsed %.1fs  remaining %.1fs", std::string(std::size_t(filled), '#').c_str(),
                         std::string(std::size_t(kWidth - filled), '.').c_str(), int(f * 100.0), elapsed, remaining);
            if (f >= 1.0) std::fputc('\n', stderr);
        } else {
            const int decile = int(f * 10.0);
            if (decile <= decile_ && f < 1.0) return;
            decile_ = decile;
            std::fprintf(stderr, "hbig render: %d%% elapsed %.1fs remaining %.1fs\n", int(f * 100.0), elapsed, remaining);
        }
        std::fflush(stderr);
    }

private:
    bool quiet_, tty_;
    Stopwatch clock_;
    double last_ = -1.0;
    int decile_ = 0;
};

/// Refuses a window whose image layers (about 64 bytes a pixel, twice over
/// while the EXR is written) the machine cannot hold, before any work.
void check_image_memory(const PixelBounds& b)
{
    constexpr double kBytesPerPixel = 2 * 64;
    const double need = double(b.width()) * double(b.height()) * kBytesPerPixel;
    const double have = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
    if (have > 0 && need > have)
        throw RunError("a " + std::to_string(b.width()) + "x" + std::to_string(b.height()) + " window needs about " +
                       std::to_string(int(need / double(1 << 30))) + " GiB; this machine has " +
                       std::to_string(int(have / double(1 << 30))) + " GiB");
}

int run_render(const RenderOptions& o)
{
    Stopwatch total;
    const auto [view_width, view_height] = parse_size(o.res, "--res", 32768);
    const auto [view_cols, view_rows] = parse_size(o.views, "--views", 256);
    const int width = view_width * view_cols, height = view_height * view_rows;
    if (width > 65536 || height > 65536)
        throw Error("--views " + o.views + " of --res " + o.res + ": the quilt (" + std::to_string(width) + "x" +
                         std::to_string(height) + ") may be at most 65536 pixels wide and high");
    if (!std::isfinite(o.view_offset)) throw Error("--view-offset: expected a finite number");
    RenderSettings settings;
    settings.width = width;
    settings.height = height;
    settings.view_cols = view_cols;
    settings.view_rows = view_rows;
    settings.bounds = parse_window(o, width, height);
    check_image_memory(settings.bounds);
    settings.spp = o.spp;
    settings.seed = o.seed;
    settings.threads = o.threads;
    settings.integrator.max_depth = o.max_depth;
    settings.integrator.light_sampling = o.light_sampling == "one" ? LightSampling::One : LightSampling::All;
    settings.integrator.shadows = o.shadows == "on";
    settings.integrator.shade_candidates = o.shade_candidates;
    ExrLayers layers = parse_aov(o.aov);
    layers.half_beauty = o.half;
    parse_strategy(o.lights, EntryUse::Lights, "--lights");
    parse_strategy(o.decals, EntryUse::Decals, "--decals");
    const std::filesystem::path out_path(o.output);
    if (out_path.extension() != ".exr") throw Error(o.output + ": the output must end in .exr");

    const auto out = std::make_unique<AtomicOutput>(out_path);

    Stopwatch phase;
    const Scene scene = load_scene(o.scene);
    const double load_ms = phase.ms();
    if (!o.quiet)
        for (const std::string& w : scene.warnings) std::cerr << "hbig render: warning: " << w << "\n";
    Camera fallback;
    const Camera& camera = choose_camera(scene, o.camera, fallback);

    phase = Stopwatch();
    const EmbreeDevice device(o.threads);
    const SceneGeometry geometry(scene, device);
    const double bvh_ms = phase.ms();

    LookupOptions lo;
    lo.hbig.resolution = o.resolution;
    lo.hbig.sort = parse_toggle(o.sort);
    lo.hbig.hierarchy = parse_toggle(o.hierarchy);
    lo.hbig.threads = o.threads;
    lo.backend = o.build == "cpu" ? Backend::Cpu : Backend::Gpu;
    lo.notice = o.quiet ? nullptr : &print_notice;
    phase = Stopwatch();
    const LightSet lights(scene, o.cutoff, o.lights, lo);
    const double lights_ms = phase.ms();
    phase = Stopwatch();
    const std::unique_ptr<DecalSet> decals = make_decal_set(scene, o.decals, lo);  // none without decals
    const double decals_ms = phase.ms();
    settings.integrator.decals = decals.get();
    const LookupStats* ds = decals && decals->lookup() ? &decals->lookup()->stats() : nullptr;

    // One camera, or the quilt's; every view shares the lookups built above.
    const std::vector<PerspectiveCamera> views = quilt_cameras(camera, view_width, view_height, view_cols, view_rows, o.view_offset);
    const PerspectiveCamera cam(camera, view_width, view_height);
    Progress progress(o.quiet);
    settings.progress = [&progress](double f) { progress(f); };
    RenderCounters counters;
    phase = Stopwatch();
    const RenderImage image = render_image(scene, geometry, lights, views, settings, counters);
    const double render_ms = phase.ms();

    const LookupStats* ls = lights.lookup() ? &lights.lookup()->stats() : nullptr;
    ExrMetadata meta;
    meta.floats = {{"renderTimeSeconds", float(render_ms / 1000.0)},
                   {"hbig:viewOffset", o.view_offset},
                   {"hbig:time:load_s", float(load_ms / 1000.0)},
                   {"hbig:time:bvh_s", float(bvh_ms / 1000.0)},
                   {"hbig:time:lights_build_s", float(lights_ms / 1000.0)},
                   {"hbig:time:render_s", float(render_ms / 1000.0)}};
    if (decals) meta.floats.push_back({"hbig:time:decals_build_s", float(decals_ms / 1000.0)});
    if (ls)
        meta.floats.insert(meta.floats.end(), {{"hbig:time:hbig_sort_ms", float(ls->phases.sort_ms)},
                                               {"hbig:time:hbig_ranges_ms", float(ls->phases.ranges_ms)},
                                               {"hbig:time:hbig_bitmask_ms", float(ls->phases.bitmask_ms)},
                                               {"hbig:time:hbig_hierarchy_ms", float(ls->phases.hierarchy_ms)}});
    meta.ints = {{"samplesPerPixel", o.spp}, {"hbig:maxDepth", o.max_depth}, {"hbig:lightCount", int(scene.lights.size())},
                 {"hbig:lightEntries", int(lights.entries())}};
    if (decals)
        meta.ints.insert(meta.ints.end(), {{"hbig:decalCount", int(scene.decals.size())},
                                           {"hbig:decalEntries", int(decals->entries())},
                                           {"hbig:decalsDropped", int(std::min<std::uint64_t>(counters.paths.decals_dropped, 0x7fffffff))}});
    meta.strings = {{"hbig:version", HBIG_VERSION},
                    {"hbig:scene", o.scene},
                    {"hbig:camera", camera.name},
                    {"hbig:lights", o.lights},
                    {"hbig:lightSampling", o.light_sampling},
                    {"hbig:views", o.views},
                    {"hbig:shadows", o.shadows},
                    {"hbig:shadeCandidates", o.shade_candidates ? "on" : "off"},
                    {"hbig:build", ls ? ls->backend : std::string("none")},
                    {"hbig:seed", std::to_string(o.seed)},
                    {"hbig:decals", decals ? o.decals : std::string("none")},
                    {"hbig:decalBuild", ds ? ds->backend : std::string("none")},
                    {"software", std::string("hbig ") + HBIG_VERSION}};
    meta.matrices = {{"worldToCamera", cam.world_to_camera()}, {"worldToNDC", cam.world_to_ndc()}};
    phase = Stopwatch();
    const std::size_t clamped = write_exr(*out, image, layers, meta);
    if (clamped && !o.quiet)
        std::cerr << "hbig render: warning: " << clamped << " beauty values clamped to the half-float range\n";
    const double write_ms = phase.ms();

    const double shading = double(std::max<std::uint64_t>(counters.paths.shading_points, 1));
    if (!o.stats.empty()) {
        nlohmann::json j;
        j["scene"] = o.scene;
        j["output"] = o.output;
        j["width"] = width;
        j["height"] = height;
        j["views"] = {view_cols, view_rows};
        j["view_offset"] = o.view_offset;
        j["shadows"] = o.shadows == "on";
        j["shade_candidates"] = o.shade_candidates;
        j["window"] = {settings.bounds.x0, settings.bounds.x1, settings.bounds.y0, settings.bounds.y1};
        j["spp"] = o.spp;
        j["threads"] = o.threads;
        j["seed"] = o.seed;
        j["strategy"] = o.lights;
        j["build"] = ls ? ls->backend : "none";
        j["light_sampling"] = o.light_sampling;
        j["max_depth"] = o.max_depth;
        j["triangles"] = scene.triangle_count();
        j["lights"] = scene.lights.size();
        j["light_entries"] = lights.entries();
        j["lights_culled"] = lights.culled();
        j["lookup_bytes"] = ls ? ls->memory_bytes : 0;
        j["time_ms"] = {{"load", load_ms}, {"bvh", bvh_ms}, {"lights_build", lights_ms}, {"render", render_ms}, {"write", write_ms},
                        {"total", total.ms()}};
        if (ls)
            j["lookup_phases_ms"] = {{"sort", ls->phases.sort_ms},
                                     {"ranges", ls->phases.ranges_ms},
                                     {"bitmask", ls->phases.bitmask_ms},
                                     {"hierarchy", ls->phases.hierarchy_ms}};
        j["decals"] = scene.decals.size();
        j["decal_strategy"] = decals ? o.decals : "none";
        if (decals) {
            j["decal_entries"] = decals->entries();
            j["decals_culled"] = decals->culled();
            j["decal_build"] = ds ? ds->backend : "none";
            j["decal_lookup_bytes"] = ds ? ds->memory_bytes : 0;
            j["time_ms"]["decals_build"] = decals_ms;
            j["time_ms"]["decals_prepare"] = decals->prepare_ms();
            j["time_ms"]["decals_lookup_build"] = decals->lookup_build_ms();
            if (ds)
                j["decal_lookup_phases_ms"] = {{"build", ds->build_ms},
                                               {"sort", ds->phases.sort_ms},
                                               {"ranges", ds->phases.ranges_ms},
                                               {"bitmask", ds->phases.bitmask_ms},
                                               {"hierarchy", ds->phases.hierarchy_ms}};
            j["decal_candidates_per_shading_point"] = double(counters.paths.decal_candidates) / shading;
            j["decals_applied_per_shading_point"] = double(counters.paths.decals_applied) / shading;
            j["decals_dropped"] = counters.paths.decals_dropped;
        }
        j["camera_rays"] = counters.camera_rays;
        j["shading_points"] = counters.paths.shading_points;
        j["shadow_rays"] = counters.paths.shadow_rays;
        j["candidates_per_shading_point"] = double(counters.paths.candidates) / shading;
        j["in_range_per_shading_point"] = double(counters.paths.in_range) / shading;
        write_file_atomically(o.stats, j.dump(2) + "\n");
    }
    if (!o.quiet) {
        std::cerr << std::fixed << std::setprecision(3) << "hbig render: wrote " << o.output << " (" << settings.bounds.width() << "x"
                  << settings.bounds.height() << (view_cols * view_rows > 1 ? ", quilt of " + o.views + " views" : std::string()) << ", "
                  << o.spp << " spp, " << lights.entries() << " of " << scene.lights.size()
                  << " lights, " << o.lights << ")\n"
                  << "hbig render: time load " << load_ms / 1000 << "s, bvh " << bvh_ms / 1000 << "s, lights " << lights_ms / 1000
                  << "s, render " << render_ms / 1000 << "s, write " << write_ms / 1000 << "s, total " << total.ms() / 1000 << "s; "
                  << std::setprecision(2) << double(counters.paths.candidates) / shading << " candidates, "
                  << double(counters.paths.in_range) / shading << " in range per shading point\n";
        if (decals)
            std::cerr << "hbig render: decals " << decals->entries() << " of " << scene.decals.size() << " (" << o.decals << "), build "
                      << std::setprecision(3) << decals_ms / 1000 << "s (structure " << decals->lookup_build_ms() / 1000 << "s); "
                      << std::setprecision(2)
                      << double(counters.paths.decals_applied) / shading << " applied per shading point, "
                      << counters.paths.decals_dropped << " dropped\n";
    }
    return 0;
}

}  // namespace

void add_render_command(CLI::App& app, int& status)
{
    auto o = std::make_shared<RenderOptions>();
    CLI::App* r = app.add_subcommand("render", "Path-trace a glTF scene (.gltf, .glb) into an OpenEXR image");
    r->add_option("scene", o->scene, "Scene file")->required();
    r->add_option("-o,--output", o->output, "Output .exr")->required();
    r->add_option("--spp", o->spp, "Samples per pixel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
    r->add_option("--res", o->res, "Frame size WxH (of each view in a quilt)")->capture_default_str();
    r->add_option("--views", o->views, "A quilt of CxR views tiled into one image, all sharing one lookup build")->capture_default_str();
    r->add_option("--view-offset", o->view_offset, "Quilt: distance between neighbouring views' cameras, along the camera's right and up axes")
        ->capture_default_str();
    r->add_option("--shadows", o->shadows, "off: no shadow rays, every light in range counts as visible")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    r->add_flag("--shade-candidates", o->shade_candidates,
                "Evaluate every candidate the light lookup returns, not only the lights in range (same image; the time shows the "
                "lookup's false positives)");
    r->add_option("--threads", o->threads, "Threads (0 = all cores)")->check(CLI::Range(0u, 4096u))->capture_default_str();
    r->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    r->add_option("--camera", o->camera, "Camera name or index (default: the scene's first)");
    r->add_option("--lights", o->lights, "Light lookup strategy: " + strategy_help(EntryUse::Lights))->capture_default_str();
    r->add_option("--decals", o->decals, "Decal lookup strategy: " + strategy_help(EntryUse::Decals))->capture_default_str();
    r->add_option("--build", o->build, "HBIG builder; gpu falls back to cpu with a notice when no Vulkan device exists")
        ->check(CLI::IsMember({"cpu", "gpu"}))
        ->capture_default_str();
    r->add_option("--resolution", o->resolution, "HBIG slabs per axis")->check(CLI::Range(1u, kMaxResolution))->capture_default_str();
    r->add_option("--sort", o->sort, "HBIG Morton sort")->check(CLI::IsMember({"auto", "on", "off"}))->capture_default_str();
    r->add_option("--hierarchy", o->hierarchy, "HBIG sector hierarchy")->check(CLI::IsMember({"auto", "on", "off"}))->capture_default_str();
    r->add_option("--max-depth", o->max_depth, "Bounces (0 = direct light at the first hit only)")
        ->check(CLI::Range(0, 1024))
        ->capture_default_str();
    r->add_option("--light-sampling", o->light_sampling, "NEE to every light in range, or to one chosen by its estimated contribution")
        ->check(CLI::IsMember({"all", "one"}))
        ->capture_default_str();
    r->add_option("--light-cutoff", o->cutoff, "Radius of a light without range: sqrt(max(color * intensity) / cutoff)")
        ->check(CLI::Range(1e-9f, 1e9f))
        ->capture_default_str();
    r->add_option("--cropwindow", o->cropwindow, "Render x0,x1,y0,y1 (fractions of the frame); the EXR keeps the full display window");
    r->add_option("--pixelbounds", o->pixelbounds, "Render pixels [x0,x1) x [y0,y1)");
    r->add_option("--aov", o->aov, "Data layers: all, none, or a list of albedo,normal,z,lights,decals")->capture_default_str();
    r->add_option("--stats", o->stats, "Write render figures as JSON to this file");
    r->add_flag("--half", o->half, "Write the beauty as half floats (clamped, with a warning); data layers stay float");
    r->add_flag("--quiet", o->quiet, "No progress, warnings or summary");
    r->callback([o, &status] { status = run_render(*o); });
}

}  // namespace hbig
