// hbig render: path-trace a glTF scene into an OpenEXR image (DESIGN.md §7,
// §8). Bad options and scenes exit 2 with one message; an unwritable output
// exits 1 before any rendering (the temporary output file is made first).
#include "commands.h"
#include "lookup_options.h"
#include "text_input.h"

#include "lookup/registry.h"
#include "output/exr_output.h"
#include "output/render_stats.h"
#include "render/sequence.h"
#include "render/session.h"
#include "scene/gltf_animation.h"
#include "scene/gltf_loader.h"
#include "util/atomic_file.h"
#include "util/image_io.h"

#include <hbig/error.h>
#include <hbig/stopwatch.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <future>
#include <optional>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <unistd.h>

namespace hbig {
namespace {

struct RenderOptions {
    std::string scene, output, res = "640x360", camera, light_sampling = LightSamplingChoice{}.sampler, cropwindow, pixelbounds,
                                 aov = "all", stats, views = "1x1", shadows = "on", env, env_color, light_units = "photometric";
    std::string frames, animation, frame_seeds = "decorrelated";  ///< --frames, --animation, --frame-seeds
    double fps = 24.0;
    bool skip_existing = false;
    /// --build, --vk-device, --resolution, --sort, --hierarchy, --threads (lookup_options.h).
    LookupOptions lookup;
    Strategy lights{"hbig"}, decals{"hbig"};  ///< --lights, --decals
    int spp = 16, max_depth = 5;
    std::optional<int> light_samples;  ///< none: the sampler's default
    std::optional<float> cutoff;       ///< none: the sampler's default
    std::uint64_t seed = 0;
    float view_offset = 0.1f, env_intensity = 1.0f;
    bool quiet = false, half = false, shade_candidates = false, profile = false;
};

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

/// "R,G,B": three finite non-negative numbers.
glm::vec3 parse_color(const std::string& s, const char* what)
{
    glm::vec3 c(0.0f);
    std::size_t start = 0;
    for (int k = 0; k < 3; ++k) {
        const std::size_t end = k < 2 ? s.find(',', start) : s.size();
        float v = 0;
        const char* b = s.data() + start;
        const char* e = end == std::string::npos ? s.data() + s.size() : s.data() + end;
        const auto [p, ec] = std::from_chars(b, e, v);
        if (end == std::string::npos || ec != std::errc() || p != e || !std::isfinite(v) || v < 0)
            throw Error(std::string(what) + " '" + s + "': expected R,G,B (three finite non-negative numbers)");
        c[k] = v;
        start = end + 1;
    }
    return c;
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

/// A progress bar on a terminal, else a plain line every 10% (render farms parse them).
class Progress {
public:
    explicit Progress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
    /// A sequence's frame: lines name it (label, e.g. "frame 12 (3 of 24)")
    /// and the sequence's share done (overall, from the fraction f of the
    /// frame); the clock and the deciles restart.
    void frame(std::string label, double done_before, double share)
    {
        label_ = std::move(label);
        done_before_ = done_before;
        share_ = share;
        clock_.restart();
        last_ = -1.0;
        decile_ = 0;
    }
    void operator()(double f)
    {
        if (quiet_) return;
        const double elapsed = clock_.ms() / 1000.0;
        const double remaining = f > 0 ? elapsed * (1.0 - f) / f : 0.0;
        if (!label_.empty()) {  // a sequence: one line a decile, terminal or not
            const int decile = int(f * 10.0);
            if (decile <= decile_ && f < 1.0) return;
            decile_ = decile;
            std::fprintf(stderr, "hbig render: %s: %d%% elapsed %.1fs remaining %.1fs; sequence %d%%\n", label_.c_str(), int(f * 100.0),
                         elapsed, remaining, int((done_before_ + f * share_) * 100.0));
            std::fflush(stderr);
            return;
        }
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
    std::string label_;
    double done_before_ = 0, share_ = 1;
};

/// The job the options describe (validated by the session before anything loads).
RenderJob make_job(const RenderOptions& o)
{
    RenderJob job;
    job.scene_file = o.scene;
    job.reading.light_units = o.light_units == "radiometric" ? LightUnits::Radiometric : LightUnits::Photometric;
    job.camera = o.camera;
    Frame& f = job.frame;
    std::tie(f.width, f.height) = parse_size(o.res, "--res", 32768);
    std::tie(f.view_cols, f.view_rows) = parse_size(o.views, "--views", 256);
    f.view_offset = o.view_offset;
    f.window = parse_window(o, f.full_width(), f.full_height());
    f.spp = o.spp;
    f.seed = o.seed;
    job.threads = o.lookup.hbig.threads;
    job.integrator.max_depth = o.max_depth;
    job.light_sampling.sampler = o.light_sampling;  // checked by the session against the registry
    job.light_sampling.samples = o.light_samples;
    job.light_sampling.shade_candidates = o.shade_candidates;
    job.integrator.shadows = o.shadows == "on";
    job.integrator.profile = o.profile;
    job.lookups.lights = o.lights;  // parsed while the command line was
    job.lookups.decals = o.decals;
    job.lookups.light_cutoff = o.cutoff;
    job.lookups.options = o.lookup;
    job.lookups.options.notice = o.quiet ? nullptr : &print_notice;
    job.environment.file = o.env;
    if (!o.env_color.empty()) job.environment.color = parse_color(o.env_color, "--env-color");
    job.environment.intensity = o.env_intensity;
    return job;
}

/// The time summary on standard error.
void print_summary(const RenderOptions& o, const RenderJob& job, const RenderResult& r, double image_io_ms, double write_ms, double total_ms)
{
    const PathCounters& c = r.counters.paths;
    const PixelBounds& w = r.image.bounds;
    std::cerr << std::fixed << std::setprecision(3) << "hbig render: wrote " << o.output << " (" << w.width() << "x" << w.height()
              << (job.frame.view_cols * job.frame.view_rows > 1 ? ", quilt of " + o.views + " views" : std::string()) << ", " << o.spp
              << " spp, " << r.lights.entries << " of " << r.lights_in_scene << " lights, " << r.lights.strategy
              << (r.directional_lights ? ", " + std::to_string(r.directional_lights) + " directional" : std::string())
              << (r.environment.empty() ? std::string() : ", environment " + r.environment) << ")\n"
              << "hbig render: time load " << r.times.load / 1000 << "s, bvh " << r.times.bvh / 1000 << "s, lights "
              << r.times.lights / 1000 << "s, render " << r.times.render / 1000 << "s, write " << write_ms / 1000 << "s, image i/o load "
              << image_io_ms / 1000 << "s, total "
              << total_ms / 1000 << "s; " << std::setprecision(2) << r.per_shading_point(c.candidates) << " candidates, "
              << r.per_shading_point(c.in_range) << " in range per shading point\n";
    if (const FrameProfile& p = c.profile; p.total > 0) {
        const double t = double(p.total) / 100.0;
        std::cerr << std::setprecision(1) << "hbig render: profile (share of path tracing, every thread): rays "
                  << double(p.rays) / t << "%, light lookup " << double(p.lookup) / t << "%, shadow rays " << double(p.shadows) / t
                  << "%, decals " << double(p.decals) / t << "%, shading and the rest " << double(p.shading()) / t << "%\n";
    }
    if (r.decals_in_scene)
        std::cerr << "hbig render: decals " << r.decals.entries << " of " << r.decals_in_scene << " (" << r.decals.strategy << "), build "
                  << std::setprecision(3) << r.times.decals / 1000 << "s (structure " << r.decals.structure_ms / 1000 << "s); "
                  << std::setprecision(2) << r.per_shading_point(c.decals_applied) << " applied per shading point, "
                  << c.decals_dropped << " dropped\n";
}

int run_sequence(const RenderOptions& o);

int run_render(const RenderOptions& o)
{
    if (!o.frames.empty()) return run_sequence(o);
    if (!o.animation.empty()) throw Error("--animation " + o.animation + ": needs --frames (which frames of it to render)");
    if (o.skip_existing) throw Error("--skip-existing: needs --frames (a sequence's frames are skipped, not a still)");
    Stopwatch total;
    RenderJob job = make_job(o);
    ExrLayers layers = parse_aov(o.aov);
    layers.half_beauty = o.half;
    validate(job);
    AtomicOutput out(o.output);  // an unwritable output fails now, before any work
    if (!out.direct() && std::filesystem::path(o.output).extension() != ".exr")
        throw Error(o.output + ": the output must end in .exr (or be -, a device or a pipe)");
    // OpenImageIO (util/image_io.h) is loaded now: a missing plugin fails
    // before the work, and its load is not part of the write's time.
    Stopwatch image_io;
    image_io_plugin_path();
    const double image_io_ms = image_io.ms();

    Progress progress(o.quiet);
    job.progress = [&progress](double f) { progress(f); };
    const RenderResult result = render(job);
    if (!o.quiet)
        for (const std::string& w : result.warnings) std::cerr << "hbig render: warning: " << w << "\n";

    Stopwatch write;
    const std::size_t clamped = write_exr(out, result.image, layers, render_metadata(job, result));
    if (clamped && !o.quiet) std::cerr << "hbig render: warning: " << clamped << " beauty values clamped to the half-float range\n";
    const double write_ms = write.ms();
    if (!o.stats.empty()) {
        nlohmann::json j = render_stats(job, result);
        j["output"] = o.output;
        j["time_ms"]["write"] = write_ms;
        j["time_ms"]["image_io"] = image_io_ms;
        j["time_ms"]["total"] = total.ms();
        write_file_atomically(o.stats, j.dump(2) + "\n");
    }
    if (!o.quiet) print_summary(o, job, result, image_io_ms, write_ms, total.ms());
    return 0;
}

/// The light and decal fields a lookup or a shading point reads (names and
/// paths aside): equal ones let a sequence keep its built entry sets.
bool same_lights(const std::vector<PunctualLight>& a, const std::vector<PunctualLight>& b)
{
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const PunctualLight &x = a[i], &y = b[i];
        if (x.type != y.type || x.position != y.position || x.direction != y.direction || x.intensity != y.intensity ||
            x.range != y.range || x.cos_inner != y.cos_inner || x.cos_outer != y.cos_outer)
            return false;
    }
    return true;
}

bool same_decals(const std::vector<Decal>& a, const std::vector<Decal>& b)
{
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const Decal &x = a[i], &y = b[i];
        if (x.node != y.node || x.order != y.order || x.world_to_local != y.world_to_local || x.projector_axis != y.projector_axis ||
            x.base_color != y.base_color || x.base_color_texture != y.base_color_texture || x.has_uv_transform != y.has_uv_transform ||
            x.uv_transform != y.uv_transform || x.roughness != y.roughness || x.metallic != y.metallic)
            return false;  // the bounds are the world transform's, whose inverse is compared

    }
    return true;
}

int run_sequence(const RenderOptions& o)
{
    Stopwatch total;
    const std::vector<int> frames = parse_frames(o.frames);
    if (frames.size() > 1 && !has_frame_field(o.output))
        throw Error("-o " + o.output + ": " + std::to_string(frames.size()) +
                    " frames need a run of # in the output name for the frame number (e.g. shot.####.exr)");
    const std::string first_path = frame_path(o.output, frames.front());  // throws for two runs of #
    if (std::filesystem::path(first_path).extension() != ".exr")
        throw Error(o.output + ": a sequence's outputs must end in .exr");
    RenderJob job = make_job(o);
    ExrLayers layers = parse_aov(o.aov);
    layers.half_beauty = o.half;
    validate(job);
    { const AtomicOutput probe(first_path); }  // an unwritable output fails now, before any work (its temporary file gone at once)
    Stopwatch image_io;
    image_io_plugin_path();
    const double image_io_ms = image_io.ms();

    Stopwatch load_clock;
    const GltfScene file(o.scene, job.reading);  // read and validated once, animations too
    const double load_ms = load_clock.ms();
    std::vector<std::size_t> which;
    if (!o.animation.empty()) which.push_back(file.animations().find(o.animation));
    std::string played = "none";
    if (!file.animations().empty()) {
        played.clear();
        for (std::size_t i = 0; i < file.animations().animations().size(); ++i)
            if (which.empty() || which[0] == i) played += (played.empty() ? "" : ", ") + file.animations().animations()[i].name;
    }
    if (file.animations().empty() && !o.quiet)
        std::cerr << "hbig render: warning: " << o.scene << " has no animation: every frame shows the same pose\n";

    Progress progress(o.quiet);
    job.progress = [&progress](double f) { progress(f); };
    nlohmann::json per_frame = nlohmann::json::array();
    double pose_ms = 0, bvh_ms = 0, lights_ms = 0, decals_ms = 0, render_ms = 0, write_ms = 0, after_first_render_ms = 0, first_done_ms = 0;
    std::size_t rendered = 0, skipped = 0;
    bool warned = false;
    std::shared_ptr<PreparedScene> prepared;  ///< the Embree scene, updated frame to frame
    std::optional<EntrySets> sets;            ///< the light sampler and decal set, kept while nothing they hold moves
    std::vector<PunctualLight> last_lights;   ///< what sets were built from
    std::vector<Decal> last_decals;
    const bool static_geometry = !file.moves_geometry(which);
    // The frame being written (on a thread of its own) and where it reports.
    std::future<std::pair<std::size_t, double>> pending;
    int pending_index = -1;
    std::string pending_label, pending_path;
    const auto collect = [&] {
        if (!pending.valid()) return;
        const auto [clamped, ms] = pending.get();  // rethrows the write's failure
        write_ms += ms;
        if (pending_index >= 0) per_frame[std::size_t(pending_index)]["time_ms"]["write"] = ms;
        if (!o.quiet) {
            if (clamped) std::cerr << "hbig render: warning: " << clamped << " beauty values clamped to the half-float range\n";
            std::cerr << std::fixed << std::setprecision(3) << "hbig render: " << pending_label << ": wrote "
                      << pending_path << " (write " << ms / 1000 << "s, beside the next frame)\n";
        }
    };
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const int f = frames[i];
        const std::string path = frame_path(o.output, f);
        const std::string label = "frame " + std::to_string(f) + " (" + std::to_string(i + 1) + " of " + std::to_string(frames.size()) + ")";
        if (o.skip_existing && complete_exr_frame(path, f)) {
            ++skipped;
            if (!o.quiet) std::cerr << "hbig render: " << label << ": " << path << " is complete, skipped\n";
            continue;
        }
        auto out = std::make_unique<AtomicOutput>(path);
        const double time = double(f) / o.fps;
        Stopwatch clock;
        // A pose that moves no mesh is read without them; the Embree scene is
        // made once and updated: only meshes that moved are rewritten, and
        // nothing is rebuilt when only lights, cameras or decals move.
        const bool keep_geometry = prepared && static_geometry;
        Scene posed = file.scene_at(time, which, !keep_geometry);
        const double frame_pose_ms = clock.ms();
        clock.restart();
        PreparedScene::Update update{0, true, 0};
        if (!prepared) {
            prepared = std::make_shared<PreparedScene>(std::move(posed), job.threads);
            update.meshes_moved = prepared->scene().meshes.size();
        } else {
            update = prepared->update(std::move(posed), keep_geometry);
        }
        job.scene = prepared;
        const double frame_bvh_ms = clock.ms();
        job.frame.seed = o.frame_seeds == "same" ? o.seed : frame_seed(o.seed, f);
        // Lights and decals that did not move (and geometry whose bounds,
        // which cull them, did not change) keep the entry sets built for the
        // last frame: nothing is rebuilt. They read the scene's records,
        // which update() replaced with equal ones.
        const Scene& now = prepared->scene();
        const bool reuse = sets && keep_geometry && same_lights(last_lights, now.lights) && same_decals(last_decals, now.decals);
        if (reuse) {
            sets->lights_ms = sets->decals_ms = 0;
        } else if (sets) {
            // Into the memory the last frame's sets hold: no reallocation while the counts stay.
            rebuild_entry_sets(*sets, now, job.lookups, job.threads, job.light_sampling);
            last_lights = now.lights;
            last_decals = now.decals;
        } else {
            sets = build_entry_sets(now, job.lookups, job.threads, job.light_sampling);
            last_lights = now.lights;
            last_decals = now.decals;
        }
        progress.frame(label, double(i) / double(frames.size()), 1.0 / double(frames.size()));
        RenderResult result = render(job, *sets);
        if (!o.quiet && !warned)
            for (const std::string& w : result.warnings) std::cerr << "hbig render: warning: " << w << "\n";
        warned = true;
        ExrMetadata meta = render_metadata(job, result);
        meta.ints.push_back({"hbig:frame", f});
        meta.floats.push_back({"hbig:time", float(time)});
        meta.floats.push_back({"hbig:fps", float(o.fps)});
        meta.strings.push_back({"hbig:animation", played});
        // The previous frame's file is done before this one is handed over:
        // one write at a time, beside the next frame's render.
        collect();
        pose_ms += frame_pose_ms;
        bvh_ms += frame_bvh_ms;
        lights_ms += result.times.lights;
        decals_ms += result.times.decals;
        render_ms += result.times.render;
        if (rendered > 0) after_first_render_ms += result.times.render;
        if (!o.stats.empty()) {
            nlohmann::json j = render_stats(job, result);
            j["frame"] = f;
            j["time"] = time;
            j["output"] = path;
            j["time_ms"]["pose"] = frame_pose_ms;
            j["time_ms"]["bvh"] = frame_bvh_ms;
            j["meshes_moved"] = update.meshes_moved;
            j["bvh_rebuilt"] = update.rebuilt;
            j["entry_sets_reused"] = reuse;
            j["lights_rebuilt_in_place"] = !reuse && sets->lights_in_place;
            per_frame.push_back(std::move(j));
        }
        if (!o.quiet)
            std::cerr << std::fixed << std::setprecision(3) << "hbig render: " << label << ": rendered (time " << time << " s; pose "
                      << frame_pose_ms / 1000 << "s, bvh " << frame_bvh_ms / 1000 << "s ("
                      << (update.rebuilt ? "built" : keep_geometry ? "kept" : std::to_string(update.meshes_moved) + " meshes moved")
                      << "), lights " << (reuse ? std::string("kept") : std::to_string(result.times.lights / 1000) + "s") << ", decals "
                      << (reuse ? std::string("kept") : std::to_string(result.times.decals / 1000) + "s") << ", render "
                      << result.times.render / 1000 << "s)\n";
        pending_index = per_frame.empty() ? -1 : int(per_frame.size()) - 1;
        pending_label = label;
        pending_path = path;
        pending = std::async(std::launch::async, [out = std::move(out), image = std::move(result.image), &layers, meta = std::move(meta)] {
            Stopwatch w;
            const std::size_t clamped = write_exr(*out, image, layers, meta);
            return std::make_pair(clamped, w.ms());
        });
        if (rendered == 0) first_done_ms = total.ms();
        ++rendered;
    }
    collect();
    const double total_ms = total.ms();
    // After the first frame: the wall time from its end to the last file
    // written, against the rendering in it.
    const double after_first_ms = rendered > 1 ? total_ms - first_done_ms : 0.0;
    const double outside_share = after_first_ms > 0 ? (after_first_ms - after_first_render_ms) / after_first_ms : 0.0;
    if (!o.stats.empty()) {
        nlohmann::json j;
        j["scene"] = o.scene;
        j["output"] = o.output;
        j["fps"] = o.fps;
        j["animation"] = played;
        j["frames"] = per_frame;
        j["total"] = {{"frames", frames.size()},
                      {"rendered", rendered},
                      {"skipped", skipped},
                      {"outside_render_share_after_first", outside_share},
                      {"time_ms",
                       {{"load", load_ms}, {"image_io", image_io_ms}, {"pose", pose_ms}, {"bvh", bvh_ms}, {"lights_build", lights_ms},
                        {"decals_build", decals_ms}, {"render", render_ms}, {"write", write_ms}, {"total", total_ms}}}};
        write_file_atomically(o.stats, j.dump(2) + "\n");
    }
    if (!o.quiet)
        std::cerr << std::fixed << std::setprecision(3) << "hbig render: sequence of " << frames.size() << " frames (" << rendered
                  << " rendered, " << skipped << " skipped) in " << total_ms / 1000 << "s: load " << load_ms / 1000
                  << "s once; per frame (all frames) pose " << pose_ms / 1000 << "s, bvh " << bvh_ms / 1000 << "s, lights "
                  << lights_ms / 1000 << "s, decals " << decals_ms / 1000 << "s, render " << render_ms / 1000 << "s, write "
                  << write_ms / 1000 << "s; after the first frame " << std::setprecision(1) << 100.0 * outside_share
                  << "% outside rendering\n";
    return 0;
}

/// What run_render checks before it loads the scene (the options, the
/// frames and the output pattern), and nothing else: `hbig farm submit`
/// checks the options its tasks will render with.
int check_render(const RenderOptions& o)
{
    if (!o.frames.empty()) {
        const std::vector<int> frames = parse_frames(o.frames);
        if (frames.size() > 1 && !has_frame_field(o.output))
            throw Error("-o " + o.output + ": " + std::to_string(frames.size()) +
                        " frames need a run of # in the output name for the frame number (e.g. shot.####.exr)");
        if (std::filesystem::path(frame_path(o.output, frames.front())).extension() != ".exr")
            throw Error(o.output + ": a sequence's outputs must end in .exr");
    }
    const RenderJob job = make_job(o);
    parse_aov(o.aov);
    validate(job);
    return 0;
}

}  // namespace

