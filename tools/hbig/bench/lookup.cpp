// hbig bench lookup: build and query figures of every lookup strategy on
// light-like boxes in a 30 x 13 x 14 m room, measured side by side in one
// run (DESIGN.md §11); then each strategy's in-range lookup (query + exact
// test, as LightSet::in_range pays it) at the renderer's points: the
// atrium's scattered lights, and the shading points of its path-traced frame
// in the tracer's order (bench/render.h, renderer_points). A benchmark, not
// a test: it prints tables, writes CSV/JSON and reports ratios, never
// pass/fail.
#include "bench/frames.h"
#include "bench/study.h"

#include "lookup/registry.h"
#include "lights/light_set.h"
#include <hbig/stopwatch.h>

#include <algorithm>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <map>

namespace hbig::bench {
namespace {

struct LookupStudyOptions : StudyOptions {
    RoomOptions room{{1024, 4096, 16384, 65536}};
    std::size_t points = 100000;
    std::string work = "bench_work";   ///< --work: the scattered atrium, made once
    std::uint32_t scene_lights = 65536;  ///< --scene-lights: its lights
};

/// The renderer's points: every studied light strategy's LightSet over the
/// atrium with o.scene_lights lights, in_range timed at the frame's shading
/// points (one thread, the median of the repeats). Adds to ratios, writes
/// PREFIX_renderer.csv; returns the table's rows as JSON.
nlohmann::json renderer_points_section(const LookupStudyOptions& o, Ratios& ratios, Output& out)
{
    RenderStudyOptions ro;
    static_cast<StudyOptions&>(ro) = o;
    ro.work = o.work;
    const Frame frame = path_frame(ro);
    const LoadedScene scene(scattered_scene(o.work, "", o.scene_lights, 0), o.threads());
    const std::vector<glm::vec3> points = renderer_points(scene, frame);
    const std::string machine = machine_name();
    std::cout << "renderer points: the atrium with " << o.scene_lights << " lights, " << points.size() << " shading points of its "
              << frame.width << "x" << frame.height << " frame (first hit, then one bounce, in the renderer's tiles); query + exact test\n";
    std::cout << std::left << std::setw(10) << "strategy" << std::right << std::setw(11) << "build ms" << std::setw(13) << "ns / point"
              << std::setw(9) << "cand." << std::setw(9) << "in rng" << "\n";
    Table table({"machine", "threads", "resolution", "strategy", "builder", "lights", "entries", "points", "build_ms", "ns_per_point",
                 "candidates_per_point", "in_range_per_point"});
    std::map<std::string, double> ns;
    LookupOptions lo = o.lookup;
    lo.backend = Backend::Cpu;
    for (const std::string& spec : studied_strategies(EntryUse::Lights)) {
        if (spec == kOracle) continue;  // every entry a point: minutes at 65,536
        const LightSet set(scene.scene, kDefaultLightCutoff, spec, lo);
        std::vector<std::uint32_t> scratch, in;
        std::size_t candidates = 0, in_range = 0;
        std::vector<double> times;
        for (int r = 0; r < o.room.repeats; ++r) {
            candidates = in_range = 0;
            Stopwatch clock;
            for (const glm::vec3& p : points) {
                candidates += set.in_range(p, scratch, in);
                in_range += in.size();
            }
            times.push_back(clock.ms() * 1e6 / double(std::max<std::size_t>(points.size(), 1)));
        }
        const double per = median(times), m = double(std::max<std::size_t>(points.size(), 1));
        ns[spec] = per;
        const double build = set.entries().build_ms();
        table.add({machine, 1, o.lookup.hbig.resolution, spec, "cpu", o.scene_lights, set.entries().size(), points.size(), build, per,
                   double(candidates) / m, double(in_range) / m});
        std::cout << std::left << std::setw(10) << spec << std::right << std::fixed << std::setprecision(2) << std::setw(11) << build
                  << std::setprecision(1) << std::setw(13) << per << std::setw(9) << double(candidates) / m << std::setw(9)
                  << double(in_range) / m << "\n";
    }
    for (const auto& [spec, v] : ns)
        if (spec != kSubject && ns.count(std::string(kSubject)))
            ratios.add(o.scene_lights, "query + exact test, renderer points: " + spec + " / " + std::string(kSubject), v / ns[std::string(kSubject)]);
    out.table("renderer", table);
    return table.json({})["rows"];
}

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

/// A lookup as the room study builds it: the subject in one of its sort x
/// hierarchy variants, or another strategy as the registry makes it.
struct Variant {
    std::string strategy, label;
    Toggle sort, hierarchy;
    std::string key() const { return label.empty() ? strategy : strategy + " " + label; }
};

/// The subject in its four sort x hierarchy variants, then every other
/// studied light strategy, in the registry's order.
std::vector<Variant> lookup_variants()
{
    std::vector<Variant> variants;
    for (const std::string& spec : studied_strategies(EntryUse::Lights)) {
        if (spec != kSubject) {
            variants.push_back({spec, "", Toggle::Auto, Toggle::Auto});
            continue;
        }
        variants.insert(variants.end(), {{spec, "sort+hier", Toggle::On, Toggle::On},
                                         {spec, "sort", Toggle::On, Toggle::Off},
                                         {spec, "hier", Toggle::Off, Toggle::On},
                                         {spec, "plain", Toggle::Off, Toggle::Off}});
    }
    return variants;
}

/// The query points of every count: uniform in the room, coherent, and the
/// first 2,000 uniform ones for the oracle (which tests every entry).
struct QueryPoints {
    std::vector<Vec3> uniform, coherent, few;
};

QueryPoints query_points(std::size_t count, std::uint64_t seed)
{
    QueryPoints points;
    points.uniform = room_points(count, seed);
    points.coherent = coherent_points(count);
    points.few.assign(points.uniform.begin(),
                      points.uniform.begin() + std::ptrdiff_t(std::min<std::size_t>(points.uniform.size(), 2000)));
    return points;
}

/// One variant over the boxes: its cold builds (median of half the
/// repeats), the subject's rebuild into its own storage, and its queries.
Row measure_variant(const Variant& v, std::uint32_t n, const std::vector<Box>& boxes, const QueryPoints& points,
                    const LookupStudyOptions& o)
{
    const RoomOptions& room = o.room;
    LookupOptions lo = o.lookup;
    lo.backend = Backend::Cpu;
    lo.hbig.sort = v.sort;
    lo.hbig.hierarchy = v.hierarchy;
    std::vector<double> builds;
    std::unique_ptr<Lookup> lookup;
    for (int r = 0; r < std::max(1, room.repeats / 2); ++r) {
        Stopwatch clock;
        lookup = make_lookup(v.strategy, boxes, lo);
        builds.push_back(clock.ms());
    }
    double rebuild = 0;
    if (v.strategy == kSubject) {
        // Steady state: rebuild into the grid's own storage (no page faults).
        Grid g = Grid::build(boxes, lo.hbig);
        std::vector<double> t;
        for (int r = 0; r < room.repeats; ++r) {
            Stopwatch clock;
            g.rebuild(boxes, lo.hbig);
            t.push_back(clock.ms());
        }
        rebuild = median(t);
    }
    const bool slow = v.strategy == kOracle;  // it tests every entry
    const QueryFigures qu = time_queries(*lookup, boxes, slow ? points.few : points.uniform, room.repeats, false);
    const QueryFigures qr = time_queries(*lookup, boxes, slow ? points.few : points.uniform, room.repeats, true);
    const QueryFigures qc = time_queries(*lookup, boxes, slow ? points.few : points.coherent, room.repeats, false);
    return {v.strategy, v.label, n, median(builds), rebuild, qu.ns_per_point, qr.ns_per_point, qc.ns_per_point,
            qu.candidates, qr.in_range, lookup->stats().memory_bytes};
}

void print_row_header()
{
    std::cout << std::left << std::setw(10) << "strategy" << std::setw(11) << "variant" << std::right << std::setw(7)
              << "n" << std::setw(11) << "build ms" << std::setw(12) << "rebuild ms" << std::setw(13) << "uniform ns" << std::setw(13) << "+test ns"
              << std::setw(13) << "coherent ns" << std::setw(9) << "cand." << std::setw(9) << "in rng" << std::setw(12) << "MiB" << "\n";
}

void print_row(const Row& row)
{
    std::cout << std::left << std::setw(10) << row.strategy << std::setw(11) << row.variant << std::right
              << std::setw(7) << row.n << std::fixed << std::setprecision(3) << std::setw(11) << row.build_ms
              << std::setw(12) << row.rebuild_ms << std::setprecision(1) << std::setw(13) << row.uniform_ns
              << std::setw(13) << row.in_range_ns << std::setw(13) << row.coherent_ns << std::setw(9) << row.candidates
              << std::setw(9) << row.in_range << std::setprecision(2) << std::setw(12) << double(row.bytes) / 1048576.0 << "\n";
}

/// by[key] as operator[] would read it: a zero row where by has none.
Row row_of(const std::map<std::string, Row>& by, const std::string& key)
{
    const auto it = by.find(key);
    return it == by.end() ? Row{} : it->second;
}

/// The ratios at n entries: every other strategy's query over the subject's
/// best variant's (query alone, then with the exact test), the subject's
/// other variants' over its best, its builds over the memset of its
/// bitmask, and every other strategy's build over the subject's.
void add_ratios(Ratios& ratios, std::uint32_t n, const std::vector<Variant>& variants, const std::map<std::string, Row>& by,
                double ms_memset)
{
    const std::string subject(kSubject), best_variant = subject + " sort+hier";
    const Row best = row_of(by, best_variant);
    const auto ratio = [&](const std::string& what, double value) { ratios.add(n, what, value); };
    for (bool test : {false, true})
        for (const Variant& v : variants) {
            const Row r = row_of(by, v.key());
            const double ns = test ? r.in_range_ns : r.uniform_ns, best_ns = test ? best.in_range_ns : best.uniform_ns;
            if (v.strategy != kSubject)
                ratio(std::string(test ? "query + exact test" : "query") + ", uniform: " + v.strategy + " / " + subject, ns / best_ns);
            else if (!test && v.key() != best_variant)
                ratio("query, uniform: " + v.key() + " / sort+hier", ns / best_ns);
        }
    ratio("build: " + subject + " rebuild / memset of the bitmask", best.rebuild_ms / ms_memset);
    ratio("build: " + subject + " (cold) / memset of the bitmask", best.build_ms / ms_memset);
    for (const Variant& v : variants)
        if (v.strategy != kSubject) ratio("build: " + v.strategy + " / " + subject + " (cold)", row_of(by, v.key()).build_ms / best.build_ms);
}

/// What the room study writes to, count by count.
struct RoomResults {
    Table table{{"machine", "threads", "resolution", "strategy", "variant", "entries", "build_ms", "rebuild_ms",
                 "uniform_ns_per_point", "in_range_ns_per_point", "coherent_ns_per_point", "candidates_per_point",
                 "in_range_per_point", "bytes"}};
    Curves curves;  ///< in-range ns per point against entries, by variant
    Ratios ratios{52};
};

/// The room with n boxes: every variant measured, printed and added to the
/// table and the curves as it comes, then the memset of as many bytes as
/// the bitmask, and the ratios.
void study_count(const LookupStudyOptions& o, const std::string& machine, std::uint32_t n, const std::vector<Variant>& variants,
                 const QueryPoints& points, RoomResults& results)
{
    const RoomOptions& room = o.room;
    const std::uint32_t resolution = o.lookup.hbig.resolution;
    const std::vector<Box> boxes = room_lights(n, room.candidates, room.seed + n);
    std::map<std::string, Row> by;
    for (const Variant& v : variants) {
        const Row row = measure_variant(v, n, boxes, points, o);
        print_row(row);
        by[v.key()] = row;
        results.table.add({machine, o.threads(), resolution, row.strategy, row.variant, n, row.build_ms, row.rebuild_ms, row.uniform_ns,
                   row.in_range_ns, row.coherent_ns, row.candidates, row.in_range, row.bytes});
        results.curves[v.key()].push_back({double(n), row.in_range_ns});
    }
    // The memory-write limit: memset of as many bytes as the bitmask.
    const GridLayout L = make_layout(n, resolution, true, true);
    const double ms_memset = memset_ms(L.bitmask_words() * 4, room.repeats);
    std::cout << "  n = " << n << ": memset of the bitmask's " << std::setprecision(2)
              << double(L.bitmask_words() * 4) / 1048576.0 << " MiB takes " << std::setprecision(3) << ms_memset
              << " ms\n";
    add_ratios(results.ratios, n, variants, by, ms_memset);
    std::cout << "\n";
}

int run_lookup(LookupStudyOptions o)
{
    if (o.quick) {
        o.room.counts = {1024, 4096};
        o.points = 5000;
        o.room.repeats = 2;
        o.scene_lights = 2048;
    }
    const RoomOptions& room = o.room;
    const std::string machine = machine_name();
    std::cout << "hbig bench lookup: " << machine << ", build threads " << o.threads() << ", query 1 thread, R "
              << o.lookup.hbig.resolution << ", ~" << room.candidates << " boxes per point in a 30 x 13 x 14 m room\n\n";
    const QueryPoints points = query_points(o.points, room.seed + 100);
    const std::vector<Variant> variants = lookup_variants();

    RoomResults results;
    print_row_header();
    for (std::uint32_t n : room.counts) study_count(o, machine, n, variants, points, results);

    Output out(o);
    const nlohmann::json renderer = renderer_points_section(o, results.ratios, out);
    out.plot("query", "Query + exact test per point, uniform points", "entries", "ns per point", results.curves, true, true);
    nlohmann::json context = o.context();
    context["points"] = o.points;
    context["candidates_per_point"] = room.candidates;
    context["scene_lights"] = o.scene_lights;
    out.write(results.table, context, {{"ratios", results.ratios.json()}, {"renderer_points", renderer}});
    return 0;
}

}  // namespace

void add_lookup_study(CLI::App* cmd, int& status)
{
    LookupStudyOptions& o = study_options(cmd, status, &run_lookup);
    o.lookup.backend = Backend::Cpu;
    o.lookup.hbig.threads = 2;
    add_study_options(cmd, o, {LookupOptionSet::Resolution, "Build threads"});
    add_room_options(cmd, o.room);
    cmd->add_option("--points", o.points, "Query points per set")->capture_default_str();
    cmd->add_option("--work", o.work, "Folder for the scattered atrium of the renderer points (made once, reused)")->capture_default_str();
    cmd->add_option("--scene-lights", o.scene_lights, "Lights scattered into the atrium for the renderer points")->capture_default_str();
}

}  // namespace hbig::bench
