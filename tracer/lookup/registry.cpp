// The strategy registry: one row per strategy. A new strategy is a file
// lookup/lookup_NAME.cpp defining its factory, plus its declaration and
// row below.
#include "lookup/registry.h"

#include <algorithm>
#include <charconv>
#include <optional>

namespace hbig {

// The factories, one file each.
std::unique_ptr<Lookup> make_hbig_lookup(std::uint32_t, std::span<const Box>, const LookupOptions&);
std::unique_ptr<Lookup> make_dense_grid_lookup(std::uint32_t cells_per_axis, std::span<const Box>, const LookupOptions&);
std::unique_ptr<Lookup> make_embree_lookup(std::uint32_t, std::span<const Box>, const LookupOptions&);
std::unique_ptr<Lookup> make_embree_anyhit_lookup(std::uint32_t limit, std::span<const Box>, const LookupOptions&);
std::unique_ptr<Lookup> make_brute_lookup(std::uint32_t, std::span<const Box>, const LookupOptions&);

std::span<const StrategyInfo> strategy_table()
{
    // name, parameter, max, summary, exact, lights, decals, studied parameters, factory
    static const std::vector<StrategyInfo> table{
        {"hbig", "", 0, "the HBIG (--build, --resolution, --sort, --hierarchy)", true, true, true, {}, &make_hbig_lookup},
        {"grid", "N", 512, "dense N^3 grid, N = 1..512, each cell a list of entries", true, true, true, {16, 32}, &make_dense_grid_lookup},
        {"embree", "", 0, "Embree BVH over the boxes, rtcPointQuery", true, true, true, {}, &make_embree_lookup},
        {"embree-anyhit", "K", 1024, "a short ray keeping at most K = 1..1024 boxes (the paper's TLAS method; lossy)", false, false, true, {4},
         &make_embree_anyhit_lookup},
        {"brute", "", 0, "every entry tested; the oracle", true, true, true, {}, &make_brute_lookup},
    };
    return table;
}

Strategy::Strategy(std::string_view spec) : Strategy(parse_strategy(spec)) {}

std::string Strategy::spec() const
{
    return std::string(info->name) + (info->parameter.empty() ? "" : ":" + std::to_string(parameter));
}

Strategy parse_strategy(std::string_view spec)
{
    const std::size_t colon = spec.find(':');
    const std::string_view name = spec.substr(0, colon);
    for (const StrategyInfo& row : strategy_table()) {
        if (row.name != name) continue;
        if (row.parameter.empty()) {
            if (colon != std::string_view::npos)
                throw Error("strategy '" + std::string(spec) + "': " + std::string(name) + " takes no parameter");
            return {&row, 0};
        }
        const std::string_view arg = colon == std::string_view::npos ? std::string_view() : spec.substr(colon + 1);
        std::uint32_t p = 0;
        const auto [end, ec] = std::from_chars(arg.data(), arg.data() + arg.size(), p);
        if (arg.empty() || ec != std::errc() || end != arg.data() + arg.size() || p < 1 || p > row.max_parameter)
            throw Error("strategy '" + std::string(spec) + "': " + std::string(name) + " takes an integer in 1.." +
                        std::to_string(row.max_parameter) + " (" + std::string(name) + ":" + std::string(row.parameter) + ")");
        return {&row, p};
    }
    throw Error("unknown strategy '" + std::string(spec) + "' (known: " + strategy_help() + ")");
}

Strategy parse_strategy(std::string_view spec, EntryUse use, std::string_view what)
{
    Strategy s;
    try {
        s = parse_strategy(spec);
    } catch (const Error& e) {
        throw Error(std::string(what) + ": " + e.what());
    }
    require_use(s, use, what);
    return s;
}

void require_use(const Strategy& s, EntryUse use, std::string_view what)
{
    if (!s.info->serves(use))
        throw Error(std::string(what) + " " + s.spec() + ": " + std::string(s.info->name) + " is a " +
                    (use == EntryUse::Lights ? "decal" : "light") + " strategy (DESIGN.md §5); use one of " + strategy_help(use));
}

std::unique_ptr<Lookup> make_lookup(const Strategy& s, std::span<const Box> entries, const LookupOptions& options)
{
    return s.info->make(s.parameter, entries, options);
}

namespace {

/// The strategies that serve use (every one without a use), for help texts.
std::string help(std::optional<EntryUse> use)
{
    std::string out;
    for (const StrategyInfo& row : strategy_table()) {
        if (use && !row.serves(*use)) continue;
        out += out.empty() ? "" : ", ";
        out += row.name;
        if (!row.parameter.empty())
            out += ":" + std::string(row.parameter) + " (" + std::string(row.parameter) + " = 1.." + std::to_string(row.max_parameter) +
                   (row.exact ? ")" : ", lossy)");
    }
    return out;
}

}  // namespace

std::string strategy_help(EntryUse use) { return help(use); }
std::string strategy_help() { return help(std::nullopt); }

std::string strategy_table_text()
{
    std::string out = "Lookup strategies (--lights, --decals, --strategy):\n";
    for (const StrategyInfo& row : strategy_table()) {
        std::string spec = std::string(row.name) + (row.parameter.empty() ? "" : ":" + std::string(row.parameter));
        std::string serves = row.lights && row.decals ? "lights, decals" : row.lights ? "lights" : "decals";
        spec.resize(std::max<std::size_t>(spec.size(), 17), ' ');
        serves.resize(std::max<std::size_t>(serves.size(), 16), ' ');
        out += "  " + spec + serves + std::string(row.summary) + "\n";
    }
    return out;
}

std::vector<std::string> studied_strategies(EntryUse use, bool exact_only)
{
    std::vector<std::string> specs;
    for (const StrategyInfo& row : strategy_table()) {
        if (!row.serves(use) || (exact_only && !row.exact)) continue;
        if (row.parameter.empty()) specs.emplace_back(row.name);
        for (std::uint32_t p : row.studied) specs.push_back(std::string(row.name) + ":" + std::to_string(p));
    }
    return specs;
}

}  // namespace hbig
