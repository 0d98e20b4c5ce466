#include "lookup/entry_set.h"

#include "lookup/registry.h"

#include <hbig/stopwatch.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

namespace hbig {

namespace {

constexpr std::size_t kGrain = 4096;

}  // namespace

Box padded_geometry_box(const Box& b)
{
    const float size = std::max({b.hi.x - b.lo.x, b.hi.y - b.lo.y, b.hi.z - b.lo.z, 1e-3f});
    // At least 8 ulps of the largest coordinate: far from the origin a hit
    // point strays by whole ulps, and 1e-3 of the size may round to nothing.
    const float far = std::max({std::fabs(b.lo.x), std::fabs(b.lo.y), std::fabs(b.lo.z), std::fabs(b.hi.x), std::fabs(b.hi.y),
                                std::fabs(b.hi.z)});
    const float pad = std::max(size * 1e-3f, 8.0f * std::numeric_limits<float>::epsilon() * far);
    return {{b.lo.x - pad, b.lo.y - pad, b.lo.z - pad}, {b.hi.x + pad, b.hi.y + pad, b.hi.z + pad}};
}

EntrySet::EntrySet(std::span<const Box> boxes, std::span<const std::uint32_t> order, const EntryBounds& where, const Strategy& strategy,
                   LookupOptions options)
{
    rebuild(boxes, order, where, strategy, options);
}

void EntrySet::rebuild(std::span<const Box> boxes, std::span<const std::uint32_t> order, const EntryBounds& where, const Strategy& strategy,
                       LookupOptions options)
{
    static std::atomic<std::uint64_t> next_id{1};
    id_ = next_id++;
    items_ = boxes.size();
    in_place_ = false;
    build_ms_ = 0;
    Stopwatch clock;
    const Box geometry = padded_geometry_box(where.geometry);
    cut_box_ = geometry;
    const std::size_t n = order.size();
    // One parallel pass in entry order: kept or culled, and the box cut to
    // the geometry. PodBuffers are not value-initialised, so they reuse the
    // memory the loader freed without touching it twice.
    cut_.resize(n);
    kept_.resize(n);
    Box* cut = cut_.data();
    std::uint8_t* kept = kept_.data();
    tbb::task_arena arena(options.hbig.threads == 0 ? tbb::task_arena::automatic : int(options.hbig.threads));
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t k = r.begin(); k != r.end(); ++k) {
                const Box& b = boxes[order[k]];
                kept[k] = where.has_geometry && b.overlaps(geometry);
                Box c = b;
                for (int a = 0; a < 3; ++a) {
                    c.lo[a] = std::max(c.lo[a], geometry.lo[a]);
                    c.hi[a] = std::min(c.hi[a], geometry.hi[a]);
                }
                cut[k] = c;
            }
        });
    });
    // Entries in order; culled items leave no gap.
    std::size_t entries = 0;
    for (std::size_t k = 0; k < n; ++k) entries += kept[k];
    boxes_.resize(entries);
    entry_item_.resize(entries);
    std::size_t e = 0;
    identity_ = entries == items_;
    for (std::size_t k = 0; k < n; ++k) {
        if (!kept[k]) continue;
        const Box& b = cut[k];
        if (e == 0) bounds_ = b;
        for (int a = 0; a < 3; ++a) {
            bounds_.lo[a] = std::min(bounds_.lo[a], b.lo[a]);
            bounds_.hi[a] = std::max(bounds_.hi[a], b.hi[a]);
        }
        boxes_[e] = b;
        entry_item_[e] = order[k];
        identity_ = identity_ && order[k] == e;
        ++e;
    }
    prepare_ms_ = clock.ms();
    if (entries == 0) {
        // Kept for a later frame's entries (it answers nothing meanwhile: lookup() is null).
        if (lookup_ && strategy_ == strategy) parked_ = std::move(lookup_);
        lookup_.reset();
        return;
    }
    options.hbig.bounds = bounds_;
    clock.restart();
    if (!lookup_ && parked_ && strategy_ == strategy) lookup_ = std::move(parked_);
    const std::span<const Box> built{boxes_.data(), boxes_.size()};
    if (lookup_ && strategy_ == strategy) {
        try {
            in_place_ = lookup_->rebuild(built, options);
        } catch (...) {
            lookup_.reset();  // stale or half built: not to be queried
            throw;
        }
    }
    if (!in_place_) {
        lookup_.reset();  // before the new one is made: not two at once
        lookup_ = make_lookup(strategy, built, options);
    }
    strategy_ = strategy;
    build_ms_ = clock.ms();
}

std::uint32_t EntrySet::sorted_candidates(Vec3 p, std::vector<std::uint32_t>& out) const
{
    const std::uint32_t dropped = candidates(p, out);
    std::sort(out.begin(), out.end());
    return dropped;
}

const std::vector<std::uint32_t>& EntrySet::candidates(Vec3 p, CandidateCache& cache, std::uint32_t* dropped) const
{
    if (dropped) *dropped = 0;
    const std::uint64_t cell = lookup_ ? lookup_->cell_key(p) : Lookup::kNoCell;
    // A multiplicative hash's top bits pick the slot (cells of one row differ in their low bits).
    const std::size_t slot = cell == Lookup::kNoCell ? 0 : std::size_t((cell * 0x9e3779b97f4a7c15ull) >> 58);
    static_assert(CandidateCache::kSlots == 64, "the shift above picks 6 bits");
    CandidateCache::Slot& s = cache.slots[slot];
    if (cell != Lookup::kNoCell && cell == s.cell && s.owner == id_) {
        ++cache.hits;
        return s.candidates;
    }
    ++cache.misses;
    const std::uint32_t lost = candidates(p, s.candidates);  // only strategies without cell keys drop
    if (dropped) *dropped = lost;
    s.owner = id_;
    s.cell = cell;
    return s.candidates;
}

std::uint32_t EntrySet::candidates(Vec3 p, std::vector<std::uint32_t>& out) const
{
    out.clear();
    if (!lookup_) return 0;
    return lookup_->candidates_counting_drops(p, out);
}

}  // namespace hbig
