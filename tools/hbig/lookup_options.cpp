#include "lookup_options.h"

#include <hbig/error.h>

#include <utility>
#include <vector>

namespace hbig {
namespace {

template <class E>
using Names = std::vector<std::pair<std::string, E>>;

const Names<Backend>& backend_names()
{
    static const Names<Backend> names{{"cpu", Backend::Cpu}, {"gpu", Backend::Gpu}};
    return names;
}

const Names<Toggle>& toggle_names()
{
    static const Names<Toggle> names{{"auto", Toggle::Auto}, {"on", Toggle::On}, {"off", Toggle::Off}};
    return names;
}

template <class E>
std::string_view name_of(const Names<E>& names, E value)
{
    for (const auto& [name, v] : names)
        if (v == value) return name;
    return "?";
}

/// An option taking one of names, stored as its enum through a
/// CLI::CheckedTransformer; the help shows the names ("TEXT:{auto,on,off}=auto")
/// and a bad value is refused naming them, never the enum's numbers (which
/// the transformer alone would also accept).
template <class E>
CLI::Option* add_enum_option(CLI::App* cmd, const std::string& option, E& value, const Names<E>& names, const std::string& help)
{
    std::string keys;
    for (const auto& [name, v] : names) keys += (keys.empty() ? "" : ",") + name;
    const CLI::CheckedTransformer to_enum(names);
    const CLI::Validator named(
        [to_enum, names, keys](std::string& input) -> std::string {
            for (const auto& [name, v] : names)
                if (name == input) return to_enum(input);
            return "'" + input + "' is not one of {" + keys + "}";
        },
        "{" + keys + "}");
    return cmd->add_option(option, value, help)->transform(named)->type_name("TEXT")->default_str(std::string(name_of(names, value)));
}

}  // namespace

std::string_view backend_name(Backend b) { return name_of(backend_names(), b); }
std::string_view toggle_name(Toggle t) { return name_of(toggle_names(), t); }

void add_lookup_options(CLI::App* cmd, LookupOptions& lookup, const LookupOptionSet& which)
{
    if (which.has(LookupOptionSet::Build))
        add_enum_option(cmd, "--build", lookup.backend, backend_names(),
                        "HBIG builder; gpu falls back to cpu with a notice when no Vulkan device exists");
    if (which.has(LookupOptionSet::Build) || which.has(LookupOptionSet::VkDevice))
        cmd->add_option("--vk-device", lookup.vk_device,
                        "Vulkan device for GPU builds: index or part of its name (default: HBIG_VK_DEVICE, else the first)");
    if (which.has(LookupOptionSet::Resolution))
        cmd->add_option("--resolution", lookup.hbig.resolution, "HBIG slabs per axis")
            ->check(CLI::Range(1u, kMaxResolution))
            ->capture_default_str();
    if (which.has(LookupOptionSet::Toggles)) {
        add_enum_option(cmd, "--sort", lookup.hbig.sort, toggle_names(), "HBIG Morton sort of the entries");
        add_enum_option(cmd, "--hierarchy", lookup.hbig.hierarchy, toggle_names(), "HBIG sector hierarchy");
    }
    if (!which.threads.empty())
        cmd->add_option("--threads", lookup.hbig.threads, which.threads + " (0 = all cores)")
            ->check(CLI::Range(0u, 4096u))
            ->capture_default_str();
}

CLI::Option* add_strategy_option(CLI::App* cmd, const std::string& name, Strategy& strategy, std::optional<EntryUse> use,
                                 const std::string& description)
{
    // Parsed once, here, into the registry's value (a bad spec: Error, exit 2).
    const auto parse = [&strategy, use, name](const std::string& spec) {
        if (use) {
            strategy = parse_strategy(spec, *use, name);  // its messages name the option
            return;
        }
        try {
            strategy = parse_strategy(spec);
        } catch (const Error& e) {
            throw Error(name + ": " + e.what());
        }
    };
    return cmd->add_option_function<std::string>(name, parse, description + ": " + (use ? strategy_help(*use) : strategy_help()))
        ->default_str(strategy.spec());
}

nlohmann::json lookup_options_json(const LookupOptions& lookup, const LookupOptionSet& which)
{
    nlohmann::json j = nlohmann::json::object();
    if (which.has(LookupOptionSet::Build)) j["build"] = backend_name(lookup.backend);
    if (which.has(LookupOptionSet::Build) || which.has(LookupOptionSet::VkDevice)) j["vk_device"] = lookup.vk_device;
    if (which.has(LookupOptionSet::Resolution)) j["resolution"] = lookup.hbig.resolution;
    if (which.has(LookupOptionSet::Toggles)) {
        j["sort"] = toggle_name(lookup.hbig.sort);
        j["hierarchy"] = toggle_name(lookup.hbig.hierarchy);
    }
    if (!which.threads.empty()) j["threads"] = lookup.hbig.threads;
    return j;
}

}  // namespace hbig
