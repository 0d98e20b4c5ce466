// hbig query: candidates of points among boxes, through any lookup strategy
// (DESIGN.md §8). Output: one line per point, candidate indices ascending.
#include "util/atomic_file.h"
#include <hbig/error.h>
#include "commands.h"
#include "lookup_options.h"
#include "text_input.h"

#include "lookup/registry.h"
#include <hbig/stopwatch.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <iostream>
#include <memory>

namespace hbig {
namespace {

struct QueryOptions {
    std::string boxes, points, output, bounds;
    Strategy strategy{"hbig"};
    LookupOptions lookup;  ///< --build (default gpu), --vk-device, --resolution, --sort, --hierarchy, --threads
    bool exact = false, stats = false;
};

void print_notice(const std::string& s) { std::cerr << s << "\n"; }

int run_query(const QueryOptions& o)
{
    const std::vector<Box> boxes = read_boxes(o.boxes);
    const std::vector<Vec3> points = read_points(o.points);

    LookupOptions lo = o.lookup;
    if (!o.bounds.empty()) {
        const std::vector<float> v = parse_float_list(o.bounds, 6, "--bounds");
        lo.hbig.bounds = Box{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
        for (int a = 0; a < 3; ++a)
            if (v[a] > v[a + 3]) throw Error("--bounds: lo > hi on axis " + std::string(1, "xyz"[a]));
    }
    lo.notice = &print_notice;

    const std::unique_ptr<Lookup> lookup = make_lookup(o.strategy, boxes, lo);

    // Query every point once, timed as a whole, into one flat array: the
    // points in one batched call (the HBIG fetches the next points' rows
    // while it reads one's).
    std::vector<std::uint32_t> all;
    std::vector<std::size_t> offsets{0};
    all.reserve(points.size() * 8);
    offsets.reserve(points.size() + 1);
    Stopwatch clock;
    lookup->candidates(points, all, offsets);
    const double query_ms = clock.ms();
    const std::size_t total_candidates = all.size();

    std::string text;
    std::size_t total_exact = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        std::vector<std::uint32_t> c(all.begin() + std::ptrdiff_t(offsets[i]), all.begin() + std::ptrdiff_t(offsets[i + 1]));
        if (o.exact)
            std::erase_if(c, [&](std::uint32_t e) { return !boxes[e].contains(points[i]); });
        std::sort(c.begin(), c.end());
        total_exact += c.size();
        for (std::size_t k = 0; k < c.size(); ++k) {
            if (k) text += ' ';
            text += std::to_string(c[k]);
        }
        text += '\n';
    }
    if (o.output.empty())
        std::cout << text << std::flush;
    else
        write_file_atomically(o.output, text);

    if (o.stats) {
        const LookupStats& s = lookup->stats();
        nlohmann::json j;
        j["strategy"] = lookup->name();
        j["build"] = s.backend;
        j["entries"] = boxes.size();
        j["points"] = points.size();
        j["resolution"] = lo.hbig.resolution;
        j["build_ms"] = s.build_ms;
        j["build_phases_ms"] = {{"sort", s.phases.sort_ms},
                                {"ranges", s.phases.ranges_ms},
                                {"bitmask", s.phases.bitmask_ms},
                                {"hierarchy", s.phases.hierarchy_ms}};
        if (s.backend == "gpu") {
            j["build_phases_ms"]["upload"] = s.upload_ms;
            j["build_phases_ms"]["readback"] = s.readback_ms;
            j["pipeline_ms"] = s.pipeline_ms;  // once per process, not part of build_ms
            j["device"] = s.device;
            j["axis_parts"] = s.axis_parts;
        }
        j["query_ns_per_point"] = points.empty() ? 0.0 : query_ms * 1e6 / double(points.size());
        j["candidates_per_point"] = double(total_candidates) / double(points.size());
        if (o.exact) j["exact_per_point"] = double(total_exact) / double(points.size());
        j["bytes"] = s.memory_bytes;
        std::cerr << j.dump(2) << "\n";
    }
    return 0;
}

}  // namespace

void add_query_command(CLI::App& app, int& status)
{
    auto o = std::make_shared<QueryOptions>();
    CLI::App* q = app.add_subcommand("query", "Candidates of points among boxes, through a lookup strategy");
    q->add_option("--boxes", o->boxes, "Boxes file: one `lox loy loz hix hiy hiz` per line")->required();
    q->add_option("--points", o->points, "Points file: one `x y z` per line")->required();
    q->add_option("-o,--output", o->output, "Output file (default: standard output)");
    add_strategy_option(q, "--strategy", o->strategy, std::nullopt, "Lookup strategy");
    add_lookup_options(q, o->lookup, {LookupOptionSet::Build | LookupOptionSet::Resolution | LookupOptionSet::Toggles, "Build threads"});
    q->add_option("--bounds", o->bounds, "Grid bounds x0,y0,z0,x1,y1,z1 (default: union of the boxes)");
    q->add_flag("--exact", o->exact, "Keep only boxes whose closed box contains the point");
    q->add_flag("--stats", o->stats, "Print build and query figures as JSON on standard error");
    q->callback([o, &status] { status = run_query(*o); });
}

}  // namespace hbig
