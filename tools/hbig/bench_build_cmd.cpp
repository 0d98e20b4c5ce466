// hbig bench build: build time against entry count for every lookup
// structure (the paper's Figure 4): the HBIG on the CPU and on the GPU (with
// the GPU's per-step times), grid:16, grid:32, embree and embree-anyhit:4,
// measured side by side in one run on light-like boxes. Writes CSV, JSON and
// a PNG; prints a table and the ratios at the largest count.
#include "util/atomic_file.h"
#include "bench_common.h"
#include "commands.h"

#include "lookup/registry.h"
#include <hbig/stopwatch.h>

#include <iomanip>
#include <iostream>
#include <map>

namespace hbig {
namespace {

struct BenchBuildOptions {
    std::vector<std::uint32_t> counts{256, 1024, 4096, 16384, 65536};
    std::uint32_t resolution = 512;
    unsigned threads = 2;
    int repeats = 5;
    double candidates = 20.0;
    std::uint64_t seed = 1;
    std::string vk_device, csv = "bench_build.csv", json = "bench_build.json", png = "bench_build.png";
    bool quick = false;
};

struct Strategy {
    std::string label, spec;
    Backend backend;
};

void print_notice(const std::string& s) { std::cerr << s << "\n"; }

int run_bench_build(BenchBuildOptions o)
{
    if (o.quick) {
        o.counts = {256, 1024};
        o.repeats = 2;
    }
    const std::string machine = bench::machine_name();
    std::cout << "hbig bench build: " << machine << ", build threads " << o.threads << ", R " << o.resolution
              << ", median of " << o.repeats << " builds (after one warm-up)\n\n";
    const std::vector<Strategy> strategies{{"hbig cpu", "hbig", Backend::Cpu}, {"hbig gpu", "hbig", Backend::Gpu},
                                           {"grid:16", "grid:16", Backend::Cpu},  {"grid:32", "grid:32", Backend::Cpu},
                                           {"embree", "embree", Backend::Cpu},    {"embree-anyhit:4", "embree-anyhit:4", Backend::Cpu}};
    bench::Table table({"machine", "threads", "resolution", "strategy", "builder", "device", "entries", "build_ms",
                        "sort_ms", "ranges_ms", "bitmask_ms", "hierarchy_ms", "upload_ms", "readback_ms", "bytes"});
    std::map<std::string, std::vector<std::pair<double, double>>> curves;
    std::map<std::string, double> at_max;
    std::cout << std::left << std::setw(17) << "strategy" << std::setw(6) << "build" << std::right << std::setw(8)
              << "n" << std::setw(11) << "build ms" << std::setw(9) << "sort" << std::setw(9) << "ranges"
              << std::setw(9) << "bitmask" << std::setw(9) << "hier." << std::setw(10) << "MiB" << "\n";
    bool notified = false;
    for (std::uint32_t n : o.counts) {
        const std::vector<Box> boxes = bench::room_lights(n, o.candidates, o.seed + n);
        for (const Strategy& s : strategies) {
            LookupOptions lo;
            lo.backend = s.backend;
            lo.vk_device = o.vk_device;
            lo.hbig.resolution = o.resolution;
            lo.hbig.threads = o.threads;
            if (!notified) lo.notice = &print_notice;
            make_lookup(s.spec, boxes, lo);  // warm-up: pipelines, thread pools, allocator
            notified = true;
            lo.notice = nullptr;
            std::vector<double> total, sort, ranges, bitmask, hierarchy, upload, readback;
            LookupStats last;
            for (int r = 0; r < o.repeats; ++r) {
                const std::unique_ptr<Lookup> l = make_lookup(s.spec, boxes, lo);
                last = l->stats();
                total.push_back(last.build_ms);
                sort.push_back(last.phases.sort_ms);
                ranges.push_back(last.phases.ranges_ms);
                bitmask.push_back(last.phases.bitmask_ms);
                hierarchy.push_back(last.phases.hierarchy_ms);
                upload.push_back(last.upload_ms);
                readback.push_back(last.readback_ms);
            }
            const double ms = bench::median(total);
            table.add({machine, o.threads, o.resolution, s.label, last.backend, last.device, n, ms,
                       bench::median(sort), bench::median(ranges), bench::median(bitmask),
                       bench::median(hierarchy), bench::median(upload), bench::median(readback),
                       last.memory_bytes});
            const std::string label = s.label + (s.backend == Backend::Gpu && last.backend != "gpu" ? " (no device: cpu)" : "");
            curves[label].push_back({double(n), ms});
            if (n == o.counts.back()) at_max[s.label] = ms;
            std::cout << std::left << std::setw(17) << s.label << std::setw(6) << last.backend << std::right
                      << std::setw(8) << n << std::fixed << std::setprecision(3) << std::setw(11) << ms
                      << std::setw(9) << bench::median(sort) << std::setw(9) << bench::median(ranges) << std::setw(9)
                      << bench::median(bitmask) << std::setw(9) << bench::median(hierarchy) << std::setprecision(2)
                      << std::setw(10) << double(last.memory_bytes) / 1048576.0 << "\n";
        }
    }
    std::cout << "\nat n = " << o.counts.back() << ":\n";
    for (const char* other : {"embree", "embree-anyhit:4", "grid:16", "grid:32"})
        for (const char* hbig : {"hbig cpu", "hbig gpu"})
            std::cout << "  build " << std::left << std::setw(16) << other << " / " << std::setw(9) << hbig
                      << std::right << std::setprecision(2) << at_max[other] / at_max[hbig] << "x\n";

    const nlohmann::json context{{"machine", machine}, {"threads", o.threads}, {"resolution", o.resolution},
                                 {"repeats", o.repeats}, {"candidates_per_point", o.candidates}};
    if (!o.csv.empty()) write_file_atomically(o.csv, table.csv());
    if (!o.json.empty()) write_file_atomically(o.json, table.json(context).dump(2) + "\n");
    if (!o.png.empty()) {
        std::vector<bench::Series> series;
        for (auto& [label, points] : curves) series.push_back({label, points});
        bench::plot_png(o.png, "Build time (" + machine + ", " + std::to_string(o.threads) + " threads)", "entries",
                        "ms", series, true, true);
    }
    std::cout << "wrote " << o.csv << ", " << o.json << (o.png.empty() ? "" : ", " + o.png) << "\n";
    return 0;
}

}  // namespace

void add_bench_build_command(CLI::App& app, int& status)
{
    CLI::App* bench = app.get_subcommand("bench");
    auto o = std::make_shared<BenchBuildOptions>();
    CLI::App* b = bench->add_subcommand("build", "Build time against entry count for every lookup structure (Figure 4)");
    b->add_option("--counts", o->counts, "Entry counts")->capture_default_str();
    b->add_option("--resolution", o->resolution, "HBIG slabs per axis")->check(CLI::Range(1u, kMaxResolution))->capture_default_str();
    b->add_option("--threads", o->threads, "Build threads")->capture_default_str();
    b->add_option("--repeats", o->repeats, "Repetitions (medians are reported)")->check(CLI::Range(1, 100))->capture_default_str();
    b->add_option("--candidates", o->candidates, "Target boxes per point")->capture_default_str();
    b->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    b->add_option("--vk-device", o->vk_device, "Vulkan device: index or part of its name (default: HBIG_VK_DEVICE)");
    b->add_option("--csv", o->csv, "CSV output")->capture_default_str();
    b->add_option("--json", o->json, "JSON output")->capture_default_str();
    b->add_option("--png", o->png, "Plot (gnuplot); empty: none")->capture_default_str();
    b->add_flag("--quick", o->quick, "Tiny sizes (for the test that keeps the tool working)");
    b->callback([o, &status] { status = run_bench_build(*o); });
}

}  // namespace hbig
