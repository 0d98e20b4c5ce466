// grid:N - a dense N^3 grid over the HBIG's bounds, each cell a list of the
// entries whose slab ranges contain it (compressed rows: offsets + indices).
// The paper's A16 and A32 baselines. Storage grows with N^3 and with the
// number of cells each entry covers. Candidates are a superset of the
// containing boxes (cells use the same slab formula as the HBIG).
#include "lookup/lookup.h"
#include <hbig/stopwatch.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <unistd.h>
#include <utility>

namespace hbig {
namespace {

struct CellRange {
    std::uint32_t lo[3], hi[3];
    bool culled;
};

class DenseGridLookup final : public Lookup {
public:
    DenseGridLookup(std::uint32_t n, std::span<const Box> entries, const LookupOptions& options)
        : name_("grid:" + std::to_string(n)), n_(n)
    {
        rebuild(entries, options);
    }
    /// Into its own offsets and indices (kept when large enough).
    bool rebuild(std::span<const Box> entries, const LookupOptions& options) override
    {
        Stopwatch clock;
        validate_entries(entries);
        bounds_ = resolve_bounds(entries, options.hbig.bounds, n_);
        inv_ = inverse_extent(bounds_, n_);
        const unsigned threads = options.hbig.threads;
        tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : int(threads));
        arena.execute([&] { build(entries); });
        stats_.build_ms = clock.ms();
        stats_.memory_bytes = (offsets_.size() + indices_.size()) * sizeof(std::uint32_t);
        return true;
    }

    const std::string& name() const override { return name_; }
    void candidates(Vec3 p, std::vector<std::uint32_t>& out) const override
    {
        if (!bounds_.contains(p)) return;
        const std::size_t c = cell(slab_of(p.x, bounds_.lo.x, inv_.x, n_),
                                   slab_of(p.y, bounds_.lo.y, inv_.y, n_),
                                   slab_of(p.z, bounds_.lo.z, inv_.z, n_));
        out.insert(out.end(), indices_.begin() + offsets_[c], indices_.begin() + offsets_[c + 1]);
    }
    bool exact() const override { return false; }
    std::uint64_t cell_key(Vec3 p) const override
    {
        if (!bounds_.contains(p)) return kOutsideCell;
        return cell(slab_of(p.x, bounds_.lo.x, inv_.x, n_), slab_of(p.y, bounds_.lo.y, inv_.y, n_),
                    slab_of(p.z, bounds_.lo.z, inv_.z, n_));
    }
    const LookupStats& stats() const override { return stats_; }

private:
    std::size_t cell(std::uint32_t x, std::uint32_t y, std::uint32_t z) const
    {
        return (std::size_t(z) * n_ + y) * n_ + x;
    }

    /// Calls fn(cell, entry) for every cell of z-slice z, entries ascending.
    template <class Fn>
    void for_each_in_slice(std::span<const CellRange> ranges, std::uint32_t z, Fn&& fn) const
    {
        for (std::size_t e = 0; e < ranges.size(); ++e) {
            const CellRange& r = ranges[e];
            if (r.culled || z < r.lo[2] || z > r.hi[2]) continue;
            for (std::uint32_t y = r.lo[1]; y <= r.hi[1]; ++y)
                for (std::uint32_t x = r.lo[0]; x <= r.hi[0]; ++x) fn(cell(x, y, z), std::uint32_t(e));
        }
    }

    void build(std::span<const Box> entries)
    {
        std::vector<CellRange>& ranges = ranges_;
        ranges.resize(entries.size());
        tbb::parallel_for(std::size_t(0), entries.size(), [&](std::size_t e) {
            const Box& b = entries[e];
            CellRange& r = ranges[e];
            r.culled = !b.overlaps(bounds_);
            for (int a = 0; a < 3; ++a) {
                r.lo[a] = slab_of(b.lo[a], bounds_.lo[a], inv_[a], n_);
                r.hi[a] = slab_of(b.hi[a], bounds_.lo[a], inv_[a], n_);
            }
        });
        // The size is known before anything large is allocated: refused,
        // like the HBIG's, beyond this machine's memory.
        const std::size_t cells = std::size_t(n_) * n_ * n_;
        double listed = 0;
        for (const CellRange& r : ranges)
            if (!r.culled)
                listed += double(r.hi[0] - r.lo[0] + 1) * double(r.hi[1] - r.lo[1] + 1) * double(r.hi[2] - r.lo[2] + 1);
        const double need = double(cells + 1) * double(sizeof(std::uint64_t) + sizeof(std::uint32_t)) + listed * sizeof(std::uint32_t);
        const double have = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
        if (have > 0 && need > have)
            throw Error(name_ + " of " + std::to_string(entries.size()) + " entries needs " + mib_string(need) + ", more than the " +
                        mib_string(have) + " of memory this machine has");
        if (listed > double(0xFFFFFFFFull))
            throw Error(name_ + " would hold " + std::to_string(std::uint64_t(listed)) + " cell entries, more than 2^32 - 1");
        // Count per cell, slice-parallel (each slice owns its cells), then prefix sums.
        std::vector<std::uint64_t>& count = count_;
        count.assign(cells + 1, 0);
        tbb::parallel_for(std::uint32_t(0), n_, [&](std::uint32_t z) {
            for_each_in_slice(ranges, z, [&](std::size_t c, std::uint32_t) { ++count[c]; });
        });
        std::uint64_t total = 0;
        for (std::size_t c = 0; c <= cells; ++c) total += std::exchange(count[c], total);
        if (total > 0xFFFFFFFFull)
            throw Error(name_ + " would hold " + std::to_string(total) +
                        " cell entries, more than 2^32 - 1");
        offsets_.assign(count.begin(), count.end());
        indices_.resize(total);
        tbb::parallel_for(std::uint32_t(0), n_, [&](std::uint32_t z) {
            std::vector<std::uint32_t> cursor;  // fill cursors of this slice's cells
            const std::size_t first = cell(0, 0, z), slice = std::size_t(n_) * n_;
            cursor.assign(offsets_.begin() + first, offsets_.begin() + first + slice);
            for_each_in_slice(ranges, z, [&](std::size_t c, std::uint32_t e) {
                indices_[cursor[c - first]++] = e;
            });
        });
    }

    std::string name_;
    std::uint32_t n_;
    Box bounds_;
    Vec3 inv_;
    std::vector<std::uint32_t> offsets_, indices_;
    std::vector<CellRange> ranges_;      ///< the build's scratch, kept for the next rebuild
    std::vector<std::uint64_t> count_;  ///< the same
    LookupStats stats_;
};

}  // namespace

std::unique_ptr<Lookup> make_dense_grid_lookup(std::uint32_t cells_per_axis, std::span<const Box> entries,
                                               const LookupOptions& options)
{
    return std::make_unique<DenseGridLookup>(cells_per_axis, entries, options);
}

}  // namespace hbig
