// lookup_options.h - the lookup options of the `hbig` commands, declared
// once: --build cpu|gpu, --vk-device, --resolution, --sort, --hierarchy,
// --threads, and the strategy options (--strategy, --lights, --decals).
// Every command that builds a lookup declares them here, so their names,
// values, checks and help texts are the same in `hbig query`, `hbig render`
// and every `hbig bench` study.
//
//   hbig::LookupOptions lookup;               // defaults: the command's own
//   lookup.backend = hbig::Backend::Cpu;
//   using hbig::LookupOptionSet;
//   hbig::add_lookup_options(cmd, lookup, {LookupOptionSet::Build | LookupOptionSet::Resolution | LookupOptionSet::Toggles,
//                                          "Build and render threads"});
//   hbig::add_strategy_option(cmd, "--lights", lights, hbig::EntryUse::Lights, "Light lookup strategy");
//   hbig::add_strategy_option(cmd, "--decals", decals, hbig::EntryUse::Decals, "Decal lookup strategy");
//
// The options write into the LookupOptions (and strategies) given,
// which must outlive parsing; the values they hold when declared are the
// defaults shown in the help.
#pragma once

#include "lookup/lookup.h"
#include "lookup/registry.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <utility>

namespace hbig {

/// Which lookup options a command takes: options, an or of the flags, and
/// threads, the help text of --threads.
struct LookupOptionSet {
    enum Flag : unsigned {
        Build = 1u << 0,       ///< --build cpu|gpu (LookupOptions::backend) and --vk-device
        VkDevice = 1u << 1,    ///< --vk-device alone, for a command that runs both builders itself
        Resolution = 1u << 2,  ///< --resolution (hbig.resolution)
        Toggles = 1u << 3,     ///< --sort and --hierarchy auto|on|off (hbig.sort, hbig.hierarchy)
    };
    LookupOptionSet(unsigned flags = 0, std::string threads_help = {}) : options(flags), threads(std::move(threads_help)) {}
    bool has(Flag f) const { return (options & f) != 0; }

    unsigned options;
    /// --threads (hbig.threads) with this help text, to which " (0 = all
    /// cores)" is added; empty: no --threads.
    std::string threads;
};

/// Declares on cmd the options `which` names, filling `lookup` directly.
/// Enumerated values go through CLI::CheckedTransformer (name -> enum), so
/// a bad value is a parse error (exit status 2).
void add_lookup_options(CLI::App* cmd, LookupOptions& lookup, const LookupOptionSet& which);

/// Declares `name` (e.g. "--strategy", "--lights", "--decals") as a lookup
/// strategy, parsed once into strategy while the command line is parsed
/// (the default shown is strategy's value when declared): any strategy when
/// use is empty, else one that serves use; a bad spec throws Error (exit 2).
/// The help text is description + ": " + the registry's list.
CLI::Option* add_strategy_option(CLI::App* cmd, const std::string& name, Strategy& strategy, std::optional<EntryUse> use,
                                 const std::string& description);

/// "cpu" or "gpu"; "auto", "on" or "off": the option values.
std::string_view backend_name(Backend b);
std::string_view toggle_name(Toggle t);

/// The options `which` names as they were given, for a record of a run
/// ({"build": "cpu", "vk_device": "", "resolution": 512, ...}).
nlohmann::json lookup_options_json(const LookupOptions& lookup, const LookupOptionSet& which);

}  // namespace hbig
