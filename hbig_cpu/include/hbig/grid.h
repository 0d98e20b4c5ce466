// hbig/grid.h - the Hierarchical Bitmask Implicit Grid (DESIGN.md §3).
//
// A Grid answers "which entries (closed axis-aligned boxes) may contain this
// point?" with no false negatives. Each axis is cut into R slabs; every slab
// holds one bit per entry (set when the entry's slab range on that axis
// contains the slab). A point's candidates are the AND of its three slabs'
// bits. With sorting, entries are reordered along a Morton curve so nearby
// entries share words; with the hierarchy, one bit per sector (128 entries)
// lets a query skip sectors that are empty in any of the three slabs.
//
// Storage: 3 * R * (W + ceil(W / 128)) * 16 bytes for W = ceil(n / 128),
// plus 4 bytes per entry for `order`. Prefer it over a dense 3D grid when
// there are many entries (thousands and up) and memory per cell matters:
// the cost grows with R, not R^3. Queries never allocate.
#ifndef HBIG_GRID_H
#define HBIG_GRID_H

#include <hbig/error.h>
#include <hbig/layout.h>
#include <hbig/pod_buffer.h>
#include <hbig/types.h>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace hbig {

/// Sizes and offsets of a grid, derived from n, R and the two switches.
struct GridLayout {
    std::uint32_t entries = 0;     ///< n
    std::uint32_t resolution = 1;  ///< R
    std::uint32_t sectors = 0;     ///< W = ceil(n / 128)
    std::uint32_t units = 0;       ///< ceil(W / 128), 0 without a hierarchy
    bool sorted = false;
    bool hierarchy = false;

    /// Words of one slab's bitmask row (W sectors of four words).
    std::size_t row_words() const { return std::size_t(sectors) * kWordsPerSector; }
    /// Words of one slab's hierarchy row.
    std::size_t unit_row_words() const { return std::size_t(units) * kWordsPerSector; }
    /// First word of (axis, slab) in the bitmask: axis-major, then slab.
    std::size_t row_offset(unsigned axis, std::uint32_t slab) const
    {
        return (std::size_t(axis) * resolution + slab) * row_words();
    }
    /// First word of (axis, slab) in the hierarchy.
    std::size_t unit_row_offset(unsigned axis, std::uint32_t slab) const
    {
        return (std::size_t(axis) * resolution + slab) * unit_row_words();
    }
    std::size_t bitmask_words() const { return kAxes * std::size_t(resolution) * row_words(); }
    std::size_t hierarchy_words() const
    {
        return kAxes * std::size_t(resolution) * unit_row_words();
    }
    /// Bytes of bitmask, hierarchy and order together.
    std::size_t bytes() const
    {
        return (bitmask_words() + hierarchy_words() + entries) * sizeof(std::uint32_t);
    }
};

/// A byte count as "12.3 MiB", for messages that name a size.
std::string mib_string(double bytes);

/// Checks R, n and the size; throws Error naming the size when the machine
/// cannot hold it (more than its physical memory) or the arithmetic would
/// overflow.
GridLayout make_layout(std::size_t entries, std::uint32_t resolution, bool sorted,
                       bool hierarchy);

/// Throws Error naming the first entry with a NaN or infinite coordinate, or
/// with lo > hi on some axis.
void validate_entries(std::span<const Box> entries);

/// The grid bounds for these options: the given bounds (validated) or the
/// union of the entries (an empty set gives the unit cube). An axis whose
/// extent is not positive, or so small that R / extent is not finite, is
/// widened symmetrically by max(|lo|, |hi|, 1) * 2^-20 until it is.
Box resolve_bounds(std::span<const Box> entries, const std::optional<Box>& bounds,
                   std::uint32_t resolution);

/// inv[a] = float(R) / (B.hi[a] - B.lo[a]), in float32.
Vec3 inverse_extent(const Box& bounds, std::uint32_t resolution);

