// hbig bench lookup: build and query figures of every lookup strategy on
// light-like boxes in a 30 x 13 x 14 m room, measured side by side in one
// run (DESIGN.md §11). A benchmark, not a test: it prints a table, writes
// CSV/JSON and reports ratios, never pass/fail.
#include "util/atomic_file.h"
#include "bench_common.h"
#include <hbig/error.h>
#include "commands.h"

#include "lookup/registry.h"
#include <hbig/stopwatch.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <random>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace hbig {
namespace {

struct BenchLookupOptions {
    std::vector<std::uint32_t> counts{1024, 4096, 16384, 65536};
    std::uint32_t resolution = 512;
    unsigned threads = 2;
    std::size_t points = 100000;
    double candidates = 20.0;
    int repeats = 5;
    std::uint64_t seed = 1;
    std::string csv = "bench_lookup.csv", json = "bench_lookup.json", png = "bench_lookup.png";
    bool quick = false;
};

using bench::coherent_points;
using bench::machine_name;
using bench::median;

struct QueryFigures {
    double ns_per_point = 0, candidates = 0, in_range = 0;
};

/// Median time per point of the candidate query alone, or (in_range) of the
/// query followed by the exact test of every candidate, which is what a
/// renderer pays before shading (exact strategies need no test).
QueryFigures time_queries(const Lookup& lookup, const std::vector<Box>& boxes, const std::vector<Vec3>& points,
                          int repeats, bool in_range)
{
    std::vector<std::uint32_t> out;
    out.reserve(4096);
    std::vector<double> times;
    std::size_t total = 0, inside = 0;
    const bool test = in_range && !lookup.exact();
    for (int r = 0; r < repeats; ++r) {
        total = inside = 0;
        Stopwatch clock;
        for (const Vec3& p : points) {
            out.clear();
            lookup.candidates(p, out);
            total += out.size();
            if (test)
                for (std::uint32_t e : out) inside += boxes[e].contains(p);
            else
                inside += out.size();
        }
        times.push_back(clock.ms() * 1e6 / double(points.size()));
    }
    return {median(times), double(total) / double(points.size()), double(inside) / double(points.size())};
}

/// Median time to memset `bytes` into an already-faulted buffer: the
/// memory-write limit of any builder that writes that many bytes.
double memset_ms(std::size_t bytes, int repeats)
{
    std::vector<unsigned char> buf(bytes, 1);
    std::vector<double> t;
    for (int r = 0; r < repeats; ++r) {
        Stopwatch clock;
        std::memset(buf.data(), r & 0xff, bytes);
        t.push_back(clock.ms());
        asm volatile("" ::"r"(buf.data()) : "memory");
    }
    return median(t);
}

struct Row {
    std::string strategy, variant;
    std::uint32_t n;
    double build_ms, rebuild_ms, uniform_ns, in_range_ns, coherent_ns, candidates, in_range;
    std::size_t bytes;
};

int run_bench_lookup(BenchLookupOptions o)
{
    if (o.quick) {
        o.counts = {1024, 4096};
        o.points = 5000;
        o.repeats = 2;
    }
    const std::string machine = machine_name();
    std::cout << "hbig bench lookup: " << machine << ", build threads " << o.threads << ", query 1 thread, R "
              << o.resolution << ", ~" << o.candidates << " boxes per point in a 30 x 13 x 14 m room\n\n";
    const std::vector<Vec3> uniform = bench::room_points(o.points, o.seed + 100);
    const std::vector<Vec3> coherent = coherent_points(o.points);
    const std::vector<Vec3> few(uniform.begin(), uniform.begin() + std::ptrdiff_t(std::min<std::size_t>(uniform.size(), 2000)));

    struct Variant {
        std::string strategy, label;
        Toggle sort, hierarchy;
    };
    const std::vector<Variant> variants{
        {"hbig", "sort+hier", Toggle::On, Toggle::On},  {"hbig", "sort", Toggle::On, Toggle::Off},
        {"hbig", "hier", Toggle::Off, Toggle::On},      {"hbig", "plain", Toggle::Off, Toggle::Off},
        {"grid:16", "", Toggle::Auto, Toggle::Auto},    {"grid:32", "", Toggle::Auto, Toggle::Auto},
        {"embree", "", Toggle::Auto, Toggle::Auto},     {"brute", "", Toggle::Auto, Toggle::Auto}};

    std::vector<Row> rows;
    nlohmann::json ratios = nlohmann::json::array();
    std::cout << std::left << std::setw(10) << "strategy" << std::setw(11) << "variant" << std::right << std::setw(7)
              << "n" << std::setw(11) << "build ms" << std::setw(12) << "rebuild ms" << std::setw(13) << "uniform ns" << std::setw(13) << "+test ns"
              << std::setw(13) << "coherent ns" << std::setw(9) << "cand." << std::setw(9) << "in rng" << std::setw(12) << "MiB" << "\n";
    for (std::uint32_t n : o.counts) {
        const std::vector<Box> boxes = bench::room_lights(n, o.candidates, o.seed + n);
        std::map<std::string, Row> by;
        for (const Variant& v : variants) {
            LookupOptions lo;
            lo.backend = Backend::Cpu;
            lo.hbig.resolution = o.resolution;
            lo.hbig.sort = v.sort;
            lo.hbig.hierarchy = v.hierarchy;
            lo.hbig.threads = o.threads;
            std::vector<double> builds;
            std::unique_ptr<Lookup> lookup;
            for (int r = 0; r < std::max(1, o.repeats / 2); ++r) {
                Stopwatch clock;
                lookup = make_lookup(v.strategy, boxes, lo);
                builds.push_back(clock.ms());
            }
            double rebuild = 0;
            if (v.strategy == "hbig") {
                // Steady state: rebuild into the grid's own storage (no page faults).
                Grid g = Grid::build(boxes, lo.hbig);
                std::vector<double> t;
                for (int r = 0; r < o.repeats; ++r) {
                    Stopwatch clock;
                    g.rebuild(boxes, lo.hbig);
                    t.push_back(clock.ms());
                }
                rebuild = median(t);
            }
            const bool slow = v.strategy == "brute";
            const QueryFigures qu = time_queries(*lookup, boxes, slow ? few : uniform, o.repeats, false);
            const QueryFigures qr = time_queries(*lookup, boxes, slow ? few : uniform, o.repeats, true);
            const QueryFigures qc = time_queries(*lookup, boxes, slow ? few : coherent, o.repeats, false);
            Row row{v.strategy, v.label, n, median(builds), rebuild, qu.ns_per_point, qr.ns_per_point, qc.ns_per_point,
                    qu.candidates, qr.in_range, lookup->stats().memory_bytes};
            std::cout << std::left << std::setw(10) << row.strategy << std::setw(11) << row.variant << std::right
                      << std::setw(7) << n << std::fixed << std::setprecision(3) << std::setw(11) << row.build_ms
                      << std::setw(12) << row.rebuild_ms << std::setprecision(1) << std::setw(13) << row.uniform_ns
                      << std::setw(13) << row.in_range_ns << std::setw(13) << row.coherent_ns << std::setw(9) << row.candidates << std::setw(9) << row.in_range << std::setprecision(2)
                      << std::setw(12) << double(row.bytes) / 1048576.0 << "\n";
            by[v.strategy + v.label] = row;
            rows.push_back(row);
        }
        // The memory-write limit: memset of as many bytes as the bitmask.
        const GridLayout L = make_layout(n, o.resolution, true, true);
        const double ms_memset = memset_ms(L.bitmask_words() * 4, o.repeats);
        const Row& best = by["hbigsort+hier"];
        const auto ratio = [&](const std::string& what, double value) {
            ratios.push_back({{"n", n}, {"ratio", what}, {"value", value}});
            std::cout << "  " << std::left << std::setw(52) << what << std::right << std::setprecision(2) << value
                      << "x\n";
        };
        std::cout << "  n = " << n << ": memset of the bitmask's " << std::setprecision(2)
                  << double(L.bitmask_words() * 4) / 1048576.0 << " MiB takes " << std::setprecision(3) << ms_memset
                  << " ms\n";
        ratio("query, uniform: embree / hbig", by["embree"].uniform_ns / best.uniform_ns);
        ratio("query, uniform: grid:32 / hbig", by["grid:32"].uniform_ns / best.uniform_ns);
        ratio("query + exact test, uniform: embree / hbig", by["embree"].in_range_ns / best.in_range_ns);
        ratio("query + exact test, uniform: grid:32 / hbig", by["grid:32"].in_range_ns / best.in_range_ns);
        ratio("query + exact test, uniform: grid:16 / hbig", by["grid:16"].in_range_ns / best.in_range_ns);
        ratio("query, uniform: hbig sort only / sort+hier", by["hbigsort"].uniform_ns / best.uniform_ns);
        ratio("query, uniform: hbig hier only / sort+hier", by["hbighier"].uniform_ns / best.uniform_ns);
        ratio("query, uniform: hbig plain / sort+hier", by["hbigplain"].uniform_ns / best.uniform_ns);
        ratio("build: hbig rebuild / memset of the bitmask", best.rebuild_ms / ms_memset);
        ratio("build: hbig (cold) / memset of the bitmask", best.build_ms / ms_memset);
        ratio("build: embree / hbig (cold)", by["embree"].build_ms / best.build_ms);
        std::cout << "\n";
    }

    std::ostringstream csv;
    csv << "machine,threads,resolution,strategy,variant,entries,build_ms,rebuild_ms,uniform_ns_per_point,"
           "in_range_ns_per_point,coherent_ns_per_point,candidates_per_point,bytes\n";
    nlohmann::json j;
    j["machine"] = machine;
    j["threads"] = o.threads;
    j["resolution"] = o.resolution;
    j["rows"] = nlohmann::json::array();
    for (const Row& r : rows) {
        csv << '"' << machine << "\"," << o.threads << ',' << o.resolution << ',' << r.strategy << ',' << r.variant
            << ',' << r.n << ',' << r.build_ms << ',' << r.rebuild_ms << ',' << r.uniform_ns << ',' << r.in_range_ns << ',' << r.coherent_ns
            << ',' << r.candidates << ',' << r.bytes << '\n';
        j["rows"].push_back({{"strategy", r.strategy}, {"variant", r.variant}, {"entries", r.n},
                             {"build_ms", r.build_ms}, {"rebuild_ms", r.rebuild_ms},
                             {"uniform_ns_per_point", r.uniform_ns}, {"in_range_ns_per_point", r.in_range_ns},
                             {"coherent_ns_per_point", r.coherent_ns},
                             {"candidates_per_point", r.candidates}, {"in_range_per_point", r.in_range}, {"bytes", r.bytes}});
    }
    j["ratios"] = ratios;
    if (!o.csv.empty()) write_file_atomically(o.csv, csv.str());
    if (!o.json.empty()) write_file_atomically(o.json, j.dump(2) + "\n");
    if (!o.png.empty()) {
        std::map<std::string, bench::Series> series;
        for (const Row& r : rows) {
            bench::Series& s = series[r.strategy + (r.variant.empty() ? "" : " " + r.variant)];
            s.title = r.strategy + (r.variant.empty() ? "" : " " + r.variant);
            s.points.push_back({double(r.n), r.in_range_ns});
        }
        std::vector<bench::Series> list;
        for (auto& [name, s] : series) list.push_back(s);
        bench::plot_png(o.png, "Query + exact test per point, uniform points (" + machine + ")", "entries",
                        "ns per point", list, true, true);
    }
    std::cout << "wrote " << o.csv << ", " << o.json << (o.png.empty() ? "" : " and " + o.png) << "\n";
    return 0;
}

}  // namespace

