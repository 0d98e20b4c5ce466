// bench/study.h - what every study of `hbig bench` shares (DESIGN.md §11):
// its row in the study table, the options every study takes, and where its
// results go. A study is one file, bench/NAME.cpp, defining
//
//   void add_NAME_study(CLI::App* cmd, int& status);   // its options and callback
//
// plus its row in bench.cpp. Every study takes --out PREFIX and writes
// PREFIX.csv (its table), PREFIX.json ({"context", "rows", ...}: the context
// names the machine, the thread count and the options) and PREFIX_*.png
// (its plots) through Output; it prints a table and the ratios measured side
// by side in the run, and never passes or fails on time.
#pragma once

#include "bench/common.h"
#include "lookup_options.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hbig::bench {

/// One row of the study table: `hbig bench NAME`.
struct Study {
    std::string_view name;
    std::string_view description;  ///< one line, for --help and --list
    /// Adds the study's options and callback to cmd, its subcommand; the
    /// callback stores the exit status in status.
    void (*add)(CLI::App* cmd, int& status);
};

/// The table (bench.cpp), in the order --help and --list show it.
std::span<const Study> study_table();

/// The options every study takes.
struct StudyOptions {
    std::string out;        ///< --out PREFIX (default bench_NAME)
    bool quick = false;     ///< --quick: tiny sizes (the tests run every study so)
    LookupOptions lookup;   ///< what the lookup options below fill (defaults: the study's)
    LookupOptionSet which;  ///< the lookup options the study declared

    /// --threads, 0 resolved to the hardware's thread count.
    unsigned threads() const;
    /// {"machine", "threads", "quick", "options": the lookup options given}.
    nlohmann::json context() const;
};

/// The options of a study, made for cmd and kept by its callback, which
/// runs run with them and stores its exit status; the caller declares them.
///
///   LightsOptions& o = study_options(cmd, status, &run_lights);
///   add_render_study_options(cmd, o);
template <class Options>
Options& study_options(CLI::App* cmd, int& status, int (*run)(Options))
{
    const auto o = std::make_shared<Options>();
    cmd->callback([o, run, &status] { status = run(*o); });
    return *o;
}

/// Declares --out (default bench_NAME of cmd), --quick and the lookup
/// options `which` names (add_lookup_options).
void add_study_options(CLI::App* cmd, StudyOptions& o, const LookupOptionSet& which);

/// The synthetic entries of the studies on light-like boxes (room_lights).
struct RoomOptions {
    std::vector<std::uint32_t> counts;  ///< --counts (default: the study's)
    double candidates = 20.0;           ///< --candidates: target boxes per point
    int repeats = 5;                    ///< --repeats (medians are reported)
    std::uint64_t seed = 1;             ///< --seed
};

/// Declares --counts, --candidates, --repeats and --seed.
void add_room_options(CLI::App* cmd, RoomOptions& o);

/// Where a study's results go: PREFIX.csv, PREFIX.json, PREFIX_NAME.csv
/// for any further table, PREFIX_NAME.png for each plot.
class Output {
public:
    /// o: the prefix, and the thread count the plot titles name.
    explicit Output(const StudyOptions& o);
    /// Draws PREFIX_name.png with gnuplot (title + machine and threads); a
    /// missing gnuplot gives a warning, not a failure.
    void plot(const std::string& name, const std::string& title, const std::string& xlabel, const std::string& ylabel,
              const Curves& curves, bool logx, bool logy);
    /// Writes a further table as PREFIX_name.csv.
    void table(const std::string& name, const Table& table);
    /// Writes PREFIX.csv and PREFIX.json = {"context": context, "rows": the
    /// table's rows} plus the members of sections (e.g. "ratios"), then
    /// prints every file written.
    void write(const Table& table, const nlohmann::json& context, const nlohmann::json& sections = nlohmann::json::object());

private:
    std::string prefix_, plot_context_;
    std::vector<std::string> written_;
};

/// Ratios measured side by side, printed as they come ("  what   1.23x")
/// and recorded as {"n", "ratio", "value"} rows.
class Ratios {
public:
    explicit Ratios(int width) : width_(width) {}
    void add(std::uint32_t n, const std::string& what, double value);
    const nlohmann::json& json() const { return rows_; }

private:
    int width_;
    nlohmann::json rows_ = nlohmann::json::array();
};

/// The strategy under study: the HBIG, the one strategy that
/// LookupOptions::backend builds on the CPU or the GPU. A study's ratios
/// are every other strategy's figure over its.
inline constexpr std::string_view kSubject = "hbig";
/// The oracle (every entry tested; it builds no structure): the reference
/// of the studies that compare results, where it runs.
inline constexpr std::string_view kOracle = "brute";

/// The studied strategies (lookup/registry.h, studied_strategies) for use,
/// or for either use when use is empty, in the registry's order but the
/// oracle first; exact_only leaves out the lossy ones.
std::vector<std::string> studied(std::optional<EntryUse> use, bool exact_only = false);

/// A strategy as a study builds it: the subject once per builder.
struct StudiedBuild {
    std::string label;  ///< "hbig cpu", "hbig gpu", "grid:32"
    std::string spec;   ///< "hbig", "grid:32"
    Backend backend;
};
std::vector<StudiedBuild> builds_of(const std::vector<std::string>& specs);

/// "1.23x": a / b (0 when b is not positive).
std::string ratio_text(double a, double b);

/// Prints a lookup's one-line notice (e.g. no Vulkan device) on standard error.
void print_notice(const std::string& notice);

}  // namespace hbig::bench