/// Morton scales of a centroid box: 1024 / extent, or 0 on a degenerate axis.
Vec3 morton_scale(const Box& centroid_bounds);

/// The grid: bounds, layout, `order`, bitmask and hierarchy words. Move-only.
class Grid {
public:
    /// An empty grid: no entries, no candidates anywhere.
    Grid() = default;

    /// Builds the CPU mirror (parallel with TBB). Throws Error on invalid
    /// entries, options or sizes.
    static Grid build(std::span<const Box> entries, const BuildOptions& options = {});

    /// Rebuilds in place, reusing this grid's storage where it is large enough
    /// (the build's scratch buffers come from a small process-wide pool).
    void rebuild(std::span<const Box> entries, const BuildOptions& options = {});

    /// Prepares storage for a builder that fills the words itself (the GPU
    /// readback): sets bounds and layout, sizes the arrays, contents undefined.
    void reset(const GridLayout& layout, const Box& bounds);

    /// Calls fn(entry) for every candidate of p (DESIGN.md §3), entry being
    /// the original index. Points outside the bounds (or with NaN) have none.
    /// Candidates come in sorted order, not ascending index. Never allocates.
    template <class Fn>
    void for_each_candidate(Vec3 p, Fn&& fn) const;

    /// Calls fn(k, entry) for every candidate of points[k], k ascending, each
    /// point's candidates exactly as for_each_candidate(points[k], ...)
    /// gives them. The queries overlap: while point k's sectors are
    /// visited, point k + 1's sectors and point k + 2's hierarchy rows are
    /// already being fetched, so a run of points (a wave of shading points)
    /// costs less than the same queries one by one. Never allocates.
    template <class Fn>
    void for_each_candidate(std::span<const Vec3> points, Fn&& fn) const;

    /// The cell (slab per axis) of a point inside the bounds.
    std::uint32_t slab(unsigned axis, float x) const
    {
        return slab_of(x, bounds_.lo[int(axis)], inv_[int(axis)], layout_.resolution);
    }

    const GridLayout& layout() const { return layout_; }
    const Box& bounds() const { return bounds_; }
    Vec3 inv() const { return inv_; }
    std::size_t entries() const { return layout_.entries; }
    /// order[k]: the original index of sorted entry k (identity without sorting).
    std::span<const std::uint32_t> order() const { return {order_.data(), order_.size()}; }
    std::span<const std::uint32_t> bitmask() const { return {bitmask_.data(), bitmask_.size()}; }
    std::span<const std::uint32_t> hierarchy() const
    {
        return {hierarchy_.data(), hierarchy_.size()};
    }
    std::span<std::uint32_t> order_words() { return {order_.data(), order_.size()}; }
    std::span<std::uint32_t> bitmask_words() { return {bitmask_.data(), bitmask_.size()}; }
    std::span<std::uint32_t> hierarchy_words() { return {hierarchy_.data(), hierarchy_.size()}; }
    /// Bytes held by bitmask, hierarchy and order.
    std::size_t memory_bytes() const { return layout_.bytes(); }
    /// Times of the last CPU build (zero for a grid filled by another builder).
    const BuildTimings& timings() const { return timings_; }

private:
    /// The AND of three groups of four words (a sector, or a hierarchy unit):
    /// false when it is all zero; otherwise true, with the four words in out.
    /// The groups are 16-byte aligned (64-byte buffers, rows of 16-byte groups).
    static bool and_words(const std::uint32_t* a, const std::uint32_t* b, const std::uint32_t* c,
                          std::uint32_t out[kWordsPerSector]);
    template <class Fn>
    void visit_sector(const std::uint32_t* const rows[3], std::uint32_t sector, Fn& fn) const;