void check_render_arguments(const std::vector<std::string>& args)
{
    CLI::App app("hbig");
    int status = 0;
    add_render_command(app, status, true);
    std::vector<std::string> argv{"render"};
    argv.insert(argv.end(), args.begin(), args.end());
    std::reverse(argv.begin(), argv.end());  // CLI11 takes them last first
    try {
        app.parse(argv);
    } catch (const CLI::ParseError& e) {
        throw Error(std::string("render options: ") + e.what());
    }
}

void add_render_command(CLI::App& app, int& status, bool check_only)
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
    r->add_flag("--profile", o->profile,
                "Time the parts of every path (rays, light lookup, shadow rays, decals, shading) and print their shares of the "
                "path tracing time (also --stats' profile_share); the same image, a few percent slower");
    r->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    r->add_option("--camera", o->camera, "Camera name or index (default: the scene's first)");
    add_strategy_option(r, "--lights", o->lights, EntryUse::Lights, "Light lookup strategy");
    add_strategy_option(r, "--decals", o->decals, EntryUse::Decals, "Decal lookup strategy");
    add_lookup_options(r, o->lookup,
                       {LookupOptionSet::Build | LookupOptionSet::Resolution | LookupOptionSet::Toggles, "Build and render threads"});
    r->add_option("--max-depth", o->max_depth, "Bounces (0 = direct light at the first hit only)")
        ->check(CLI::Range(0, 1024))
        ->capture_default_str();
    std::vector<std::string> samplers;
    for (const LightSamplerRow& row : light_sampler_table()) samplers.emplace_back(row.name);
    r->add_option("--light-sampling", o->light_sampling, "Which lights next-event estimation evaluates at a shading point:\n" + light_sampler_help())
        ->check(CLI::IsMember(samplers))
        ->capture_default_str();
    r->add_option("--light-samples", o->light_samples,
                  "Lights drawn per shading point, by the samplers that draw (default: 8 for slc-one and pou, 1 for the others)")
        ->check(CLI::Range(1, kMaxLightSamples));
    r->add_option("--light-units", o->light_units,
                  "How the file's KHR_lights_punctual intensities read: photometric, as glTF says (candela; directional lights "
                  "lux), converted to W/sr and W/m^2 at 683 lm/W as Blender does; radiometric: the number taken as W/sr and W/m^2 "
                  "(files written for hbig before this reading). Emission and environments are radiance either way")
        ->check(CLI::IsMember({"photometric", "radiometric"}))
        ->capture_default_str();
    r->add_option("--env", o->env,
                  "Environment light: a lat-long OpenEXR or Radiance .hdr (linear radiance, +Y up, the image's centre looking "
                  "down -Z), importance-sampled");
    r->add_option("--env-color", o->env_color, "Environment light of one colour R,G,B (instead of --env)");
    r->add_option("--env-intensity", o->env_intensity, "Scale of the environment's radiance")
        ->check(CLI::Range(0.0f, 1e30f))
        ->capture_default_str();
    r->add_option("--light-cutoff", o->cutoff,
                  "tau: radius of a light without range sqrt(max(color * intensity) / tau), a cut for all and one (biased), the "
                  "radius at random number 1 for slc and slc-one (unbiased: larger is faster and noisier); 0: no cutoff (every "
                  "such light lights every point: the converged reference, slow). Default: 5/256; slc and slc-one choose tau for the "
                  "scene (about 48 such lights in range of a point)")
        ->check(CLI::Range(0.0f, 1e9f));
    r->add_option("--frames", o->frames,
                  "Render a sequence: frames as render managers write them (12, 1-240, 1-240x2 for every second, comma lists); "
                  "-o names each with its run of # replaced by the zero-padded frame number (shot.####.exr). Frame f shows the "
                  "file's animations at time f / --fps; without --frames the rest pose is rendered");
    r->add_option("--fps", o->fps, "Frames per second of --frames (frame f shows time f / fps)")
        ->check(CLI::Range(1e-3, 1e6))
        ->capture_default_str();
    r->add_option("--animation", o->animation, "The animation to play, by name or index (default: all of them, together)");
    r->add_option("--frame-seeds", o->frame_seeds,
                  "decorrelated: each frame's noise from a hash of --seed and the frame (a frame alone renders as in its "
                  "sequence); same: every frame with --seed")
        ->check(CLI::IsMember({"decorrelated", "same"}))
        ->capture_default_str();
    r->add_flag("--skip-existing", o->skip_existing, "Skip frames whose output exists and is a complete EXR of that frame (retries)");
    r->add_option("--cropwindow", o->cropwindow, "Render x0,x1,y0,y1 (fractions of the frame); the EXR keeps the full display window");
    r->add_option("--pixelbounds", o->pixelbounds, "Render pixels [x0,x1) x [y0,y1)");
    r->add_option("--aov", o->aov, "Data layers: all, none, or a list of albedo,normal,z,lights,decals")->capture_default_str();
    r->add_option("--stats", o->stats, "Write render figures as JSON to this file");
    r->add_flag("--half", o->half, "Write the beauty as half floats (clamped, with a warning); data layers stay float");
    r->add_flag("--quiet", o->quiet, "No progress, warnings or summary");
    r->callback([o, &status, check_only] { status = check_only ? check_render(*o) : run_render(*o); });
}

}  // namespace hbig
