// lookup/registry.h - every lookup strategy (DESIGN.md §5) as one row of one
// table: its name and parameter, whether it is exact, what it may look up,
// the parameters studies run it with, and its factory. make_lookup, the
// help texts, option validation and the lists that benchmarks and tests
// iterate all read this table, so a new strategy is one file (its factory)
// plus one row in registry.cpp.
#pragma once

#include "lookup/lookup.h"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hbig {

/// What a strategy may be asked to look up.
enum class EntryUse { Lights, Decals };

/// Builds a strategy over entries; parameter is 0 for a strategy without one.
using LookupFactory = std::unique_ptr<Lookup> (*)(std::uint32_t parameter, std::span<const Box> entries,
                                                  const LookupOptions& options);

/// One row of the registry.
struct StrategyInfo {
    std::string_view name;       ///< "hbig", "grid", ... (a spec is name or name:P)
    std::string_view parameter;  ///< the parameter's letter ("N", "K"); empty: none
    std::uint32_t max_parameter; ///< the parameter's range is 1..max_parameter
    std::string_view summary;    ///< one line for help texts
    bool exact;                  ///< reports every containing entry (after the in-range test)
    bool lights, decals;         ///< what it may look up
    std::vector<std::uint32_t> studied;  ///< the parameters benchmarks and tests run it with
    LookupFactory make;

    bool serves(EntryUse use) const { return use == EntryUse::Lights ? lights : decals; }
};

/// The table, in the order help texts, studies and tests list strategies.
std::span<const StrategyInfo> strategy_table();

/// A parsed spec: a row and its parameter (0 without one). What carries a
/// strategy from the command line to the build: parsed once, where the spec
/// is written (a spec converts, parse_strategy below; a bad one throws Error).
struct Strategy {
    const StrategyInfo* info = nullptr;
    std::uint32_t parameter = 0;

    Strategy() = default;
    Strategy(const StrategyInfo* row, std::uint32_t p) : info(row), parameter(p) {}
    Strategy(std::string_view spec);  // NOLINT(google-explicit-constructor): a spec is a strategy
    Strategy(const char* spec) : Strategy(std::string_view(spec)) {}
    Strategy(const std::string& spec) : Strategy(std::string_view(spec)) {}

    /// The spec again: "hbig", "grid:32".
    std::string spec() const;
    bool operator==(const Strategy& o) const { return info == o.info && parameter == o.parameter; }
};

/// Parses "name" or "name:P"; throws Error naming the spec and what is
/// known for an unknown name, a missing, extra or out-of-range parameter.
Strategy parse_strategy(std::string_view spec);

/// As parse_strategy, and refuses a strategy that cannot look up `use`;
/// what names the option in the message (e.g. "--lights").
Strategy parse_strategy(std::string_view spec, EntryUse use, std::string_view what);

/// Throws Error naming the option (what) when s cannot look up use.
void require_use(const Strategy& s, EntryUse use, std::string_view what);

/// Builds the strategy over the entries. Throws Error for invalid entries
/// (or, given a spec, a bad one: as parse_strategy).
std::unique_ptr<Lookup> make_lookup(const Strategy& strategy, std::span<const Box> entries, const LookupOptions& options = {});

/// "hbig, grid:N (N = 1..512), ..." for the strategies that serve use.
std::string strategy_help(EntryUse use);
/// Every strategy, as strategy_help lists them (lossy ones marked).
std::string strategy_help();
/// A table of every strategy, one line each: spec, what it serves, summary
/// (the end of `hbig --help`).
std::string strategy_table_text();

/// The specs to study for use: every row that serves it, each with its
/// studied parameters ("hbig", "grid:16", "grid:32", ...), in table order;
/// exact_only leaves out the lossy ones.
std::vector<std::string> studied_strategies(EntryUse use, bool exact_only = false);

}  // namespace hbig
