// bench/bench.cpp - `hbig bench` (DESIGN.md §8, §11): the table of studies,
// one row each. A new study is one file, bench/NAME.cpp, defining
// add_NAME_study (bench/study.h), plus its declaration and row below;
// tools/CMakeLists.txt globs bench/*.cpp.
#include "bench/study.h"
#include "commands.h"

#include <hbig/error.h>

#include <iomanip>
#include <iostream>
#include <memory>

namespace hbig::bench {

// The studies, one file each.
void add_lookup_study(CLI::App* cmd, int& status);
void add_gpu_study(CLI::App* cmd, int& status);
void add_build_study(CLI::App* cmd, int& status);
void add_stress_study(CLI::App* cmd, int& status);
void add_lights_study(CLI::App* cmd, int& status);
void add_decals_study(CLI::App* cmd, int& status);
void add_ablation_study(CLI::App* cmd, int& status);
void add_error_study(CLI::App* cmd, int& status);
void add_sampling_study(CLI::App* cmd, int& status);
void add_scale_study(CLI::App* cmd, int& status);
void add_rays_study(CLI::App* cmd, int& status);
void add_dynamic_study(CLI::App* cmd, int& status);

std::span<const Study> study_table()
{
    // name, description, options and callback
    static const Study table[] = {
        {"lookup", "Build and query figures of every lookup strategy on light-like boxes", &add_lookup_study},
        {"gpu", "Per-step GPU build times (both bitmask kernels) against the CPU mirror", &add_gpu_study},
        {"build", "Build time against entry count for every lookup structure (Figure 4)", &add_build_study},
        {"stress", "False negatives and candidates of every exact strategy far from the origin", &add_stress_study},
        {"lights", "Render time against light count, path traced and multi-view (Figures 5, 6)", &add_lights_study},
        {"decals", "Decal build and render time, and embree-anyhit:4's error (Figure 7)", &add_decals_study},
        {"ablation", "HBIG sort x hierarchy: phase, render and total times (Table 2)", &add_ablation_study},
        {"error", "Run time against error: cutoff, light sampling, embree-anyhit:K, resolution", &add_error_study},
        {"sampling", "Run time against error: HBIG-culled NEE against light BVH sampling, ranged and unranged lights", &add_sampling_study},
        {"scale", "Load, lookup build, render and peak memory from 1,024 to 1,048,576 lights and decals", &add_scale_study},
        {"rays", "Camera and shadow rays: the tracer against a bare Embree loop over the same rays, single rays and packets", &add_rays_study},
        {"dynamic", "A shot of moving lights: each light structure rebuilt every frame, beside the frame's render", &add_dynamic_study},
    };
    return table;
}

}  // namespace hbig::bench

namespace hbig {

void add_bench_command(CLI::App& app, int& status)
{
    CLI::App* bench = app.add_subcommand("bench", "Benchmarks: ratios measured side by side in one run");
    bench->require_subcommand(0, 1);
    const auto list = std::make_shared<bool>(false);
    const auto strategies = std::make_shared<std::string>();
    bench->add_flag("--list", *list, "Print the studies, one a line: name, then what it measures");
    bench->add_option("--strategies", *strategies,
                      "Print the strategies the studies of lights or decals run (lookup/registry.h), one a line: spec and "
                      "builder, the reference first")
        ->check(CLI::IsMember({"lights", "decals"}));
    std::string names;
    for (const bench::Study& s : bench::study_table()) {
        s.add(bench->add_subcommand(std::string(s.name), std::string(s.description)), status);
        names += (names.empty() ? "" : ", ") + std::string(s.name);
    }
    bench->callback([bench, list, strategies, names] {
        if (*list)
            for (const bench::Study& s : bench::study_table()) std::cout << std::left << std::setw(10) << s.name << s.description << "\n";
        if (!strategies->empty())
            for (const bench::StudiedBuild& b : bench::builds_of(bench::studied(*strategies == "lights" ? EntryUse::Lights : EntryUse::Decals)))
                std::cout << b.spec << " " << backend_name(b.backend) << "\n";
        if (!*list && strategies->empty() && bench->get_subcommands().empty())
            throw Error("bench: name a study (" + names + "; hbig bench --list)");
    });
}

}  // namespace hbig
