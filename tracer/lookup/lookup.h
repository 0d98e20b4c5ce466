// lookup/lookup.h - the one interface behind which every lookup strategy
// (DESIGN.md §5) answers "which entries may contain this point?".
//
// The strategies themselves are rows of lookup/registry.h, one file each
// (lookup_NAME.cpp); make_lookup builds one by name.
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
    std::uint32_t axis_parts = 0;  ///< GPU build: buffers each axis was split into (maxStorageBufferRange)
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
    /// The candidates of every point, points in order, appended to out:
    /// point k's are out[ends[k - 1] .. ends[k]) (from ends' and out's sizes
    /// on entry), each point's exactly as candidates(points[k], out) gives
    /// them. The HBIG answers a run of points at once (Grid::for_each_candidate
    /// over a span: the next points' rows are fetched while one is read);
    /// the others point by point.
    virtual void candidates(std::span<const Vec3> points, std::vector<std::uint32_t>& out, std::vector<std::size_t>& ends) const
    {
        for (const Vec3& p : points) {
            candidates(p, out);
            ends.push_back(out.size());
        }
    }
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
    /// No cell key (cell_key): the candidates must be asked for every point.
    static constexpr std::uint64_t kNoCell = ~std::uint64_t(0);
    /// The cell key of every point outside a keyed strategy's bounds (no candidates).
    static constexpr std::uint64_t kOutsideCell = std::uint64_t(1) << 63;
    /// For strategies whose candidates are a function of a cell (hbig: the
    /// point's three slabs; grid:N: its cell; a point outside the bounds:
    /// one key of its own): two points with the same key, other than
    /// kNoCell, have the same candidates in the same order, so a caller may
    /// keep the last point's (neighbouring shading points often share a
    /// cell). kNoCell for the others.
    virtual std::uint64_t cell_key(Vec3) const { return kNoCell; }
    virtual const LookupStats& stats() const = 0;
    /// Rebuilds over new entries with new options (a new frame's boxes and
    /// bounds) into the memory the structure already holds, where the
    /// strategy can: the result answers exactly as a fresh make_lookup over
    /// the same entries would, and stats() describes the new build. False
    /// (nothing changed) for a strategy that cannot; the caller then makes
    /// a new one. Throws Error as a fresh build would (the lookup is then
    /// empty or stale and must not be queried).
    virtual bool rebuild(std::span<const Box> entries, const LookupOptions& options)
    {
        (void)entries;
        (void)options;
        return false;
    }
};

}  // namespace hbig
