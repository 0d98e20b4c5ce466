// hbig bench lights: render time against light count (the paper's Figures 5
// and 6), path traced and multi-view: every light strategy renders the same
// scene and frame in this process, one after another, so the ratios are
// side by side. Writes PREFIX.csv and PREFIX.json (every row names strategy,
// builder, entry count, resolution, threads and machine) and
// PREFIX_path.png, PREFIX_multiview.png. Scenes are scattered once into
// --work and reused.
#include "bench/frames.h"

#include <iomanip>
#include <iostream>
#include <map>
#include <optional>

namespace hbig::bench {
namespace {

struct LightsOptions : RenderStudyOptions {
    std::vector<std::uint32_t> counts{1024, 4096, 16384, 65536};
    std::uint32_t brute_max = 16384;
};

int run_lights(LightsOptions o)
{
    if (o.quick) o.counts = {256, 1024};
    const std::string machine = machine_name();
    // The oracle first: the reference where it runs (else the next).
    const std::vector<std::string> specs = studied(EntryUse::Lights);
    const std::vector<std::pair<std::string, Frame>> contexts{{"path", path_frame(o)}, {"multiview", quilt_frame(o)}};
    std::cout << "hbig bench lights: " << machine << ", " << o.threads() << " threads\n";
    for (const auto& [name, f] : contexts) std::cout << "  " << name << ": " << frame_name(f) << "\n";
    Table table({"machine", "threads", "context", "strategy", "builder", "lights", "entries", "resolution", "width", "height", "views",
                 "build_ms", "render_ms", "total_ms", "candidates_per_point", "in_range_per_point", "same_image_as", "identical"});
    std::map<std::string, Curves> curves;
    std::map<std::string, std::map<std::string, RenderRun>> last;  // context -> strategy, at the largest count
    std::cout << "\n" << std::left << std::setw(10) << "context" << std::setw(9) << "strategy" << std::right << std::setw(7) << "lights"
              << std::setw(10) << "build ms" << std::setw(11) << "render ms" << std::setw(11) << "total ms" << std::setw(8) << "cand."
              << std::setw(8) << "range" << "  image\n";
    for (std::uint32_t n : o.counts) {
        const LoadedScene scene(scattered_scene(o.work, o.scene, n, 0), o.threads());
        for (const auto& [context, frame] : contexts) {
            std::optional<RenderRun> reference;
            std::string reference_name;
            for (const std::string& spec : specs) {
                if (spec == kOracle && n > o.brute_max) continue;
                Strategies st = strategies(o);
                st.lights = spec;
                st.build_repeats = spec == kOracle ? 1 : 3;
                RenderRun r = render_with(scene, st, frame);
                bool identical = true;
                if (reference) identical = image_error(r.image, reference->image).identical;
                const double total = r.lights_build_ms + r.render_ms;
                table.add({machine, o.threads(), context, spec, r.lights_stats.backend, n, r.light_entries, st.hbig.resolution,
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
        const RenderRun& h = runs.at(std::string(kSubject));
        for (const auto& [spec, r] : runs) {
            if (spec == kSubject) continue;
            std::cout << "  " << std::left << std::setw(10) << context << std::setw(8) << spec << " / " << kSubject << ": render "
                      << ratio_text(r.render_ms, h.render_ms) << ", build + render "
                      << ratio_text(r.render_ms + r.lights_build_ms, h.render_ms + h.lights_build_ms) << "\n";
            ratios[context][spec] = {{"render", r.render_ms / h.render_ms},
                                     {"total", (r.render_ms + r.lights_build_ms) / (h.render_ms + h.lights_build_ms)}};
        }
    }
    nlohmann::json context = o.context();
    context["counts"] = o.counts;
    context["ratios_at_largest"] = ratios;
    for (const auto& [name, f] : contexts) context["frames"][name] = frame_json(f);
    Output out(o);
    out.plot("path", "Path traced: render time", "lights", "ms", curves["path"], true, true);
    out.plot("multiview", "Multi-view: render time", "lights", "ms", curves["multiview"], true, true);
    out.write(table, context);
    return 0;
}

}  // namespace

void add_lights_study(CLI::App* cmd, int& status)
{
    LightsOptions& o = study_options(cmd, status, &run_lights);
    add_render_study_options(cmd, o);
    cmd->add_option("--counts", o.counts, "Light counts")->capture_default_str();
    cmd->add_option("--brute-max", o.brute_max, "Largest count brute renders")->capture_default_str();
}

}  // namespace hbig::bench
