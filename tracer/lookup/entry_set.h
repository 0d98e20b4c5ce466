// lookup/entry_set.h - the entries of one lookup: lights and decals alike
// (DESIGN.md §3, §6).
//
// Items (lights, decals) come with world boxes and an entry order. An item
// whose box misses the scene geometry's padded box is culled; the others
// become entries, numbered in the given order, their boxes cut to that
// padded box; the grid bounds are the union of the entries. Nothing is
// built when no entry remains. sorted_candidates() reports a point's
// candidates as ascending entry numbers whatever order the strategy (or the
// HBIG's Morton sort) found them in, so sums and blends run in the same
// order for every exact strategy and the images are identical.
#pragma once

#include "lookup/lookup.h"
#include "lookup/registry.h"

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

namespace hbig {

/// The geometry's box widened by 1e-3 of its size, and by at least 8 ulps
/// of its largest coordinate (hit points recomputed from barycentrics may
/// stray a few ulps outside the vertices' box).
Box padded_geometry_box(const Box& b);

/// The candidates of recent cells, kept for later points of the same cell
/// (EntrySet::candidates with a cache): one per thread. Direct-mapped by
/// cell, with enough slots to hold a tile row's cells, so a point finds
/// the cells of its left neighbour and of the row above.
struct CandidateCache {
    static constexpr std::size_t kSlots = 64;
    struct Slot {
        std::vector<std::uint32_t> candidates;
        std::uint64_t owner = 0;  ///< the id of the EntrySet whose candidates these are (0: none)
        std::uint64_t cell = Lookup::kNoCell;
    };
    std::array<Slot, kSlots> slots;
    std::uint64_t hits = 0, misses = 0;  ///< points served from the cache, and asked for
};

/// Where the entries may be: the scene geometry's box, when there is geometry.
struct EntryBounds {
    Box geometry{};             ///< the scene's (unpadded) geometry box
    bool has_geometry = false;  ///< false: every item is culled
};

class EntrySet {
public:
    /// No entries, no lookup.
    EntrySet() = default;

    /// Culls, cuts and numbers the items and builds the strategy over the
    /// entries. boxes[i] is item i's world box; order lists
    /// the items that may become entries, in entry order (items it leaves
    /// out are culled too). Throws Error (invalid boxes).
    EntrySet(std::span<const Box> boxes, std::span<const std::uint32_t> order, const EntryBounds& where, const Strategy& strategy,
             LookupOptions options);

    /// The same as assigning EntrySet(boxes, order, where, strategy,
    /// options), into the memory this set holds: its entry arrays are
    /// refilled, and its lookup rebuilt in place (Lookup::rebuild) when it
    /// is of the same strategy; the set then answers exactly as the fresh
    /// one would. A new set as far as CandidateCache is concerned. For the
    /// frames of a sequence and the passes of stochastic culling.
    void rebuild(std::span<const Box> boxes, std::span<const std::uint32_t> order, const EntryBounds& where, const Strategy& strategy,
                 LookupOptions options);
    /// True when the last build or rebuild reused this set's lookup.
    bool rebuilt_in_place() const { return in_place_; }

    /// Fills out with p's candidates as ascending entry numbers; returns how
    /// many containing entries a lossy strategy dropped (0 for exact ones).
    std::uint32_t sorted_candidates(Vec3 p, std::vector<std::uint32_t>& out) const;
    /// The same candidates in the strategy's own order (for callers that
    /// filter them first and sort only what is left).
    std::uint32_t candidates(Vec3 p, std::vector<std::uint32_t>& out) const;
    /// The candidates of p in the strategy's own order, kept in cache: asked
    /// for only when p's cell (Lookup::cell_key) is not the one the cache
    /// holds from this entry set. For a thread's run of shading points.
    /// *dropped (when given) receives what a lossy strategy dropped, as above.
    const std::vector<std::uint32_t>& candidates(Vec3 p, CandidateCache& cache, std::uint32_t* dropped = nullptr) const;

    /// True when entry e's (cut) box contains p: the first part of every in-range test.
    bool contains(std::uint32_t e, Vec3 p) const { return boxes_[e].contains(p); }
    /// Entry e's (cut) box.
    const Box& box(std::uint32_t e) const { return boxes_[e]; }
    /// The padded geometry box every entry's box is cut to
    /// (padded_geometry_box of EntryBounds::geometry): entry e's box is its
    /// item's box intersected with this one.
    const Box& cut_box() const { return cut_box_; }
    /// Asks for entry e's box in cache ahead of contains(e, p).
    void prefetch(std::uint32_t e) const { __builtin_prefetch(boxes_.data() + e); }
    /// The item entry e stands for.
    std::uint32_t item(std::uint32_t e) const { return identity_ ? e : entry_item_[e]; }
    /// True when entry e is item e for every e (nothing culled, identity order).
    bool identity() const { return identity_; }

    std::size_t size() const { return boxes_.size(); }
    /// Items that did not become entries.
    std::size_t culled() const { return items_ - size(); }
    /// The strategy, or nullptr when nothing was built.
    const Lookup* lookup() const { return lookup_.get(); }
    /// The grid bounds (the entries' union); meaningless without entries.
    const Box& bounds() const { return bounds_; }
    /// Wall time of the culling, cutting and numbering, in ms (the same work for every strategy).
    double prepare_ms() const { return prepare_ms_; }
    /// Wall time of make_lookup over the entries, in ms (0 when nothing was built).
    double build_ms() const { return build_ms_; }

private:
    PodBuffer<Box> boxes_;                 ///< per entry, cut to the padded geometry box
    PodBuffer<Box> cut_;                   ///< the build's scratch: items' boxes cut, in entry order
    PodBuffer<std::uint8_t> kept_;         ///< the build's scratch: kept or culled
    Strategy strategy_;                    ///< what lookup_ is
    PodBuffer<std::uint32_t> entry_item_;  ///< entry -> item
    std::unique_ptr<Lookup> lookup_;
    std::unique_ptr<Lookup> parked_;  ///< a lookup kept through a build with no entries
    Box bounds_{};
    Box cut_box_{};
    std::size_t items_ = 0;
    bool identity_ = false;
    bool in_place_ = false;
    double prepare_ms_ = 0, build_ms_ = 0;
    std::uint64_t id_ = 0;  ///< unique per built set, never 0 (CandidateCache::owner)
};

}  // namespace hbig
