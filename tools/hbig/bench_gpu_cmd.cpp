// hbig bench gpu: per-step times of the GPU builder (both bitmask kernels)
// against the CPU mirror, measured side by side in one run on light-like
// boxes in a 30 x 13 x 14 m room (DESIGN.md §4, §11). A benchmark, not a
// test: it prints a table, writes CSV/JSON and reports ratios, never
// pass/fail; it does check that every build gives the CPU mirror's bytes.
#include "util/atomic_file.h"
#include "bench_common.h"
#include <hbig/error.h>
#include "commands.h"

#include <hbig/gpu.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

namespace hbig {
namespace {

struct BenchGpuOptions {
    std::vector<std::uint32_t> counts{1024, 16384, 65536, 262144};
    std::uint32_t resolution = 512;
    unsigned threads = 0;
    int repeats = 7;
    double candidates = 20.0;
    std::uint64_t seed = 1;
    std::string vk_device, csv = "bench_gpu.csv", json = "bench_gpu.json";
    bool quick = false;
};

using bench::median;
using bench::room_lights;

/// One builder's medians, in milliseconds.
struct Row {
    std::string builder;
    std::uint32_t n = 0;
    double upload = 0, sort = 0, ranges = 0, bitmask = 0, hierarchy = 0, readback = 0, device = 0, total = 0;
    bool identical = true;
};

bool same_words(const Grid& a, const Grid& b)
{
    return std::ranges::equal(a.order(), b.order()) && std::ranges::equal(a.bitmask(), b.bitmask()) &&
           std::ranges::equal(a.hierarchy(), b.hierarchy());
}

Row time_cpu(const std::vector<Box>& boxes, const BuildOptions& o, int repeats, Grid& grid)
{
    grid.rebuild(boxes, o);  // warm: storage allocated and faulted in
    std::vector<double> sort, ranges, bitmask, total;
    for (int r = 0; r < repeats; ++r) {
        grid.rebuild(boxes, o);
        const BuildTimings& t = grid.timings();
        sort.push_back(t.sort_ms);
        ranges.push_back(t.ranges_ms);
        bitmask.push_back(t.bitmask_ms);
        total.push_back(t.total_ms);
    }
    Row row;
    row.builder = "cpu mirror";
    row.sort = median(sort);
    row.ranges = median(ranges);
    row.bitmask = median(bitmask);  // the CPU sweep writes the hierarchy too
    row.total = median(total);
    return row;
}

Row time_gpu(GpuBuilder& builder, const std::vector<Box>& boxes, const BuildOptions& o, BitmaskKernel kernel,
             int repeats, const Grid& reference)
{
    GpuBuildOptions g;
    g.bitmask = kernel;
    Grid grid;
    builder.build(boxes, o, grid, g);  // warm: buffers grown, grid faulted in
    Row row;
    row.builder = kernel == BitmaskKernel::Sweep ? "gpu sweep" : "gpu paper";
    row.identical = same_words(reference, grid);
    std::vector<double> f[8];
    for (int r = 0; r < repeats; ++r) {
        builder.build(boxes, o, grid, g);
        const GpuTimings& t = builder.timings();
        const double v[8] = {t.upload_ms,    t.sort_ms,     t.ranges_ms, t.bitmask_ms,
                             t.hierarchy_ms, t.readback_ms, t.device_ms, t.total_ms};
        for (int i = 0; i < 8; ++i) f[i].push_back(v[i]);
    }
    row.identical = row.identical && same_words(reference, grid);
    row.upload = median(f[0]);
    row.sort = median(f[1]);
    row.ranges = median(f[2]);
    row.bitmask = median(f[3]);
    row.hierarchy = median(f[4]);
    row.readback = median(f[5]);
    row.device = median(f[6]);
    row.total = median(f[7]);
    return row;
}

int run_bench_gpu(BenchGpuOptions o)
{
    if (o.quick) {
        o.counts = {1024, 4096};
        o.repeats = 2;
    }
    const char* lp = std::getenv("LP_NUM_THREADS");
    const std::string lp_threads = lp ? lp : "unset";
    const unsigned cpu_threads = o.threads ? o.threads : std::thread::hardware_concurrency();

    GpuContextOptions co;
    co.device = o.vk_device;
    GpuContext context(co);  // GpuUnavailable: no device, reported by main as an error
    GpuBuilder builder(context);
    const GpuDeviceInfo& d = context.device();
    std::ostringstream head;
    head << "hbig bench gpu: " << bench::machine_name() << "; device " << d.name << " (subgroup " << d.subgroup_size << ", shared "
         << d.max_shared_memory / 1024 << " KiB, storage range " << d.max_storage_buffer_range / 1048576
         << " MiB); LP_NUM_THREADS=" << lp_threads << "; CPU mirror threads " << cpu_threads << "; R "
         << o.resolution << "; sort and hierarchy on; medians of " << o.repeats << "\n";
    std::cout << head.str() << "pipelines created once in " << std::fixed << std::setprecision(1)
              << builder.pipeline_ms() << " ms\n\n";
    std::cout << std::left << std::setw(8) << "n" << std::setw(12) << "builder" << std::right << std::setw(9)
              << "upload" << std::setw(9) << "sort" << std::setw(9) << "ranges" << std::setw(9) << "bitmask"
              << std::setw(10) << "hierarchy" << std::setw(10) << "readback" << std::setw(9) << "device"
              << std::setw(9) << "total" << "  same bytes\n";

    BuildOptions bo;
    bo.resolution = o.resolution;
    bo.sort = Toggle::On;
    bo.hierarchy = Toggle::On;
    bo.threads = o.threads;
    std::vector<Row> rows;
    nlohmann::json ratios = nlohmann::json::array();
    for (std::uint32_t n : o.counts) {
        const std::vector<Box> boxes = room_lights(n, o.candidates, o.seed + n);
        Grid cpu_grid;
        Row cpu = time_cpu(boxes, bo, o.repeats, cpu_grid);
        Row sweep = time_gpu(builder, boxes, bo, BitmaskKernel::Sweep, o.repeats, cpu_grid);
        Row paper = time_gpu(builder, boxes, bo, BitmaskKernel::Paper, o.repeats, cpu_grid);
        for (Row* r : {&cpu, &sweep, &paper}) {
            r->n = n;
            const bool gpu = r != &cpu;
            const auto cell = [&](double v, int w, bool show) {
                std::cout << std::setw(w);
                if (show)
                    std::cout << v;
                else
                    std::cout << "-";
            };
            std::cout << std::left << std::setw(8) << n << std::setw(12) << r->builder << std::right
                      << std::setprecision(2);
            cell(r->upload, 9, gpu);
            cell(r->sort, 9, true);
            cell(r->ranges, 9, true);
            cell(r->bitmask, 9, true);
            cell(r->hierarchy, 10, gpu);
            cell(r->readback, 10, gpu);
            cell(r->device, 9, gpu);
            cell(r->total, 9, true);
            std::cout << "  " << (gpu ? (r->identical ? "yes" : "NO") : "(reference)") << "\n";
            rows.push_back(*r);
        }
        const auto ratio = [&](const std::string& what, double value) {
            ratios.push_back({{"n", n}, {"ratio", what}, {"value", value}});
            std::cout << "  " << std::left << std::setw(46) << what << std::right << std::setprecision(2) << value
                      << "x\n";
        };
        ratio("bitmask step: paper kernel / sweep kernel", paper.bitmask / sweep.bitmask);
        ratio("whole build: gpu (sweep) / cpu mirror", sweep.total / cpu.total);
        ratio("whole build: gpu (paper) / gpu (sweep)", paper.total / sweep.total);
        std::cout << "\n";
    }
    std::cout << "times in ms; the CPU mirror's bitmask column includes its hierarchy (one sweep); "
                 "device = first to last GPU timestamp of the four steps\n";

    std::ostringstream csv;
    csv << "device,lp_num_threads,cpu_threads,resolution,entries,builder,upload_ms,sort_ms,ranges_ms,bitmask_ms,"
           "hierarchy_ms,readback_ms,device_ms,total_ms,identical\n";
    nlohmann::json j;
    j["machine"] = bench::machine_name();
    j["device"] = d.name;
    j["lp_num_threads"] = lp_threads;
    j["cpu_threads"] = cpu_threads;
    j["resolution"] = o.resolution;
    j["pipeline_ms"] = builder.pipeline_ms();
    j["rows"] = nlohmann::json::array();
    bool all_identical = true;
    for (const Row& r : rows) {
        all_identical = all_identical && r.identical;
        csv << '"' << d.name << "\"," << lp_threads << ',' << cpu_threads << ',' << o.resolution << ',' << r.n << ','
            << r.builder << ',' << r.upload << ',' << r.sort << ',' << r.ranges << ',' << r.bitmask << ','
            << r.hierarchy << ',' << r.readback << ',' << r.device << ',' << r.total << ','
            << (r.identical ? 1 : 0) << '\n';
        j["rows"].push_back({{"entries", r.n},          {"builder", r.builder},     {"upload_ms", r.upload},
                             {"sort_ms", r.sort},       {"ranges_ms", r.ranges},    {"bitmask_ms", r.bitmask},
                             {"hierarchy_ms", r.hierarchy}, {"readback_ms", r.readback}, {"device_ms", r.device},
                             {"total_ms", r.total},     {"identical", r.identical}});
    }
    j["ratios"] = ratios;
    if (!o.csv.empty()) write_file_atomically(o.csv, csv.str());
    if (!o.json.empty()) write_file_atomically(o.json, j.dump(2) + "\n");
    std::cout << "wrote " << o.csv << " and " << o.json << "\n";
    if (!all_identical) throw RunError("a GPU build differed from the CPU mirror (see the table)");
    return 0;
}

}  // namespace

void add_bench_gpu_command(CLI::App& app, int& status)
{
    CLI::App* bench = app.get_subcommand("bench");
    auto o = std::make_shared<BenchGpuOptions>();
    CLI::App* g = bench->add_subcommand("gpu", "Per-step GPU build times (both bitmask kernels) against the CPU mirror");
    g->add_option("--counts", o->counts, "Entry counts")->capture_default_str();
    g->add_option("--resolution", o->resolution, "HBIG slabs per axis")
        ->check(CLI::Range(1u, kMaxResolution))
        ->capture_default_str();
    g->add_option("--threads", o->threads, "CPU mirror build threads (0 = all cores)")->capture_default_str();
    g->add_option("--repeats", o->repeats, "Repetitions (medians are reported)")
        ->check(CLI::Range(1, 100))
        ->capture_default_str();
    g->add_option("--candidates", o->candidates, "Target boxes per point")->capture_default_str();
    g->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    g->add_option("--vk-device", o->vk_device, "Vulkan device: index or part of its name (default: HBIG_VK_DEVICE)");
    g->add_option("--csv", o->csv, "CSV output")->capture_default_str();
    g->add_option("--json", o->json, "JSON output")->capture_default_str();
    g->add_flag("--quick", o->quick, "Tiny sizes (for the test that keeps the tool working)");
    g->callback([o, &status] { status = run_bench_gpu(*o); });
}

}  // namespace hbig