    /// A point's query in flight (for_each_candidate over points): its rows
    /// and, once its hierarchy rows are ANDed, the sectors to visit.
    struct PendingQuery {
        static constexpr unsigned kSectors = 48;  ///< more: visited by the one-point query instead
        const std::uint32_t* rows[3];
        const std::uint32_t* units[3];
        bool inside = false, overflow = false;
        unsigned count = 0;
        std::uint32_t sectors[kSectors];
    };
    /// Finds p's rows and asks for its hierarchy rows (its first lines).
    void start_query(Vec3 p, PendingQuery& q) const;
    /// ANDs q's hierarchy rows into its sector list, asking for their rows.
    void collect_sectors(PendingQuery& q) const;

    GridLayout layout_;
    Box bounds_{{0, 0, 0}, {1, 1, 1}};
    Vec3 inv_{1, 1, 1};
    WordBuffer order_, bitmask_, hierarchy_;
    BuildTimings timings_;
};

inline bool Grid::and_words(const std::uint32_t* a, const std::uint32_t* b, const std::uint32_t* c,
                            std::uint32_t out[kWordsPerSector])
{
#if defined(__SSE2__)
    // One 128-bit AND per group.
    const __m128i v = _mm_and_si128(
        _mm_and_si128(_mm_load_si128(reinterpret_cast<const __m128i*>(a)),
                      _mm_load_si128(reinterpret_cast<const __m128i*>(b))),
        _mm_load_si128(reinterpret_cast<const __m128i*>(c)));
    if (_mm_movemask_epi8(_mm_cmpeq_epi32(v, _mm_setzero_si128())) == 0xFFFF) return false;
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), v);
    return true;
#else
    std::uint32_t any = 0;
    for (unsigned j = 0; j < kWordsPerSector; ++j) {
        out[j] = a[j] & b[j] & c[j];
        any |= out[j];
    }
    return any != 0;
#endif
}

template <class Fn>
inline void Grid::visit_sector(const std::uint32_t* const rows[3], std::uint32_t sector,
                               Fn& fn) const
{
    const std::size_t w = std::size_t(sector) * kWordsPerSector;
    std::uint32_t words[kWordsPerSector];
    if (!and_words(rows[0] + w, rows[1] + w, rows[2] + w, words)) return;
    const std::uint32_t* order = order_.data();
    for (unsigned j = 0; j < kWordsPerSector; ++j) {
        std::uint32_t m = words[j];
        const std::uint32_t base = sector * kSectorEntries + j * kWordBits;
        while (m != 0) {
            fn(order[base + unsigned(std::countr_zero(m))]);
            m &= m - 1;
        }
    }
}

template <class Fn>
inline void Grid::for_each_candidate(Vec3 p, Fn&& fn) const
{
    if (layout_.entries == 0 || !bounds_.contains(p)) return;
    const std::uint32_t* rows[3];
    std::uint32_t slabs[3];
    for (unsigned a = 0; a < kAxes; ++a) {
        slabs[a] = slab(a, p[int(a)]);
        rows[a] = bitmask_.data() + layout_.row_offset(a, slabs[a]);
    }
    if (!layout_.hierarchy) {
        for (std::uint32_t s = 0; s < layout_.sectors; ++s) visit_sector(rows, s, fn);
        return;
    }
    const std::uint32_t* units[3];
    for (unsigned a = 0; a < kAxes; ++a)
        units[a] = hierarchy_.data() + layout_.unit_row_offset(a, slabs[a]);
    // Sectors that the hierarchy lets through are collected in batches and
    // prefetched in all three slabs before they are visited, so their cache
    // misses overlap instead of following one another.
    constexpr unsigned kBatch = 32;
    std::uint32_t batch[kBatch];
    unsigned count = 0;
    const auto flush = [&] {
        for (unsigned i = 0; i < count; ++i) visit_sector(rows, batch[i], fn);
        count = 0;
    };
    const std::size_t unit_words = layout_.unit_row_words();
    for (std::size_t u = 0; u < unit_words; u += kWordsPerSector) {
        std::uint32_t m[kWordsPerSector];
        if (!and_words(units[0] + u, units[1] + u, units[2] + u, m)) continue;
        for (unsigned j = 0; j < kWordsPerSector; ++j) {
            // Hierarchy word u + j covers sectors 32 (u + j) .. 32 (u + j) + 31.
            for (std::uint32_t bits = m[j]; bits != 0; bits &= bits - 1) {
                const std::uint32_t sector = std::uint32_t((u + j) * kWordBits) + unsigned(std::countr_zero(bits));
                for (unsigned a = 0; a < kAxes; ++a) __builtin_prefetch(rows[a] + std::size_t(sector) * kWordsPerSector);
                batch[count++] = sector;
                if (count == kBatch) flush();
            }
        }
    }
    flush();
}

