// hbig bench build: build time against entry count for every lookup
// structure (the paper's Figure 4): the HBIG on the CPU and on the GPU (with
// the GPU's per-step times) and every other studied strategy of the registry
// (grid:16, grid:32, embree, embree-anyhit:4), measured side by side in one
// run on light-like boxes. Writes PREFIX.csv, PREFIX.json and
// PREFIX_time.png; prints a table and the ratios at the largest count.
#include "bench/study.h"

#include "lookup/registry.h"

#include <iomanip>
#include <iostream>
#include <map>

namespace hbig::bench {
namespace {

struct BuildStudyOptions : StudyOptions {
    RoomOptions room{{256, 1024, 4096, 16384, 65536}};
};

int run_build(BuildStudyOptions o)
{
    if (o.quick) {
        o.room.counts = {256, 1024};
        o.room.repeats = 2;
    }
    const RoomOptions& room = o.room;
    const std::string machine = machine_name();
    const std::uint32_t resolution = o.lookup.hbig.resolution;
    std::cout << "hbig bench build: " << machine << ", build threads " << o.threads() << ", R " << resolution
              << ", median of " << room.repeats << " builds (after one warm-up)\n\n";
    // Every studied structure (the subject on both builders); the oracle builds none.
    std::vector<StudiedBuild> strategies = builds_of(studied(std::nullopt));
    std::erase_if(strategies, [](const StudiedBuild& s) { return s.spec == kOracle; });
    Table table({"machine", "threads", "resolution", "strategy", "builder", "device", "entries", "build_ms", "sort_ms", "ranges_ms",
                 "bitmask_ms", "hierarchy_ms", "upload_ms", "readback_ms", "bytes"});
    Curves curves;
    std::map<std::string, double> at_max;
    std::cout << std::left << std::setw(17) << "strategy" << std::setw(6) << "build" << std::right << std::setw(8)
              << "n" << std::setw(11) << "build ms" << std::setw(9) << "sort" << std::setw(9) << "ranges"
              << std::setw(9) << "bitmask" << std::setw(9) << "hier." << std::setw(10) << "MiB" << "\n";
    bool notified = false;
    for (std::uint32_t n : room.counts) {
        const std::vector<Box> boxes = room_lights(n, room.candidates, room.seed + n);
        for (const StudiedBuild& s : strategies) {
            LookupOptions lo = o.lookup;
            lo.backend = s.backend;
            if (!notified) lo.notice = &print_notice;
            make_lookup(s.spec, boxes, lo);  // warm-up: pipelines, thread pools, allocator
            notified = true;
            lo.notice = nullptr;
            std::vector<double> total, sort, ranges, bitmask, hierarchy, upload, readback;
            LookupStats last;
            for (int r = 0; r < room.repeats; ++r) {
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
            const double ms = median(total);
            table.add({machine, o.threads(), resolution, s.label, last.backend, last.device, n, ms, median(sort), median(ranges),
                       median(bitmask), median(hierarchy), median(upload), median(readback), last.memory_bytes});
            const std::string label = s.label + (s.backend == Backend::Gpu && last.backend != "gpu" ? " (no device: cpu)" : "");
            curves[label].push_back({double(n), ms});
            if (n == room.counts.back()) at_max[s.label] = ms;
            std::cout << std::left << std::setw(17) << s.label << std::setw(6) << last.backend << std::right
                      << std::setw(8) << n << std::fixed << std::setprecision(3) << std::setw(11) << ms
                      << std::setw(9) << median(sort) << std::setw(9) << median(ranges) << std::setw(9)
                      << median(bitmask) << std::setw(9) << median(hierarchy) << std::setprecision(2)
                      << std::setw(10) << double(last.memory_bytes) / 1048576.0 << "\n";
        }
    }
    std::cout << "\nat n = " << room.counts.back() << ":\n";
    Ratios ratios(36);
    for (const StudiedBuild& other : strategies)
        for (const StudiedBuild& subject : strategies)
            if (other.spec != kSubject && subject.spec == kSubject)
                ratios.add(room.counts.back(), "build " + other.label + " / " + subject.label, at_max[other.label] / at_max[subject.label]);

    Output out(o);
    out.plot("time", "Build time", "entries", "ms", curves, true, true);
    nlohmann::json context = o.context();
    context["repeats"] = room.repeats;
    context["candidates_per_point"] = room.candidates;
    out.write(table, context, {{"ratios", ratios.json()}});
    return 0;
}

}  // namespace

void add_build_study(CLI::App* cmd, int& status)
{
    BuildStudyOptions& o = study_options(cmd, status, &run_build);
    o.lookup.hbig.threads = 2;
    add_study_options(cmd, o, {LookupOptionSet::VkDevice | LookupOptionSet::Resolution, "Build threads"});
    add_room_options(cmd, o.room);
}

}  // namespace hbig::bench
