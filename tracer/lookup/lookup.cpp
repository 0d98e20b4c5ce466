// Strategy selection by name.
#include "lookup/lookup.h"

#include <charconv>

namespace hbig {

std::string lookup_names_help()
{
    return "hbig, grid:N (N = 1..512), embree, brute, embree-anyhit:K (K = 1..1024, lossy)";
}

namespace {

/// The integer after the strategy's colon, in 1..max.
std::uint32_t parameter(std::string_view spec, std::size_t at, std::uint32_t max)
{
    const std::string_view arg = spec.substr(at);
    std::uint32_t n = 0;
    const auto [end, ec] = std::from_chars(arg.data(), arg.data() + arg.size(), n);
    if (ec != std::errc() || end != arg.data() + arg.size() || n < 1 || n > max)
        throw Error("strategy '" + std::string(spec) + "': " + std::string(spec.substr(0, at - 1)) +
                    " takes an integer in 1.." + std::to_string(max));
    return n;
}

}  // namespace

std::unique_ptr<Lookup> make_lookup(std::string_view spec, std::span<const Box> entries,
                                    const LookupOptions& options)
{
    if (spec == "hbig") return make_hbig_lookup(entries, options);
    if (spec == "embree") return make_embree_lookup(entries, options);
    if (spec == "brute") return make_brute_lookup(entries, options);
    if (spec.starts_with("grid:")) return make_dense_grid_lookup(parameter(spec, 5, 512), entries, options);
    if (spec.starts_with("embree-anyhit:"))
        return make_embree_anyhit_lookup(parameter(spec, 14, 1024), entries, options);
    throw Error("unknown strategy '" + std::string(spec) + "' (known: " + lookup_names_help() + ")");
}

}  // namespace hbig
