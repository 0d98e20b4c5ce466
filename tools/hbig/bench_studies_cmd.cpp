// The rendering studies of `hbig bench` (DESIGN.md §8, §11; the paper's
// Figures 5-7 and Table 2): every strategy renders the same scene and frame
// in this process, one after another, so the ratios are side by side.
//
//   lights    render time against light count, path traced and multi-view
//   decals    the same for decals, with embree-anyhit:4's error
//   ablation  HBIG sort x hierarchy at 65,536 lights: phase, render and total times
//   error     run time against error: light cutoff, all/one light sampling
//             across spp, embree-anyhit:K, HBIG resolution
//
// Each writes OUT.csv and OUT.json (every row names strategy, builder, entry
// count, resolution, threads and machine) and OUT_*.png, and prints a table
// and the ratios. Scenes are scattered once into --work and reused.
#include "util/atomic_file.h"
#include "bench_common.h"
#include "bench_render.h"
#include "commands.h"

#include "scene/light.h"

#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

namespace hbig {
namespace {

struct StudyOptions {
    std::string out, work = "bench_work", scene;
    unsigned threads = 2;
    std::string build = "cpu";
    bool quick = false, paper = false;
};

void add_common(CLI::App* c, StudyOptions& o, const std::string& out)
{
    o.out = out;
    c->add_option("--out", o.out, "Output prefix: OUT.csv, OUT.json, OUT_*.png")->capture_default_str();
    c->add_option("--work", o.work, "Folder for the scattered scenes (made once, reused)")->capture_default_str();
    c->add_option("--scene", o.scene, "Base scene to scatter into (default: the built-in atrium)");
    c->add_option("--threads", o.threads, "Build and render threads")->check(CLI::Range(1u, 4096u))->capture_default_str();
    c->add_option("--build", o.build, "HBIG builder")->check(CLI::IsMember({"cpu", "gpu"}))->capture_default_str();
    c->add_flag("--quick", o.quick, "Tiny sizes (for the test that keeps the tool working)");
    c->add_flag("--paper", o.paper, "The paper's sizes (1920x1080 frames, 16x8 quilts of 256x256)");
}

Backend backend(const StudyOptions& o) { return o.build == "gpu" ? Backend::Gpu : Backend::Cpu; }

/// The path-traced frame of a study (1 spp, max depth 1, every light in range sampled).
bench::Frame path_frame(const StudyOptions& o)
{
    bench::Frame f;
    f.width = o.quick ? 48 : o.paper ? 1920 : 480;
    f.height = o.quick ? 27 : o.paper ? 1080 : 270;
    f.threads = o.threads;
    f.integrator.max_depth = 1;
    return f;
}

bench::Frame quilt_frame(const StudyOptions& o)
{
    if (o.quick) return bench::multiview_frame(16, 16, 4, 2, o.threads);
    if (o.paper) return bench::multiview_frame(256, 256, 16, 8, o.threads);
    return bench::multiview_frame(128, 128, 8, 4, o.threads);
}

std::string frame_name(const bench::Frame& f)
{
    std::ostringstream s;
    if (f.cols * f.rows > 1) s << f.cols << "x" << f.rows << " views of ";
    s << f.width << "x" << f.height << ", " << f.spp << " spp, max depth " << f.integrator.max_depth
      << (f.integrator.shadows ? "" : ", no shadows") << (f.integrator.shade_candidates ? ", every candidate shaded" : "");
    return s.str();
}

nlohmann::json frame_json(const bench::Frame& f)
{
    return {{"view_width", f.width},   {"view_height", f.height}, {"views", {f.cols, f.rows}},
            {"view_offset", f.offset}, {"spp", f.spp},            {"max_depth", f.integrator.max_depth},
            {"shadows", f.integrator.shadows}, {"shade_candidates", f.integrator.shade_candidates},
            {"light_sampling", f.integrator.light_sampling == LightSampling::All ? "all" : "one"}};
}

void write_results(const StudyOptions& o, const bench::Table& table, nlohmann::json context)
{
    write_file_atomically(o.out + ".csv", table.csv());
    write_file_atomically(o.out + ".json", table.json(context).dump(2) + "\n");
    std::cout << "wrote " << o.out << ".csv, " << o.out << ".json\n";
}

void plot(const StudyOptions& o, const std::string& suffix, const std::string& title, const std::string& xlabel,
          const std::string& ylabel, const std::map<std::string, std::vector<std::pair<double, double>>>& curves, bool logx,
          bool logy)
{
    std::vector<bench::Series> series;
    for (const auto& [label, points] : curves) series.push_back({label, points});
    bench::plot_png(o.out + "_" + suffix + ".png", title + " (" + bench::machine_name() + ", " + std::to_string(o.threads) + " threads)",
                    xlabel, ylabel, series, logx, logy);
}

std::string builder_of(const bench::RenderRun& r, const std::string& spec)
{
    return spec == "hbig" ? r.lights_stats.backend : std::string("cpu");
}

/// "x.xx" ratio text.
std::string ratio(double a, double b)
{
    std::ostringstream s;
    s << std::fixed << std::setprecision(2) << (b > 0 ? a / b : 0.0) << "x";
    return s.str();
}

// ---------------------------------------------------------------- lights

struct LightsOptions : StudyOptions {
    std::vector<std::uint32_t> counts{1024, 4096, 16384, 65536};
    std::uint32_t brute_max = 16384;
};

int run_lights(LightsOptions o)
{
    if (o.quick) o.counts = {256, 1024};
    const std::string machine = bench::machine_name();
    // brute first: the reference where it runs (else hbig, the next).
    const std::vector<std::string> specs{"brute", "hbig", "grid:16", "grid:32", "embree"};
    const std::vector<std::pair<std::string, bench::Frame>> contexts{{"path", path_frame(o)}, {"multiview", quilt_frame(o)}};
    std::cout << "hbig bench lights: " << machine << ", " << o.threads << " threads\n";
    for (const auto& [name, f] : contexts) std::cout << "  " << name << ": " << frame_name(f) << "\n";
    bench::Table table({"machine", "threads", "context", "strategy", "builder", "lights", "entries", "resolution", "width", "height",
                        "views", "build_ms", "render_ms", "total_ms", "candidates_per_point", "in_range_per_point",
                        "same_image_as", "identical"});
    std::map<std::string, std::map<std::string, std::vector<std::pair<double, double>>>> curves;
    std::map<std::string, std::map<std::string, bench::RenderRun>> last;  // context -> strategy, at the largest count
    std::cout << "\n" << std::left << std::setw(10) << "context" << std::setw(9) << "strategy" << std::right << std::setw(7) << "lights"
              << std::setw(10) << "build ms" << std::setw(11) << "render ms" << std::setw(11) << "total ms" << std::setw(8) << "cand."
              << std::setw(8) << "range" << "  image\n";
    for (std::uint32_t n : o.counts) {
        const bench::LoadedScene scene(bench::scattered_scene(o.work, o.scene, n, 0), o.threads);
        for (const auto& [context, frame] : contexts) {
            std::optional<bench::RenderRun> reference;
            std::string reference_name;
            for (const std::string& spec : specs) {
                if (spec == "brute" && n > o.brute_max) continue;
                bench::Strategies st;
                st.lights = spec;
                st.backend = backend(o);
                st.build_repeats = spec == "brute" ? 1 : 3;
                bench::RenderRun r = bench::render_with(scene, st, frame);
                bool identical = true;
                if (reference) identical = bench::image_error(r.image, reference->image).identical;
                const double total = r.lights_build_ms + r.render_ms;
                table.add({machine, o.threads, context, spec, builder_of(r, spec), n, r.light_entries, kDefaultResolution,
                           frame.width * frame.cols, frame.height * frame.rows, frame.cols * frame.rows, r.lights_build_ms, r.render_ms,
                           total, r.candidates_per_point(), r.in_range_per_point(), reference ? reference_name : spec, identical});
                curves[context][spec].push_back({double(n), r.render_ms});
                std::cout << std::left << std::setw(10) << context << std::setw(9) << spec << std::right << std::setw(7) << n
                          << std::fixed << std::setprecision(1) << std::setw(10) << r.lights_build_ms << std::setw(11) << r.render_ms
                          << std::setw(11) << total << std::setw(8) << r.candidates_per_point() << std::setw(8)
                          << r.in_range_per_point() << "  " << (!reference ? "reference" : identical ? "= " + reference_name : "DIFFERS")
                          << "\n";
                if (n == o.counts.back()) last[context][spec] = r;
                if (!reference) {
                    reference_name = spec;
                    reference = std::move(r);
                }
            }
        }
    }
    std::cout << "\nat " << o.counts.back() << " lights:\n";
    nlohmann::json ratios;
    for (const auto& [context, runs] : last) {
        const bench::RenderRun& h = runs.at("hbig");
        for (const auto& [spec, r] : runs) {
            if (spec == "hbig") continue;
            std::cout << "  " << std::left << std::setw(10) << context << std::setw(8) << spec << " / hbig: render "
                      << ratio(r.render_ms, h.render_ms) << ", build + render "
                      << ratio(r.render_ms + r.lights_build_ms, h.render_ms + h.lights_build_ms) << "\n";
            ratios[context][spec] = {{"render", r.render_ms / h.render_ms},
                                     {"total", (r.render_ms + r.lights_build_ms) / (h.render_ms + h.lights_build_ms)}};
        }
    }
    nlohmann::json context{{"machine", machine}, {"threads", o.threads}, {"counts", o.counts}, {"ratios_at_largest", ratios}};
    for (const auto& [name, f] : contexts) context["frames"][name] = frame_json(f);
    write_results(o, table, context);
    plot(o, "path", "Path traced: render time", "lights", "ms", curves["path"], true, true);
    plot(o, "multiview", "Multi-view: render time", "lights", "ms", curves["multiview"], true, true);
    return 0;
}

// ---------------------------------------------------------------- decals

struct DecalsOptions : StudyOptions {
    std::vector<std::uint32_t> counts{1024, 4096, 16384, 65536};
    std::uint32_t lights = 1024, brute_max = 4096;
};

int run_decals(DecalsOptions o)
{
    if (o.quick) {
        o.counts = {256, 1024};
        o.lights = 64;
    }
    const std::string machine = bench::machine_name();
    const std::vector<std::string> specs{"brute", "hbig", "grid:16", "grid:32", "embree", "embree-anyhit:4"};
    const bench::Frame frame = path_frame(o);
    std::cout << "hbig bench decals: " << machine << ", " << o.threads << " threads, " << frame_name(frame) << ", " << o.lights
              << " lights (hbig)\n\n";
    bench::Table table({"machine", "threads", "strategy", "builder", "decals", "entries", "resolution", "width", "height",
                        "lookup_build_ms", "decal_build_ms", "render_ms", "decal_candidates_per_point", "decals_applied_per_point",
                        "decals_dropped", "reference", "differing_pixels_percent", "rmse"});
    std::map<std::string, std::vector<std::pair<double, double>>> render_curves, build_curves, error_curves;
    std::map<std::string, bench::RenderRun> last;
    std::cout << std::left << std::setw(16) << "strategy" << std::right << std::setw(7) << "decals" << std::setw(12) << "lookup ms"
              << std::setw(11) << "decal ms" << std::setw(11) << "render ms" << std::setw(8) << "cand." << std::setw(9) << "applied"
              << std::setw(10) << "dropped" << std::setw(10) << "differ %" << std::setw(10) << "RMSE" << "\n";
    for (std::uint32_t n : o.counts) {
        const bench::LoadedScene scene(bench::scattered_scene(o.work, o.scene, o.lights, n), o.threads);
        std::optional<bench::RenderRun> reference;
        std::string reference_name;
        for (const std::string& spec : specs) {
            if (spec == "brute" && n > o.brute_max) continue;
            bench::Strategies st;
            st.decals = spec;
            st.backend = backend(o);
            st.build_repeats = spec == "brute" ? 1 : 3;
            bench::RenderRun r = bench::render_with(scene, st, frame);
            const bench::ImageError e = reference ? bench::image_error(r.image, reference->image) : bench::ImageError{0, 0, true};
            table.add({machine, o.threads, spec, spec == "hbig" ? r.decals_stats.backend : std::string("cpu"), n, r.decal_entries,
                       kDefaultResolution, frame.width, frame.height, r.decals_stats.build_ms, r.decals_build_ms, r.render_ms,
                       r.decal_candidates_per_point(), r.decals_applied_per_point(), r.counters.paths.decals_dropped,
                       reference ? reference_name : spec, 100.0 * e.differing_fraction, e.rmse});
            render_curves[spec].push_back({double(n), r.render_ms});
            build_curves[spec].push_back({double(n), r.decals_stats.build_ms});
            if (spec.starts_with("embree-anyhit")) error_curves[spec + " differing pixels %"].push_back({double(n), 100.0 * e.differing_fraction});
            std::cout << std::left << std::setw(16) << spec << std::right << std::setw(7) << n << std::fixed << std::setprecision(2)
                      << std::setw(12) << r.decals_stats.build_ms << std::setw(11) << r.decals_build_ms << std::setprecision(1)
                      << std::setw(11) << r.render_ms << std::setw(8) << r.decal_candidates_per_point() << std::setprecision(3)
                      << std::setw(9) << r.decals_applied_per_point() << std::setw(10) << r.counters.paths.decals_dropped
                      << std::setprecision(2) << std::setw(10) << 100.0 * e.differing_fraction << std::setprecision(4) << std::setw(10)
                      << e.rmse << (reference ? "" : "  (reference)") << "\n";
            if (n == o.counts.back()) last[spec] = r;
            if (!reference) {
                reference_name = spec;
                reference = std::move(r);
            }
        }
    }
    const bench::RenderRun& h = last.at("hbig");
    std::cout << "\nat " << o.counts.back() << " decals:\n";
    nlohmann::json ratios;
    for (const auto& [spec, r] : last) {
        if (spec == "hbig") continue;
        std::cout << "  " << std::left << std::setw(16) << spec << " / hbig: lookup build " << ratio(r.decals_stats.build_ms, h.decals_stats.build_ms)
                  << ", decal build " << ratio(r.decals_build_ms, h.decals_build_ms) << ", render " << ratio(r.render_ms, h.render_ms) << "\n";
        ratios[spec] = {{"lookup_build", r.decals_stats.build_ms / h.decals_stats.build_ms},
                        {"decal_build", r.decals_build_ms / h.decals_build_ms},
                        {"render", r.render_ms / h.render_ms}};
    }
    write_results(o, table,
                  {{"machine", machine}, {"threads", o.threads}, {"counts", o.counts}, {"lights", o.lights}, {"frame", frame_json(frame)},
                   {"ratios_at_largest", ratios}});
    plot(o, "render", "Decals: render time", "decals", "ms", render_curves, true, true);
    plot(o, "build", "Decals: lookup build time", "decals", "ms", build_curves, true, true);
    plot(o, "error", "embree-anyhit:4 against the exact result", "decals", "% of pixels that differ", error_curves, true, false);
    return 0;
}

// ---------------------------------------------------------------- ablation

struct AblationOptions : StudyOptions {
    std::uint32_t lights = 65536;
};

int run_ablation(AblationOptions o)
{
    if (o.quick) o.lights = 2048;
    const std::string machine = bench::machine_name();
    const std::vector<std::pair<std::string, bench::Frame>> contexts{{"multiview", quilt_frame(o)}, {"path", path_frame(o)}};
    std::cout << "hbig bench ablation: " << machine << ", " << o.threads << " threads, " << o.lights << " lights (sort and hierarchy on/off)\n";
    for (const auto& [name, f] : contexts) std::cout << "  " << name << ": " << frame_name(f) << "\n";
    const bench::LoadedScene scene(bench::scattered_scene(o.work, o.scene, o.lights, 0), o.threads);
    bench::Table table({"machine", "threads", "context", "strategy", "builder", "lights", "entries", "resolution", "sort", "hierarchy",
                        "sort_ms", "ranges_ms", "bitmask_ms", "hierarchy_ms", "build_ms", "render_ms", "total_ms", "candidates_per_point",
                        "query_points", "query_ms"});
    std::cout << "\n" << std::left << std::setw(10) << "context" << std::setw(18) << "variant" << std::right << std::setw(8) << "sort"
              << std::setw(8) << "range" << std::setw(9) << "bitmask" << std::setw(8) << "hier." << std::setw(9) << "build" << std::setw(10)
              << "render" << std::setw(10) << "total" << std::setw(10) << "queries"
              << "  (ms; queries: the first hits' lookups alone; hier. is 0 for the CPU build, whose bitmask sweep writes the hierarchy)\n";
    nlohmann::json ratios, query_ratios;
    for (const auto& [context, frame] : contexts) {
        std::map<std::string, double> render, queries;
        const std::vector<glm::vec3> points = bench::first_hits(scene, frame);
        for (const auto& [sort, hier] : {std::pair(true, true), std::pair(true, false), std::pair(false, true), std::pair(false, false)}) {
            bench::Strategies st;
            st.backend = backend(o);
            st.hbig.sort = sort ? Toggle::On : Toggle::Off;
            st.hbig.hierarchy = hier ? Toggle::On : Toggle::Off;
            st.query_points = &points;
            const bench::RenderRun r = bench::render_with(scene, st, frame);
            const std::string variant = sort && hier ? "sorted + hierarchy" : sort ? "sorted only" : hier ? "hierarchy only" : "plain";
            const BuildTimings& p = r.lights_stats.phases;
            table.add({machine, o.threads, context, "hbig", r.lights_stats.backend, o.lights, r.light_entries, kDefaultResolution, sort, hier,
                       p.sort_ms, p.ranges_ms, p.bitmask_ms, p.hierarchy_ms, r.lights_build_ms, r.render_ms, r.lights_build_ms + r.render_ms,
                       r.candidates_per_point(), points.size(), r.query_ms});
            render[variant] = r.render_ms;
            queries[variant] = r.query_ms;
            std::cout << std::left << std::setw(10) << context << std::setw(18) << variant << std::right << std::fixed
                      << std::setprecision(2) << std::setw(8) << p.sort_ms << std::setw(8) << p.ranges_ms << std::setw(9) << p.bitmask_ms
                      << std::setw(8) << p.hierarchy_ms << std::setw(9) << r.lights_build_ms << std::setprecision(1) << std::setw(10)
                      << r.render_ms << std::setw(10) << r.lights_build_ms + r.render_ms << std::setw(10) << r.query_ms << "\n";
        }
        for (const char* other : {"sorted only", "hierarchy only", "plain"}) {
            std::cout << "  " << context << ": " << other << " / sorted + hierarchy: render " << ratio(render[other], render["sorted + hierarchy"])
                      << ", first-hit queries alone " << ratio(queries[other], queries["sorted + hierarchy"]) << "\n";
            ratios[context][other] = render[other] / render["sorted + hierarchy"];
            query_ratios[context][other] = queries[other] / queries["sorted + hierarchy"];
        }
    }
    nlohmann::json context{{"machine", machine}, {"threads", o.threads}, {"lights", o.lights}, {"render_ratios", ratios},
                           {"query_ratios", query_ratios}};
    for (const auto& [name, f] : contexts) context["frames"][name] = frame_json(f);
    write_results(o, table, context);
    return 0;
}

// ---------------------------------------------------------------- error

struct ErrorOptions : StudyOptions {
    std::uint32_t lights = 16384, decals = 16384;
    float reference_cutoff = 0.25f;  ///< of the default cutoff
};

int run_error(ErrorOptions o)
{
    if (o.quick) o.lights = o.decals = 512;
    const std::string machine = bench::machine_name();
    bench::Frame frame = path_frame(o);
    if (!o.paper && !o.quick) {
        frame.width = 240;
        frame.height = 135;
    }
    std::cout << "hbig bench error: " << machine << ", " << o.threads << " threads, " << frame_name(frame) << "\n";
    bench::Table table({"machine", "threads", "study", "strategy", "builder", "entries", "resolution", "parameter", "value", "spp",
                        "build_ms", "render_ms", "bytes", "candidates_per_point", "in_range_per_point", "decal_candidates_per_point",
                        "decals_applied_per_point", "decals_dropped", "rmse",
                        "differing_pixels_percent"});
    std::map<std::string, std::vector<std::pair<double, double>>> cutoff_curve, sampling_curves, anyhit_curve, resolution_curve;
    const bench::LoadedScene lit(bench::scattered_scene(o.work, o.scene, o.lights, 0), o.threads);
    const auto row = [&](const std::string& study, const std::string& spec, const std::string& parameter, double value,
                         const bench::Frame& f, const bench::RenderRun& r, const bench::ImageError& e, std::size_t entries,
                         const LookupStats& stats, double build_ms, std::uint32_t resolution) {
        table.add({machine, o.threads, study, spec, stats.backend, entries, resolution, parameter, value, f.spp, build_ms, r.render_ms,
                   stats.memory_bytes, r.candidates_per_point(), r.in_range_per_point(), r.decal_candidates_per_point(),
                   r.decals_applied_per_point(), r.counters.paths.decals_dropped, e.rmse,
                   100.0 * e.differing_fraction});
        std::cout << std::left << std::setw(11) << study << std::setw(16) << spec << std::setw(10) << parameter << std::right
                  << std::setw(10) << std::setprecision(4) << std::defaultfloat << value << std::fixed << std::setprecision(1)
                  << std::setw(6) << f.spp << std::setw(10) << build_ms << std::setw(10) << r.render_ms << std::setw(8)
                  << (study == "anyhit" ? r.decal_candidates_per_point() : r.candidates_per_point()) << std::setprecision(5)
                  << std::setw(11) << e.rmse << std::setprecision(2) << std::setw(9)
                  << 100.0 * e.differing_fraction << "\n";
    };
    std::cout << "\n" << std::left << std::setw(11) << "study" << std::setw(16) << "strategy" << std::setw(10) << "parameter" << std::right
              << std::setw(10) << "value" << std::setw(6) << "spp" << std::setw(10) << "build ms" << std::setw(10) << "render ms"
              << std::setw(8) << "cand." << std::setw(11) << "RMSE" << std::setw(9) << "differ%" << "\n";

    // (a) The light cutoff against a reference with a smaller one (2x the radius by default).
    {
        bench::Strategies st;
        st.backend = backend(o);
        st.cutoff = kDefaultLightCutoff * o.reference_cutoff;
        const bench::RenderRun reference = bench::render_with(lit, st, frame);
        for (float scale : {16.0f, 8.0f, 4.0f, 2.0f, 1.0f, 0.5f}) {
            if (scale <= o.reference_cutoff) continue;
            st.cutoff = kDefaultLightCutoff * scale;
            const bench::RenderRun r = bench::render_with(lit, st, frame);
            const bench::ImageError e = bench::image_error(r.image, reference.image);
            row("cutoff", "hbig", "cutoff", st.cutoff, frame, r, e, r.light_entries, r.lights_stats, r.lights_build_ms, kDefaultResolution);
            cutoff_curve["hbig, cutoff x0.5 .. x16 of the default"].push_back({r.render_ms, e.rmse});
        }
    }
    // (b) Light sampling all against one across spp, against a high-spp reference.
    {
        bench::Strategies st;
        st.backend = backend(o);
        bench::Frame f = frame;
        f.spp = o.quick ? 8 : 64;
        const bench::RenderRun reference = bench::render_with(lit, st, f);
        const std::vector<int> spps = o.quick ? std::vector<int>{1, 2} : std::vector<int>{1, 2, 4, 8, 16};
        for (LightSampling sampling : {LightSampling::All, LightSampling::One})
            for (int spp : spps) {
                f.spp = spp;
                f.seed = 1;  // independent of the reference's samples
                f.integrator.light_sampling = sampling;
                const bench::RenderRun r = bench::render_with(lit, st, f);
                const bench::ImageError e = bench::image_error(r.image, reference.image);
                const std::string name = sampling == LightSampling::All ? "all" : "one";
                row("sampling", "hbig", name, spp, f, r, e, r.light_entries, r.lights_stats, r.lights_build_ms, kDefaultResolution);
                sampling_curves["--light-sampling " + name].push_back({r.render_ms, e.rmse});
            }
    }
    // (c) embree-anyhit:K against the exact decal result.
    {
        const bench::LoadedScene decorated(bench::scattered_scene(o.work, o.scene, std::min<std::uint32_t>(o.lights, 1024), o.decals), o.threads);
        bench::Strategies st;
        st.backend = backend(o);
        st.decals = "embree";
        const bench::RenderRun exact = bench::render_with(decorated, st, frame);
        row("anyhit", "embree", "K", 0, frame, exact, bench::ImageError{0, 0, true}, exact.decal_entries, exact.decals_stats,
            exact.decals_stats.build_ms, kDefaultResolution);
        for (int k : {1, 2, 4, 8}) {
            st.decals = "embree-anyhit:" + std::to_string(k);
            const bench::RenderRun r = bench::render_with(decorated, st, frame);
            const bench::ImageError e = bench::image_error(r.image, exact.image);
            row("anyhit", st.decals, "K", k, frame, r, e, r.decal_entries, r.decals_stats, r.decals_stats.build_ms, kDefaultResolution);
            anyhit_curve["embree-anyhit:K, RMSE against embree"].push_back({double(k), e.rmse});
        }
    }
    // (d) HBIG resolution: build time, memory, candidates and render time.
    {
        const bench::LoadedScene many(bench::scattered_scene(o.work, o.scene, o.quick ? 1024 : 65536, 0), o.threads);
        bench::Strategies st;
        st.backend = backend(o);
        std::optional<bench::RenderRun> reference;
        const std::vector<std::uint32_t> resolutions =
            o.quick ? std::vector<std::uint32_t>{32, 128} : std::vector<std::uint32_t>{32, 64, 128, 256, 512, 1024, 2048};
        for (std::uint32_t res : resolutions) {
            st.hbig.resolution = res;
            bench::RenderRun r = bench::render_with(many, st, frame);
            const bench::ImageError e = reference ? bench::image_error(r.image, reference->image) : bench::ImageError{0, 0, true};
            row("resolution", "hbig", "R", res, frame, r, e, r.light_entries, r.lights_stats, r.lights_build_ms, res);
            resolution_curve["render ms"].push_back({double(res), r.render_ms});
            resolution_curve["build ms x 10"].push_back({double(res), 10.0 * r.lights_build_ms});
            resolution_curve["candidates per point"].push_back({double(res), r.candidates_per_point()});
            if (!reference) reference = std::move(r);
        }
    }
    write_results(o, table, {{"machine", machine}, {"threads", o.threads}, {"lights", o.lights}, {"decals", o.decals},
                             {"frame", frame_json(frame)}, {"reference_cutoff", kDefaultLightCutoff * o.reference_cutoff}});
    plot(o, "cutoff", "Light cutoff: RMSE against a smaller cutoff's image", "render ms", "RMSE", cutoff_curve, false, true);
    plot(o, "sampling", "All against one light per shading point", "render ms", "RMSE", sampling_curves, true, true);
    plot(o, "anyhit", "embree-anyhit:K against the exact decals", "K", "RMSE", anyhit_curve, true, false);
    plot(o, "resolution", "HBIG resolution", "R (slabs per axis)", "", resolution_curve, true, true);
    return 0;
}

}  // namespace

void add_bench_studies_commands(CLI::App& app, int& status)
{
    CLI::App* bench = app.get_subcommand("bench");
    {
        auto o = std::make_shared<LightsOptions>();
        CLI::App* c = bench->add_subcommand("lights", "Render time against light count, path traced and multi-view (Figures 5, 6)");
        add_common(c, *o, "bench_lights");
        c->add_option("--counts", o->counts, "Light counts")->capture_default_str();
        c->add_option("--brute-max", o->brute_max, "Largest count brute renders")->capture_default_str();
        c->callback([o, &status] { status = run_lights(*o); });
    }
    {
        auto o = std::make_shared<DecalsOptions>();
        CLI::App* c = bench->add_subcommand("decals", "Decal build and render time, and embree-anyhit:4's error (Figure 7)");
        add_common(c, *o, "bench_decals");
        c->add_option("--counts", o->counts, "Decal counts")->capture_default_str();
        c->add_option("--lights", o->lights, "Scattered lights (hbig)")->capture_default_str();
        c->add_option("--brute-max", o->brute_max, "Largest count brute renders (above it, the reference is embree)")->capture_default_str();
        c->callback([o, &status] { status = run_decals(*o); });
    }
    {
        auto o = std::make_shared<AblationOptions>();
        CLI::App* c = bench->add_subcommand("ablation", "HBIG sort x hierarchy: phase, render and total times (Table 2)");
        add_common(c, *o, "bench_ablation");
        c->add_option("--lights", o->lights, "Scattered lights")->capture_default_str();
        c->callback([o, &status] { status = run_ablation(*o); });
    }
    {
        auto o = std::make_shared<ErrorOptions>();
        CLI::App* c = bench->add_subcommand("error", "Run time against error: cutoff, light sampling, embree-anyhit:K, resolution");
        add_common(c, *o, "bench_error");
        c->add_option("--lights", o->lights, "Scattered lights")->capture_default_str();
        c->add_option("--decals", o->decals, "Scattered decals (embree-anyhit:K study)")->capture_default_str();
        c->add_option("--reference-cutoff", o->reference_cutoff, "The cutoff study's reference cutoff, as a fraction of the default")
            ->check(CLI::Range(1e-3f, 1.0f))
            ->capture_default_str();
        c->callback([o, &status] { status = run_error(*o); });
    }
}

}  // namespace hbig
