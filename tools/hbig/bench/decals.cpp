// hbig bench decals: decal build and render time against decal count (the
// paper's Figure 7), and the error of the lossy strategies against the
// reference: every decal strategy renders the same scene and frame in this
// process, one after another. Writes PREFIX.csv, PREFIX.json and
// PREFIX_render.png, PREFIX_build.png, PREFIX_error.png.
#include "bench/frames.h"

#include "lookup/registry.h"

#include <iomanip>
#include <iostream>
#include <map>
#include <optional>

namespace hbig::bench {
namespace {

struct DecalsOptions : RenderStudyOptions {
    std::vector<std::uint32_t> counts{1024, 4096, 16384, 65536};
    std::uint32_t lights = 1024, brute_max = 4096;
};

int run_decals(DecalsOptions o)
{
    if (o.quick) {
        o.counts = {256, 1024};
        o.lights = 64;
    }
    const std::string machine = machine_name();
    const std::vector<std::string> specs = studied(EntryUse::Decals);  // the oracle first: the reference
    const Frame frame = path_frame(o);
    std::cout << "hbig bench decals: " << machine << ", " << o.threads() << " threads, " << frame_name(frame) << ", " << o.lights
              << " lights (hbig)\n\n";
    Table table({"machine", "threads", "strategy", "builder", "decals", "entries", "resolution", "width", "height", "lookup_build_ms",
                 "decal_build_ms", "render_ms", "decal_candidates_per_point", "decals_applied_per_point", "decals_dropped", "reference",
                 "differing_pixels_percent", "rmse"});
    Curves render_curves, build_curves, error_curves;
    std::map<std::string, RenderRun> last;
    std::cout << std::left << std::setw(16) << "strategy" << std::right << std::setw(7) << "decals" << std::setw(12) << "lookup ms"
              << std::setw(11) << "decal ms" << std::setw(11) << "render ms" << std::setw(8) << "cand." << std::setw(9) << "applied"
              << std::setw(10) << "dropped" << std::setw(10) << "differ %" << std::setw(10) << "RMSE" << "\n";
    for (std::uint32_t n : o.counts) {
        const LoadedScene scene(scattered_scene(o.work, o.scene, o.lights, n), o.threads());
        std::optional<RenderRun> reference;
        std::string reference_name;
        for (const std::string& spec : specs) {
            if (spec == kOracle && n > o.brute_max) continue;
            Strategies st = strategies(o);
            st.decals = spec;
            st.build_repeats = spec == kOracle ? 1 : 3;
            RenderRun r = render_with(scene, st, frame);
            const ImageError e = reference ? image_error(r.image, reference->image) : ImageError{0, 0, true};
            table.add({machine, o.threads(), spec, r.decals_stats.backend, n, r.decal_entries, st.hbig.resolution, frame.width,
                       frame.height, r.decals_stats.build_ms, r.decals_build_ms, r.render_ms, r.decal_candidates_per_point(),
                       r.decals_applied_per_point(), r.counters.paths.decals_dropped, reference ? reference_name : spec,
                       100.0 * e.differing_fraction, e.rmse});
            render_curves[spec].push_back({double(n), r.render_ms});
            build_curves[spec].push_back({double(n), r.decals_stats.build_ms});
            if (!parse_strategy(spec).info->exact) error_curves[spec + " differing pixels %"].push_back({double(n), 100.0 * e.differing_fraction});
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
    const RenderRun& h = last.at(std::string(kSubject));
    std::cout << "\nat " << o.counts.back() << " decals:\n";
    nlohmann::json ratios;
    for (const auto& [spec, r] : last) {
        if (spec == kSubject) continue;
        std::cout << "  " << std::left << std::setw(16) << spec << " / " << kSubject << ": lookup build "
                  << ratio_text(r.decals_stats.build_ms, h.decals_stats.build_ms) << ", decal build "
                  << ratio_text(r.decals_build_ms, h.decals_build_ms) << ", render " << ratio_text(r.render_ms, h.render_ms) << "\n";
        ratios[spec] = {{"lookup_build", r.decals_stats.build_ms / h.decals_stats.build_ms},
                        {"decal_build", r.decals_build_ms / h.decals_build_ms},
                        {"render", r.render_ms / h.render_ms}};
    }
    nlohmann::json context = o.context();
    context["counts"] = o.counts;
    context["lights"] = o.lights;
    context["frame"] = frame_json(frame);
    context["ratios_at_largest"] = ratios;
    Output out(o);
    out.plot("render", "Decals: render time", "decals", "ms", render_curves, true, true);
    out.plot("build", "Decals: lookup build time", "decals", "ms", build_curves, true, true);
    out.plot("error", "Lossy strategies against the reference", "decals", "% of pixels that differ", error_curves, true, false);
    out.write(table, context);
    return 0;
}

}  // namespace

void add_decals_study(CLI::App* cmd, int& status)
{
    DecalsOptions& o = study_options(cmd, status, &run_decals);
    add_render_study_options(cmd, o);
    cmd->add_option("--counts", o.counts, "Decal counts")->capture_default_str();
    cmd->add_option("--lights", o.lights, "Scattered lights (hbig)")->capture_default_str();
    cmd->add_option("--brute-max", o.brute_max, "Largest count brute renders (above it, the reference is hbig)")->capture_default_str();
}

}  // namespace hbig::bench
