// hbig bench stress: numerical stability of every exact lookup strategy when
// the same lights are translated far from the origin (0, then 1e0 .. 1e7): false
// negatives against the direct containment test (must be 0), candidates per
// point and the share of points whose exact answer changed against the
// scene at the origin (float spacing grows with the offset). Writes CSV,
// JSON and a PNG of candidates per point against the offset.
#include "util/atomic_file.h"
#include "bench_common.h"
#include "bench_render.h"
#include <hbig/error.h>
#include "commands.h"

#include "lookup/registry.h"
#include "scene/gltf_loader.h"

#include <charconv>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <thread>

namespace hbig {
namespace {

struct BenchStressOptions {
    std::uint32_t entries = 16384;
    std::size_t points = 20000;
    int max_exponent = 7;
    std::uint32_t resolution = 512;
    std::uint64_t seed = 1;
    std::string vk_device, csv = "bench_stress.csv", json = "bench_stress.json", png = "bench_stress.png";
    /// The rendered part: lights scattered in the atrium (0: none), frame, work folder.
    std::uint32_t render_lights = 4096;
    std::string render_res = "160x90", work = "bench_work", render_csv = "bench_stress_render.csv";
    bool quick = false;
};

/// Translates boxes and points by `offset` on every axis (in float, as a scene file would hold them).
Vec3 moved(Vec3 p, float offset) { return {p.x + offset, p.y + offset, p.z + offset}; }

/// Probe points: half uniform in the room, half exactly on box faces and corners.
std::vector<Vec3> probes(const std::vector<Box>& boxes, std::size_t m, std::uint64_t seed)
{
    std::vector<Vec3> p = bench::room_points(m / 2, seed);
    std::mt19937_64 rng(seed + 1);
    std::uniform_int_distribution<std::size_t> pick(0, boxes.size() - 1);
    std::uniform_int_distribution<int> side(0, 2);
    std::uniform_real_distribution<float> u01(0, 1);
    while (p.size() < m) {
        const Box& b = boxes[pick(rng)];
        Vec3 v;
        for (int a = 0; a < 3; ++a) {
            const int s = side(rng);
            v[a] = s == 0 ? b.lo[a] : s == 1 ? b.hi[a] : b.lo[a] + u01(rng) * (b.hi[a] - b.lo[a]);
        }
        p.push_back(v);
    }
    return p;
}

void print_notice(const std::string& s) { std::cerr << s << "\n"; }

/// The atrium with render_lights scattered lights, translated like the boxes
/// above, path traced by every exact strategy: each offset's image must be
/// the same for every strategy (brute's), and its difference to the image at
/// the origin shows what float spacing alone does to the scene.
nlohmann::json render_stress(const BenchStressOptions& o, const std::string& machine)
{
    bench::Frame frame;
    const std::size_t x = o.render_res.find('x');
    const auto number = [](std::string_view t, int& v) {
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        return ec == std::errc() && end == t.data() + t.size() && v >= 1 && v <= 8192;
    };
    if (x == std::string::npos || !number(std::string_view(o.render_res).substr(0, x), frame.width) ||
        !number(std::string_view(o.render_res).substr(x + 1), frame.height))
        throw Error("--render-res '" + o.render_res + "': expected WxH with 1 <= W, H <= 8192");
    frame.integrator.max_depth = 1;
    const Scene origin = load_scene(bench::scattered_scene(o.work, "", o.render_lights, 0));
    std::cout << "\nrendered: the atrium with " << o.render_lights << " lights, " << frame.width << "x" << frame.height
              << ", 1 spp, max depth 1, moved by each offset\n"
              << std::left << std::setw(10) << "strategy" << std::right << std::setw(10) << "offset" << std::setw(14) << "= brute's"
              << std::setw(14) << "RMSE vs 0" << std::setw(14) << "differ vs 0" << "\n";
    bench::Table table({"machine", "strategy", "builder", "offset", "lights", "resolution", "threads", "same_as_brute",
                        "rmse_vs_origin", "differing_vs_origin_percent"});
    std::optional<RenderImage> at_origin;
    bool all_same = true;
    for (int e = -1; e <= o.max_exponent; ++e) {
        const float offset = e < 0 ? 0.0f : float(std::pow(10.0, e));
        const bench::LoadedScene s(bench::translated(origin, offset), frame.threads);
        std::optional<RenderImage> brute;
        for (const char* spec : {"brute", "hbig", "grid:16", "grid:32", "embree"}) {
            bench::Strategies st;
            st.lights = spec;
            st.build_repeats = 1;
            bench::RenderRun r = bench::render_with(s, st, frame);
            const bool same = !brute || bench::image_error(r.image, *brute).identical;
            all_same = all_same && same;
            const bench::ImageError vs0 = at_origin ? bench::image_error(r.image, *at_origin) : bench::ImageError{0, 0, true};
            table.add({machine, spec, r.lights_stats.backend, offset, o.render_lights, kDefaultResolution, frame.threads, same, vs0.rmse,
                       100.0 * vs0.differing_fraction});
            std::cout << std::left << std::setw(10) << spec << std::right << std::setw(10) << std::setprecision(0) << std::scientific
                      << double(offset) << std::fixed << std::setw(14) << (same ? "yes" : "NO") << std::setprecision(5) << std::setw(14)
                      << vs0.rmse << std::setprecision(2) << std::setw(13) << 100.0 * vs0.differing_fraction << "%\n";
            if (!brute) brute = std::move(r.image);
        }
        if (!at_origin) at_origin = std::move(brute);
    }
    std::cout << "every exact strategy rendered brute's image at every offset: " << (all_same ? "yes" : "NO") << "\n";
    if (!o.render_csv.empty()) write_file_atomically(o.render_csv, table.csv());
    return {{"lights", o.render_lights}, {"res", o.render_res}, {"every_strategy_same_image", all_same},
            {"rows", table.json({})["rows"]}};
}

int run_bench_stress(BenchStressOptions o)
{
    if (o.quick) {
        o.entries = 1024;
        o.points = 2000;
        o.max_exponent = 7;
        o.render_lights = std::min<std::uint32_t>(o.render_lights, 256);
        o.render_res = "48x27";
    }
    const std::string machine = bench::machine_name();
    std::cout << "hbig bench stress: " << machine << ", " << o.entries << " light boxes, " << o.points
              << " points (half on box faces and corners), R " << o.resolution << "\n\n";
    const std::vector<Box> base = bench::room_lights(o.entries, 20.0, o.seed);
    const std::vector<Vec3> base_points = probes(base, o.points, o.seed + 7);
    struct Strategy {
        std::string label, spec;
        Backend backend;
    };
    const std::vector<Strategy> strategies{{"hbig cpu", "hbig", Backend::Cpu}, {"hbig gpu", "hbig", Backend::Gpu},
                                           {"grid:16", "grid:16", Backend::Cpu},  {"grid:32", "grid:32", Backend::Cpu},
                                           {"embree", "embree", Backend::Cpu},    {"brute", "brute", Backend::Cpu}};
    bench::Table table({"machine", "threads", "resolution", "strategy", "builder", "offset", "entries", "points", "false_negatives",
                        "candidates_per_point", "in_range_per_point", "changed_vs_origin"});
    std::map<std::string, std::vector<std::pair<double, double>>> curves;
    std::uint64_t total_false_negatives = 0;
    std::vector<std::vector<std::uint32_t>> origin_answers;
    std::cout << std::left << std::setw(10) << "strategy" << std::setw(6) << "build" << std::right << std::setw(10)
              << "offset" << std::setw(10) << "false neg" << std::setw(12) << "cand./pt" << std::setw(12)
              << "in range/pt" << std::setw(16) << "changed vs 0" << "\n";
    bool notified = false;
    for (int e = -1; e <= o.max_exponent; ++e) {  // -1: the reference at the origin
        const float offset = e < 0 ? 0.0f : float(std::pow(10.0, e));
        std::vector<Box> boxes(base.size());
        for (std::size_t i = 0; i < base.size(); ++i) boxes[i] = {moved(base[i].lo, offset), moved(base[i].hi, offset)};
        std::vector<Vec3> points(base_points.size());
        for (std::size_t i = 0; i < points.size(); ++i) points[i] = moved(base_points[i], offset);
        // The exact answer at this offset, and how often it differs from the origin's.
        std::vector<std::vector<std::uint32_t>> exact(points.size());
        std::size_t changed = 0;
        for (std::size_t i = 0; i < points.size(); ++i) {
            for (std::uint32_t k = 0; k < boxes.size(); ++k)
                if (boxes[k].contains(points[i])) exact[i].push_back(k);
            if (e >= 0) changed += exact[i] != origin_answers[i];
        }
        if (e < 0) origin_answers = exact;
        for (const Strategy& s : strategies) {
            LookupOptions lo;
            lo.backend = s.backend;
            lo.vk_device = o.vk_device;
            lo.hbig.resolution = o.resolution;
            if (!notified) lo.notice = &print_notice;
            notified = true;
            const std::unique_ptr<Lookup> l = make_lookup(s.spec, boxes, lo);
            std::uint64_t false_negatives = 0, candidates = 0, in_range = 0;
            std::vector<std::uint32_t> got;
            for (std::size_t i = 0; i < points.size(); ++i) {
                got.clear();
                l->candidates(points[i], got);
                candidates += got.size();
                std::sort(got.begin(), got.end());
                for (std::uint32_t k : exact[i]) false_negatives += !std::binary_search(got.begin(), got.end(), k);
                in_range += exact[i].size();
            }
            total_false_negatives += false_negatives;
            const double m = double(points.size());
            table.add({machine, std::thread::hardware_concurrency(), o.resolution, s.label, l->stats().backend, offset, o.entries,
                       points.size(), false_negatives,
                       double(candidates) / m, double(in_range) / m, double(changed) / m});
            curves[s.label].push_back({std::max(0.1, double(offset)), double(candidates) / m});
            std::cout << std::left << std::setw(10) << s.label << std::setw(6) << l->stats().backend << std::right
                      << std::setw(10) << std::setprecision(0) << std::scientific << double(offset) << std::fixed
                      << std::setw(10) << false_negatives << std::setprecision(2) << std::setw(12)
                      << double(candidates) / m << std::setw(12) << double(in_range) / m << std::setprecision(4)
                      << std::setw(15) << 100.0 * double(changed) / m << "%\n";
        }
    }
    std::cout << "\nfalse negatives over every offset and strategy: " << total_false_negatives << " (must be 0)\n";
    nlohmann::json context{{"machine", machine}, {"entries", o.entries}, {"points", o.points},
                           {"resolution", o.resolution}, {"false_negatives", total_false_negatives}};
    if (o.render_lights) context["render"] = render_stress(o, machine);
    if (!o.csv.empty()) write_file_atomically(o.csv, table.csv());
    if (!o.json.empty()) write_file_atomically(o.json, table.json(context).dump(2) + "\n");
    if (!o.png.empty()) {
        std::vector<bench::Series> series;
        for (auto& [label, points] : curves) series.push_back({label, points});
        bench::plot_png(o.png, "Candidates per point against the scene's offset from the origin", "offset (0 drawn at 0.1)",
                        "candidates per point", series, true, true);
    }
    std::cout << "wrote " << o.csv << ", " << o.json << (o.png.empty() ? "" : ", " + o.png) << "\n";
    return 0;
}

}  // namespace

void add_bench_stress_command(CLI::App& app, int& status)
{
    CLI::App* bench = app.get_subcommand("bench");
    auto o = std::make_shared<BenchStressOptions>();
    CLI::App* s = bench->add_subcommand("stress", "False negatives and candidates of every exact strategy far from the origin");
    s->add_option("--entries", o->entries, "Light boxes")->check(CLI::Range(1u, 1u << 22))->capture_default_str();
    s->add_option("--points", o->points, "Probe points")->check(CLI::Range(std::size_t(2), std::size_t(1) << 24))->capture_default_str();
    s->add_option("--max-exponent", o->max_exponent, "Largest offset is 10^this")->check(CLI::Range(0, 30))->capture_default_str();
    s->add_option("--resolution", o->resolution, "HBIG slabs per axis")->check(CLI::Range(1u, kMaxResolution))->capture_default_str();
    s->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    s->add_option("--vk-device", o->vk_device, "Vulkan device: index or part of its name (default: HBIG_VK_DEVICE)");
    s->add_option("--csv", o->csv, "CSV output")->capture_default_str();
    s->add_option("--json", o->json, "JSON output")->capture_default_str();
    s->add_option("--png", o->png, "Plot (gnuplot); empty: none")->capture_default_str();
    s->add_option("--render-lights", o->render_lights, "Rendered part: lights scattered in the atrium (0: skip it)")
        ->capture_default_str();
    s->add_option("--render-res", o->render_res, "Rendered part: frame WxH")->capture_default_str();
    s->add_option("--render-csv", o->render_csv, "Rendered part: CSV output")->capture_default_str();
    s->add_option("--work", o->work, "Folder for the scattered scene (made once, reused)")->capture_default_str();
    s->add_flag("--quick", o->quick, "Tiny sizes (for the test that keeps the tool working)");
    s->callback([o, &status] { status = run_bench_stress(*o); });
}

}  // namespace hbig
