// Strategy selection by name.
#include "lookup/lookup.h"

#include <charconv>

namespace hbig {

std::string lookup_names_help()
{
    return "hbig, grid:N (N = 1..512), embree, brute";
}

std::unique_ptr<Lookup> make_lookup(std::string_view spec, std::span<const Box> entries,
                                    const LookupOptions& options)
{
    if (spec == "hbig") return make_hbig_lookup(entries, options);
    if (spec == "embree") return make_embree_lookup(entries, options);
    if (spec == "brute") return make_brute_lookup(entries, options);
    if (spec.starts_with("grid:")) {
        const std::string_view arg = spec.substr(5);
        std::uint32_t n = 0;
        const auto [end, ec] = std::from_chars(arg.data(), arg.data() + arg.size(), n);
        if (ec != std::errc() || end != arg.data() + arg.size() || n < 1 || n > 512)
            throw Error("strategy '" + std::string(spec) + "': N must be an integer in 1..512");
        return make_dense_grid_lookup(n, entries, options);
    }
    throw Error("unknown strategy '" + std::string(spec) + "' (known: " + lookup_names_help() + ")");
}

}  // namespace hbig
