// hbig bench stress: numerical stability of every exact lookup strategy when
// the same lights are translated far from the origin (0, then 1e0 .. 1e7): false
// negatives against the direct containment test (must be 0), candidates per
// point and the share of points whose exact answer changed against the
// scene at the origin (float spacing grows with the offset). Writes the
// table (PREFIX.csv, .json), the rendered part's table (PREFIX_render.csv,
// and in the JSON's context) and a plot of candidates per point against the
// offset (PREFIX_candidates.png).
#include "bench/render.h"
#include "bench/study.h"

#include <hbig/error.h>
#include "lookup/registry.h"
#include "scene/gltf_loader.h"

#include <charconv>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <random>

namespace hbig::bench {
namespace {

struct StressStudyOptions : StudyOptions {
    std::uint32_t entries = 16384;
    std::size_t points = 20000;
    int max_exponent = 7;
    std::uint64_t seed = 1;
    /// The rendered part: lights scattered in the atrium (0: none), frame, work folder.
    std::uint32_t render_lights = 4096;
    std::string render_res = "160x90", work = "bench_work";
};

/// Translates boxes and points by `offset` on every axis (in float, as a scene file would hold them).
Vec3 moved(Vec3 p, float offset) { return {p.x + offset, p.y + offset, p.z + offset}; }

/// Probe points: half uniform in the room, half exactly on box faces and corners.
std::vector<Vec3> probes(const std::vector<Box>& boxes, std::size_t m, std::uint64_t seed)
{
    std::vector<Vec3> p = room_points(m / 2, seed);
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

/// The atrium with render_lights scattered lights, translated like the boxes
/// above, path traced by every exact strategy: each offset's image must be
/// the same for every strategy (brute's), and its difference to the image at
/// the origin shows what float spacing alone does to the scene.
nlohmann::json render_stress(const StressStudyOptions& o, const std::string& machine, Output& out)
{
    Frame frame;
    frame.threads = o.threads();
    const std::size_t x = o.render_res.find('x');
    const auto number = [](std::string_view t, int& v) {
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        return ec == std::errc() && end == t.data() + t.size() && v >= 1 && v <= 8192;
    };
    if (x == std::string::npos || !number(std::string_view(o.render_res).substr(0, x), frame.width) ||
        !number(std::string_view(o.render_res).substr(x + 1), frame.height))
        throw Error("--render-res '" + o.render_res + "': expected WxH with 1 <= W, H <= 8192");
    frame.integrator.max_depth = 1;
    const Scene origin = load_scene(scattered_scene(o.work, "", o.render_lights, 0));
    std::cout << "\nrendered: the atrium with " << o.render_lights << " lights, " << frame.width << "x" << frame.height
              << ", 1 spp, max depth 1, moved by each offset\n"
              << std::left << std::setw(10) << "strategy" << std::right << std::setw(10) << "offset" << std::setw(14) << "= brute's"
              << std::setw(14) << "RMSE vs 0" << std::setw(14) << "differ vs 0" << "\n";
    Table table({"machine", "strategy", "builder", "offset", "lights", "resolution", "threads", "same_as_brute", "rmse_vs_origin",
                 "differing_vs_origin_percent"});
    std::optional<RenderImage> at_origin;
    bool all_same = true;
    for (int e = -1; e <= o.max_exponent; ++e) {
        const float offset = e < 0 ? 0.0f : float(std::pow(10.0, e));
        const LoadedScene s(translated(origin, offset), frame.threads);
        std::optional<RenderImage> brute;
        for (const std::string& spec : studied(EntryUse::Lights, true)) {  // the oracle first: the reference
            Strategies st;
            st.lights = spec;
            st.hbig = o.lookup.hbig;
            st.build_repeats = 1;
            RenderRun r = render_with(s, st, frame);
            const bool same = !brute || image_error(r.image, *brute).identical;
            all_same = all_same && same;
            const ImageError vs0 = at_origin ? image_error(r.image, *at_origin) : ImageError{0, 0, true};
            table.add({machine, spec, r.lights_stats.backend, offset, o.render_lights, st.hbig.resolution, frame.threads, same, vs0.rmse,
                       100.0 * vs0.differing_fraction});
            std::cout << std::left << std::setw(10) << spec << std::right << std::setw(10) << std::setprecision(0) << std::scientific
                      << double(offset) << std::fixed << std::setw(14) << (same ? "yes" : "NO") << std::setprecision(5) << std::setw(14)
                      << vs0.rmse << std::setprecision(2) << std::setw(13) << 100.0 * vs0.differing_fraction << "%\n";
            if (!brute) brute = std::move(r.image);
        }
        if (!at_origin) at_origin = std::move(brute);
    }
    std::cout << "every exact strategy rendered brute's image at every offset: " << (all_same ? "yes" : "NO") << "\n";
    out.table("render", table);
    return {{"lights", o.render_lights}, {"res", o.render_res}, {"every_strategy_same_image", all_same},
            {"rows", table.json({})["rows"]}};
}

int run_stress(StressStudyOptions o)
{
    if (o.quick) {
        o.entries = 1024;
        o.points = 2000;
        o.max_exponent = 7;
        o.render_lights = std::min<std::uint32_t>(o.render_lights, 256);
        o.render_res = "48x27";
    }
    const std::string machine = machine_name();
    const std::uint32_t resolution = o.lookup.hbig.resolution;
    std::cout << "hbig bench stress: " << machine << ", " << o.entries << " light boxes, " << o.points
              << " points (half on box faces and corners), R " << resolution << "\n\n";
    const std::vector<Box> base = room_lights(o.entries, 20.0, o.seed);
    const std::vector<Vec3> base_points = probes(base, o.points, o.seed + 7);
    const std::vector<StudiedBuild> strategies = builds_of(studied(EntryUse::Lights, true));
    Table table({"machine", "threads", "resolution", "strategy", "builder", "offset", "entries", "points", "false_negatives",
                 "candidates_per_point", "in_range_per_point", "changed_vs_origin"});
    Curves curves;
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
        for (const StudiedBuild& s : strategies) {
            LookupOptions lo = o.lookup;
            lo.backend = s.backend;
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
            table.add({machine, o.threads(), resolution, s.label, l->stats().backend, offset, o.entries,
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
    Output out(o);
    nlohmann::json context = o.context();
    context["entries"] = o.entries;
    context["points"] = o.points;
    context["false_negatives"] = total_false_negatives;
    if (o.render_lights) context["render"] = render_stress(o, machine, out);
    out.plot("candidates", "Candidates per point against the scene's offset from the origin", "offset (0 drawn at 0.1)",
             "candidates per point", curves, true, true);
    out.write(table, context);
    return 0;
}

}  // namespace

void add_stress_study(CLI::App* cmd, int& status)
{
    StressStudyOptions& o = study_options(cmd, status, &run_stress);
    add_study_options(cmd, o, {LookupOptionSet::VkDevice | LookupOptionSet::Resolution, "Build and render threads"});
    cmd->add_option("--entries", o.entries, "Light boxes")->check(CLI::Range(1u, 1u << 22))->capture_default_str();
    cmd->add_option("--points", o.points, "Probe points")->check(CLI::Range(std::size_t(2), std::size_t(1) << 24))->capture_default_str();
    cmd->add_option("--max-exponent", o.max_exponent, "Largest offset is 10^this")->check(CLI::Range(0, 30))->capture_default_str();
    cmd->add_option("--seed", o.seed, "Random seed")->capture_default_str();
    cmd->add_option("--render-lights", o.render_lights, "Rendered part: lights scattered in the atrium (0: skip it)")
        ->capture_default_str();
    cmd->add_option("--render-res", o.render_res, "Rendered part: frame WxH")->capture_default_str();
    cmd->add_option("--work", o.work, "Folder for the scattered scene (made once, reused)")->capture_default_str();
}

}  // namespace hbig::bench