inline void Grid::start_query(Vec3 p, PendingQuery& q) const
{
    q.inside = layout_.entries != 0 && bounds_.contains(p);
    q.count = 0;
    q.overflow = false;
    if (!q.inside) return;
    for (unsigned a = 0; a < kAxes; ++a) {
        const std::uint32_t s = slab(a, p[int(a)]);
        q.rows[a] = bitmask_.data() + layout_.row_offset(a, s);
        q.units[a] = hierarchy_.data() + layout_.unit_row_offset(a, s);
        // The first two lines of each hierarchy row (all of it up to 32,768 entries).
        __builtin_prefetch(q.units[a]);
        if (layout_.unit_row_words() > 16) __builtin_prefetch(q.units[a] + 16);
    }
}

inline void Grid::collect_sectors(PendingQuery& q) const
{
    if (!q.inside) return;
    const std::size_t unit_words = layout_.unit_row_words();
    for (std::size_t u = 0; u < unit_words; u += kWordsPerSector) {
        std::uint32_t m[kWordsPerSector];
        if (!and_words(q.units[0] + u, q.units[1] + u, q.units[2] + u, m)) continue;
        for (unsigned j = 0; j < kWordsPerSector; ++j)
            for (std::uint32_t bits = m[j]; bits != 0; bits &= bits - 1) {
                if (q.count == PendingQuery::kSectors) {
                    q.overflow = true;
                    return;
                }
                const std::uint32_t sector = std::uint32_t((u + j) * kWordBits) + unsigned(std::countr_zero(bits));
                for (unsigned a = 0; a < kAxes; ++a) __builtin_prefetch(q.rows[a] + std::size_t(sector) * kWordsPerSector);
                q.sectors[q.count++] = sector;
            }
    }
}

template <class Fn>
inline void Grid::for_each_candidate(std::span<const Vec3> points, Fn&& fn) const
{
    if (!layout_.hierarchy || layout_.entries == 0) {
        for (std::size_t k = 0; k < points.size(); ++k) for_each_candidate(points[k], [&](std::uint32_t e) { fn(k, e); });
        return;
    }
    // Three queries in flight: k visited, k + 1 collected, k + 2 started.
    PendingQuery q[3];
    const std::size_t n = points.size();
    if (n > 0) start_query(points[0], q[0]);
    if (n > 1) start_query(points[1], q[1]);
    if (n > 0) collect_sectors(q[0]);
    for (std::size_t k = 0; k < n; ++k) {
        if (k + 2 < n) start_query(points[k + 2], q[(k + 2) % 3]);
        if (k + 1 < n) collect_sectors(q[(k + 1) % 3]);
        const PendingQuery& c = q[k % 3];
        if (!c.inside) continue;
        const auto emit = [&](std::uint32_t e) { fn(k, e); };
        if (c.overflow) {
            for_each_candidate(points[k], emit);
            continue;
        }
        for (unsigned i = 0; i < c.count; ++i) visit_sector(c.rows, c.sectors[i], emit);
    }
}

}  // namespace hbig

#endif  // HBIG_GRID_H
