// hbig bench gpu: per-step times of the GPU builder (both bitmask kernels)
// against the CPU mirror, measured side by side in one run on light-like
// boxes in a 30 x 13 x 14 m room (DESIGN.md §4, §11). A benchmark, not a
// test: it prints a table, writes CSV/JSON and reports ratios, never
// pass/fail; it does check that every build gives the CPU mirror's bytes.
#include "bench/study.h"

#include <hbig/error.h>
#include <hbig/gpu.h>

#include <algorithm>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace hbig::bench {
namespace {

struct GpuStudyOptions : StudyOptions {
    RoomOptions room{{1024, 16384, 65536, 262144}, 20.0, 7};
};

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

int run_gpu(GpuStudyOptions o)
{
    if (o.quick) {
        o.room.counts = {1024, 4096};
        o.room.repeats = 2;
    }
    const RoomOptions& room = o.room;
    const char* lp = std::getenv("LP_NUM_THREADS");
    const std::string lp_threads = lp ? lp : "unset";
    const unsigned cpu_threads = o.threads();

    GpuContextOptions co;
    co.device = o.lookup.vk_device;
    GpuContext context(co);  // GpuUnavailable: no device, reported by main as an error
    GpuBuilder builder(context);
    const GpuDeviceInfo& d = context.device();
    std::ostringstream head;
    head << "hbig bench gpu: " << machine_name() << "; device " << d.name << " (subgroup " << d.subgroup_size << ", shared "
         << d.max_shared_memory / 1024 << " KiB, storage range " << d.max_storage_buffer_range / 1048576
         << " MiB); LP_NUM_THREADS=" << lp_threads << "; CPU mirror threads " << cpu_threads << "; R "
         << o.lookup.hbig.resolution << "; sort and hierarchy on; medians of " << room.repeats << "\n";
    std::cout << head.str() << "pipelines created once in " << std::fixed << std::setprecision(1)
              << builder.pipeline_ms() << " ms\n\n";
    std::cout << std::left << std::setw(8) << "n" << std::setw(12) << "builder" << std::right << std::setw(9)
              << "upload" << std::setw(9) << "sort" << std::setw(9) << "ranges" << std::setw(9) << "bitmask"
              << std::setw(10) << "hierarchy" << std::setw(10) << "readback" << std::setw(9) << "device"
              << std::setw(9) << "total" << "  same bytes\n";

    BuildOptions bo = o.lookup.hbig;
    bo.sort = Toggle::On;
    bo.hierarchy = Toggle::On;
    Table table({"machine", "device", "lp_num_threads", "threads", "resolution", "entries", "builder", "upload_ms", "sort_ms",
                 "ranges_ms", "bitmask_ms", "hierarchy_ms", "readback_ms", "device_ms", "total_ms", "identical"});
    Curves curves;
    Ratios ratios(46);
    bool all_identical = true;
    for (std::uint32_t n : room.counts) {
        const std::vector<Box> boxes = room_lights(n, room.candidates, room.seed + n);
        Grid cpu_grid;
        Row cpu = time_cpu(boxes, bo, room.repeats, cpu_grid);
        Row sweep = time_gpu(builder, boxes, bo, BitmaskKernel::Sweep, room.repeats, cpu_grid);
        Row paper = time_gpu(builder, boxes, bo, BitmaskKernel::Paper, room.repeats, cpu_grid);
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
            table.add({machine_name(), d.name, lp_threads, cpu_threads, bo.resolution, n, r->builder, r->upload, r->sort, r->ranges,
                       r->bitmask, r->hierarchy, r->readback, r->device, r->total, r->identical});
            curves[r->builder].push_back({double(n), r->total});
            all_identical = all_identical && r->identical;
        }
        ratios.add(n, "bitmask step: paper kernel / sweep kernel", paper.bitmask / sweep.bitmask);
        ratios.add(n, "whole build: gpu (sweep) / cpu mirror", sweep.total / cpu.total);
        ratios.add(n, "whole build: gpu (paper) / gpu (sweep)", paper.total / sweep.total);
        std::cout << "\n";
    }
    std::cout << "times in ms; the CPU mirror's bitmask column includes its hierarchy (one sweep); "
                 "device = first to last GPU timestamp of the four steps\n";


    Output out(o);
    out.plot("total", "GPU build against the CPU mirror, whole build", "entries", "ms", curves, true, true);
    nlohmann::json run = o.context();
    run["device"] = d.name;
    run["lp_num_threads"] = lp_threads;
    run["pipeline_ms"] = builder.pipeline_ms();
    run["repeats"] = room.repeats;
    out.write(table, run, {{"ratios", ratios.json()}});
    if (!all_identical) throw RunError("a GPU build differed from the CPU mirror (see the table)");
    return 0;
}

}  // namespace

void add_gpu_study(CLI::App* cmd, int& status)
{
    GpuStudyOptions& o = study_options(cmd, status, &run_gpu);
    add_study_options(cmd, o, {LookupOptionSet::VkDevice | LookupOptionSet::Resolution, "CPU mirror build threads"});
    add_room_options(cmd, o.room);
}

}  // namespace hbig::bench