void add_bench_command(CLI::App& app, int& status)
{
    CLI::App* bench = app.add_subcommand("bench", "Benchmarks: ratios measured side by side in one run");
    bench->require_subcommand(1);
    auto o = std::make_shared<BenchLookupOptions>();
    CLI::App* l = bench->add_subcommand("lookup", "Build and query figures of every lookup strategy on light-like boxes");
    l->add_option("--counts", o->counts, "Entry counts")->capture_default_str();
    l->add_option("--resolution", o->resolution, "HBIG slabs per axis")->check(CLI::Range(1u, kMaxResolution))->capture_default_str();
    l->add_option("--threads", o->threads, "Build threads")->capture_default_str();
    l->add_option("--points", o->points, "Query points per set")->capture_default_str();
    l->add_option("--candidates", o->candidates, "Target boxes per point")->capture_default_str();
    l->add_option("--repeats", o->repeats, "Repetitions (medians are reported)")->check(CLI::Range(1, 100))->capture_default_str();
    l->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    l->add_option("--csv", o->csv, "CSV output")->capture_default_str();
    l->add_option("--json", o->json, "JSON output")->capture_default_str();
    l->add_option("--png", o->png, "Plot (gnuplot); empty: none")->capture_default_str();
    l->add_flag("--quick", o->quick, "Tiny sizes (for the test that keeps the tool working)");
    l->callback([o, &status] { status = run_bench_lookup(*o); });
}

}  // namespace hbig
