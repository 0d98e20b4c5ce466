// hbig bench ablation: the HBIG with sort and hierarchy each on and off (the
// paper's Table 2) at 65,536 lights, multi-view and path traced: build phase
// times, render and total times, and the first hits' light queries alone,
// side by side in one process. Writes PREFIX.csv and PREFIX.json.
#include "bench/frames.h"

#include <iomanip>
#include <iostream>
#include <map>

namespace hbig::bench {
namespace {

struct AblationOptions : RenderStudyOptions {
    std::uint32_t lights = 65536;
};

int run_ablation(AblationOptions o)
{
    if (o.quick) o.lights = 2048;
    const std::string machine = machine_name();
    const std::vector<std::pair<std::string, Frame>> contexts{{"multiview", quilt_frame(o)}, {"path", path_frame(o)}};
    std::cout << "hbig bench ablation: " << machine << ", " << o.threads() << " threads, " << o.lights
              << " lights (sort and hierarchy on/off)\n";
    for (const auto& [name, f] : contexts) std::cout << "  " << name << ": " << frame_name(f) << "\n";
    const LoadedScene scene(scattered_scene(o.work, o.scene, o.lights, 0), o.threads());
    Table table({"machine", "threads", "context", "strategy", "builder", "lights", "entries", "resolution", "sort", "hierarchy", "sort_ms",
                 "ranges_ms", "bitmask_ms", "hierarchy_ms", "build_ms", "render_ms", "total_ms", "candidates_per_point", "query_points",
                 "query_ms"});
    std::cout << "\n" << std::left << std::setw(10) << "context" << std::setw(18) << "variant" << std::right << std::setw(8) << "sort"
              << std::setw(8) << "range" << std::setw(9) << "bitmask" << std::setw(8) << "hier." << std::setw(9) << "build" << std::setw(10)
              << "render" << std::setw(10) << "total" << std::setw(10) << "queries"
              << "  (ms; queries: the first hits' lookups alone; hier. is 0 for the CPU build, whose bitmask sweep writes the hierarchy)\n";
    nlohmann::json ratios, query_ratios;
    for (const auto& [context, frame] : contexts) {
        std::map<std::string, double> render, queries;
        const std::vector<glm::vec3> points = first_hits(scene, frame);
        for (const auto& [sort, hier] : {std::pair(true, true), std::pair(true, false), std::pair(false, true), std::pair(false, false)}) {
            Strategies st = strategies(o);
            st.hbig.sort = sort ? Toggle::On : Toggle::Off;
            st.hbig.hierarchy = hier ? Toggle::On : Toggle::Off;
            st.query_points = &points;
            const RenderRun r = render_with(scene, st, frame);
            const std::string variant = sort && hier ? "sorted + hierarchy" : sort ? "sorted only" : hier ? "hierarchy only" : "plain";
            const BuildTimings& p = r.lights_stats.phases;
            table.add({machine, o.threads(), context, std::string(kSubject), r.lights_stats.backend, o.lights, r.light_entries, st.hbig.resolution, sort,
                       hier, p.sort_ms, p.ranges_ms, p.bitmask_ms, p.hierarchy_ms, r.lights_build_ms, r.render_ms,
                       r.lights_build_ms + r.render_ms, r.candidates_per_point(), points.size(), r.query_ms});
            render[variant] = r.render_ms;
            queries[variant] = r.query_ms;
            std::cout << std::left << std::setw(10) << context << std::setw(18) << variant << std::right << std::fixed
                      << std::setprecision(2) << std::setw(8) << p.sort_ms << std::setw(8) << p.ranges_ms << std::setw(9) << p.bitmask_ms
                      << std::setw(8) << p.hierarchy_ms << std::setw(9) << r.lights_build_ms << std::setprecision(1) << std::setw(10)
                      << r.render_ms << std::setw(10) << r.lights_build_ms + r.render_ms << std::setw(10) << r.query_ms << "\n";
        }
        for (const char* other : {"sorted only", "hierarchy only", "plain"}) {
            std::cout << "  " << context << ": " << other << " / sorted + hierarchy: render "
                      << ratio_text(render[other], render["sorted + hierarchy"]) << ", first-hit queries alone "
                      << ratio_text(queries[other], queries["sorted + hierarchy"]) << "\n";
            ratios[context][other] = render[other] / render["sorted + hierarchy"];
            query_ratios[context][other] = queries[other] / queries["sorted + hierarchy"];
        }
    }
    nlohmann::json context = o.context();
    context["lights"] = o.lights;
    context["render_ratios"] = ratios;
    context["query_ratios"] = query_ratios;
    for (const auto& [name, f] : contexts) context["frames"][name] = frame_json(f);
    Output out(o);
    out.write(table, context);
    return 0;
}

}  // namespace

void add_ablation_study(CLI::App* cmd, int& status)
{
    AblationOptions& o = study_options(cmd, status, &run_ablation);
    add_render_study_options(cmd, o, {LookupOptionSet::Build | LookupOptionSet::Resolution});
    cmd->add_option("--lights", o.lights, "Scattered lights")->capture_default_str();
}

}  // namespace hbig::bench
