// lookup/lookup.h - the one interface behind which every lookup strategy
// (DESIGN.md §5) answers "which entries may contain this point?".
//
// Strategies, by name:
//   hbig      the HBIG (hbig_cpu), built on the CPU or the GPU
//   grid:N    dense N^3 grid, each cell a list of entry indices
//   embree    Embree BVH over the entry boxes, rtcPointQuery, exact test in the callback
//   brute     every entry tested; the oracle
//   embree-anyhit:K  decals: a short ray whose callback keeps at most K boxes (lossy)
#pragma once

#include <hbig/grid.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hbig {

/// Which builder makes an HBIG.
enum class Backend { Cpu, Gpu };

/// Options shared by all strategies; each reads what applies to it.
struct LookupOptions {
    /// HBIG resolution, sort, hierarchy and bounds. The bounds also limit
    /// grid:N; threads apply to every strategy's build.
    BuildOptions hbig;
    Backend backend = Backend::Gpu;
    /// Vulkan device for Backend::Gpu: index or name part; empty: HBIG_VK_DEVICE or the first.
    std::string vk_device;
    /// Called once with a one-line notice (e.g. the GPU build fell back to the CPU).
    void (*notice)(const std::string&) = nullptr;
};

/// What a strategy's build cost.
struct LookupStats {
    double build_ms = 0;           ///< wall time of the whole build
    std::size_t memory_bytes = 0;  ///< bytes the structure holds
    std::string backend = "cpu";   ///< "cpu" or "gpu" (the HBIG); "cpu" elsewhere
    BuildTimings phases;           ///< HBIG per-phase times (zero elsewhere)
    double upload_ms = 0;          ///< GPU build: entry boxes to the device
    double readback_ms = 0;        ///< GPU build: words back into the grid
    double pipeline_ms = 0;        ///< GPU build: creating the pipelines (once per process)
    std::string device;            ///< GPU build: the Vulkan device's name
};

class Lookup {
public:
    virtual ~Lookup() = default;
    /// The strategy's name as chosen ("hbig", "grid:32", "embree", "brute").
    virtual const std::string& name() const = 0;
    /// Appends the candidates of p to out, each once, in no particular order.
    /// Never misses an entry whose closed box contains p; exact strategies
    /// append nothing else. Allocates only when out must grow.
    virtual void candidates(Vec3 p, std::vector<std::uint32_t>& out) const = 0;
    /// As candidates(), and returns how many containing entries a lossy
    /// strategy (embree-anyhit:K) dropped; 0 for every other strategy.
    virtual std::uint32_t candidates_counting_drops(Vec3 p, std::vector<std::uint32_t>& out) const
    {
        candidates(p, out);
        return 0;
    }
    /// True when candidates() reports exactly the boxes that contain p
    /// (embree-anyhit:K is not: it may drop some).
    virtual bool exact() const = 0;
    virtual const LookupStats& stats() const = 0;
};

/// Builds the strategy named by spec over the entries. Throws Error for an
/// unknown name, a bad parameter (grid:0, embree-anyhit:0) or invalid entries.
std::unique_ptr<Lookup> make_lookup(std::string_view spec, std::span<const Box> entries,
                                    const LookupOptions& options = {});

/// The names make_lookup accepts, for help texts.
std::string lookup_names_help();

// One factory per strategy (one file each).
std::unique_ptr<Lookup> make_hbig_lookup(std::span<const Box> entries, const LookupOptions& options);
std::unique_ptr<Lookup> make_dense_grid_lookup(std::uint32_t cells_per_axis, std::span<const Box> entries,
                                               const LookupOptions& options);
std::unique_ptr<Lookup> make_embree_lookup(std::span<const Box> entries, const LookupOptions& options);
std::unique_ptr<Lookup> make_brute_lookup(std::span<const Box> entries, const LookupOptions& options);
std::unique_ptr<Lookup> make_embree_anyhit_lookup(std::uint32_t limit, std::span<const Box> entries,
                                                  const LookupOptions& options);

}  // namespace hbig
