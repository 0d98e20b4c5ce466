#include "bench/study.h"

#include "util/atomic_file.h"

#include <algorithm>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

namespace hbig::bench {

unsigned StudyOptions::threads() const
{
    return lookup.hbig.threads ? lookup.hbig.threads : std::max(1u, std::thread::hardware_concurrency());
}

nlohmann::json StudyOptions::context() const
{
    return {{"machine", machine_name()}, {"threads", threads()}, {"quick", quick}, {"options", lookup_options_json(lookup, which)}};
}

void add_study_options(CLI::App* cmd, StudyOptions& o, const LookupOptionSet& which)
{
    o.out = "bench_" + cmd->get_name();
    o.which = which;
    cmd->add_option("--out", o.out, "Output prefix: PREFIX.csv, PREFIX.json, PREFIX_*.png")->capture_default_str();
    add_lookup_options(cmd, o.lookup, which);
    cmd->add_flag("--quick", o.quick, "Tiny sizes (for the test that keeps the tool working)");
}

void add_room_options(CLI::App* cmd, RoomOptions& o)
{
    cmd->add_option("--counts", o.counts, "Entry counts")->capture_default_str();
    cmd->add_option("--candidates", o.candidates, "Target boxes per point")->capture_default_str();
    cmd->add_option("--repeats", o.repeats, "Repetitions (medians are reported)")->check(CLI::Range(1, 100))->capture_default_str();
    cmd->add_option("--seed", o.seed, "Random seed")->capture_default_str();
}

Output::Output(const StudyOptions& o)
    : prefix_(o.out), plot_context_(" (" + machine_name() + ", " + std::to_string(o.threads()) + " threads)")
{
}

void Output::plot(const std::string& name, const std::string& title, const std::string& xlabel, const std::string& ylabel,
                  const Curves& curves, bool logx, bool logy)
{
    std::vector<Series> series;
    for (const auto& [label, points] : curves) series.push_back({label, points});
    const std::string png = prefix_ + "_" + name + ".png";
    if (plot_png(png, title + plot_context_, xlabel, ylabel, series, logx, logy)) written_.push_back(png);
}

void Output::table(const std::string& name, const Table& table)
{
    const std::string csv = prefix_ + "_" + name + ".csv";
    write_file_atomically(csv, table.csv());
    written_.push_back(csv);
}

void Output::write(const Table& table, const nlohmann::json& context, const nlohmann::json& sections)
{
    nlohmann::json j = table.json(context);
    for (const auto& [key, value] : sections.items()) j[key] = value;
    write_file_atomically(prefix_ + ".csv", table.csv());
    write_file_atomically(prefix_ + ".json", j.dump(2) + "\n");
    written_.insert(written_.begin(), {prefix_ + ".csv", prefix_ + ".json"});
    std::cout << "wrote";
    for (std::size_t i = 0; i < written_.size(); ++i) std::cout << (i ? ", " : " ") << written_[i];
    std::cout << "\n";
}

void Ratios::add(std::uint32_t n, const std::string& what, double value)
{
    rows_.push_back({{"n", n}, {"ratio", what}, {"value", value}});
    std::cout << "  " << std::left << std::setw(width_) << what << std::right << std::fixed << std::setprecision(2) << value << "x\n";
}

std::vector<std::string> studied(std::optional<EntryUse> use, bool exact_only)
{
    std::vector<std::string> specs;
    for (EntryUse u : {EntryUse::Lights, EntryUse::Decals}) {
        if (use && u != *use) continue;
        for (std::string& spec : studied_strategies(u, exact_only))
            if (std::ranges::find(specs, spec) == specs.end()) specs.push_back(std::move(spec));
    }
    // Both lists are in the registry's order; so is their union, with the oracle first.
    const auto rank = [](const std::string& spec) {
        const Strategy s = parse_strategy(spec);
        return std::pair(s.info->name == kOracle ? -1 : int(s.info - strategy_table().data()), s.parameter);
    };
    std::ranges::stable_sort(specs, {}, rank);
    return specs;
}

std::vector<StudiedBuild> builds_of(const std::vector<std::string>& specs)
{
    std::vector<StudiedBuild> builds;
    for (const std::string& spec : specs) {
        if (spec != kSubject) {
            builds.push_back({spec, spec, Backend::Cpu});
            continue;
        }
        for (Backend b : {Backend::Cpu, Backend::Gpu}) builds.push_back({spec + " " + std::string(backend_name(b)), spec, b});
    }
    return builds;
}

std::string ratio_text(double a, double b)
{
    std::ostringstream s;
    s << std::fixed << std::setprecision(2) << (b > 0 ? a / b : 0.0) << "x";
    return s.str();
}

void print_notice(const std::string& notice) { std::cerr << notice << "\n"; }

}  // namespace hbig::bench
