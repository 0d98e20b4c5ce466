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

#include <bit>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace hbig {

/// A point or a vector in float32.
struct Vec3 {
    float x = 0.0f, y = 0.0f, z = 0.0f;
    constexpr float operator[](int axis) const { return axis == 0 ? x : axis == 1 ? y : z; }
    constexpr float& operator[](int axis) { return axis == 0 ? x : axis == 1 ? y : z; }
};

/// A closed axis-aligned box [lo, hi].
struct Box {
    Vec3 lo, hi;
    /// True when lo <= p <= hi on every axis (NaN is never contained).
    constexpr bool contains(Vec3 p) const
    {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z &&
               p.z <= hi.z;
    }
    /// True when the closed boxes share at least one point.
    constexpr bool overlaps(const Box& b) const
    {
        return lo.x <= b.hi.x && hi.x >= b.lo.x && lo.y <= b.hi.y && hi.y >= b.lo.y &&
               lo.z <= b.hi.z && hi.z >= b.lo.z;
    }
};

/// A switch that can be left to the library (on from kAutoThreshold entries).
enum class Toggle { Auto, On, Off };

/// Resolves a Toggle for n entries.
constexpr bool resolve(Toggle t, std::size_t n)
{
    return t == Toggle::On || (t == Toggle::Auto && n >= kAutoThreshold);
}

/// What to build.
struct BuildOptions {
    /// Slabs per axis, 1..65536.
    std::uint32_t resolution = kDefaultResolution;
    Toggle sort = Toggle::Auto;
    Toggle hierarchy = Toggle::Auto;
    /// Grid bounds; default: the union of the entry boxes. Either way a
    /// degenerate axis is widened (see resolve_bounds).
    std::optional<Box> bounds;
    /// Worker threads for the build; 0 = TBB's default.
    unsigned threads = 0;
};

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

/// The centroid (lo + hi) * 0.5 of a box, in float32.
constexpr Vec3 centroid(const Box& b)
{
    return {(b.lo.x + b.hi.x) * 0.5f, (b.lo.y + b.hi.y) * 0.5f, (b.lo.z + b.hi.z) * 0.5f};
}

/// Per-phase times of the last build, in milliseconds.
struct BuildTimings {
    double sort_ms = 0;       ///< centroid bounds, Morton codes, radix sort
    double ranges_ms = 0;     ///< per-entry slab ranges
    double bitmask_ms = 0;    ///< bitmask words (and, on the CPU, the hierarchy)
    double hierarchy_ms = 0;  ///< hierarchy words where built as a step of its own
    double total_ms = 0;      ///< everything, allocation and validation included
};

/// Uninitialised storage for `bytes` bytes, 64-byte aligned, from the
/// process's allocator (aligned operator new), never cleared. In a renderer
/// that has loaded a scene, the allocator hands back memory the loader has
/// already touched, so a build pays no page faults. (Private mappings with
/// transparent huge pages, used before, are faulted in anew by every build:
/// on the project's virtual machine builds were 2x slower in `hbig bench
/// build` and up to 10x in a fresh `hbig render`.) Throws std::bad_alloc.
void* allocate_large(std::size_t bytes);
/// Frees what allocate_large returned for the same size.
void free_large(void* p, std::size_t bytes) noexcept;

/// Uninitialised storage of trivially copyable T from allocate_large; every
/// builder writes every element. Resizing keeps a large enough allocation.
template <class T>
class PodBuffer {
public:
    PodBuffer() = default;
    explicit PodBuffer(std::size_t count) { resize(count); }
    ~PodBuffer() { free_large(data_, capacity_ * sizeof(T)); }
    PodBuffer(PodBuffer&& o) noexcept
        : data_(std::exchange(o.data_, nullptr)), size_(std::exchange(o.size_, 0)),
          capacity_(std::exchange(o.capacity_, 0))
    {
    }
    PodBuffer& operator=(PodBuffer&& o) noexcept
    {
        std::swap(data_, o.data_);
        std::swap(size_, o.size_);
        std::swap(capacity_, o.capacity_);
        return *this;
    }
    T* data() { return data_; }
    const T* data() const { return data_; }
    T* begin() { return data_; }
    T* end() { return data_ + size_; }
    T& operator[](std::size_t i) { return data_[i]; }
    const T& operator[](std::size_t i) const { return data_[i]; }
    std::size_t size() const { return size_; }
    std::size_t capacity() const { return capacity_; }
    /// Resizes; keeps the allocation when it is large enough (contents undefined).
    void resize(std::size_t count)
    {
        if (count > capacity_) {
            T* p = static_cast<T*>(allocate_large(count * sizeof(T)));
            free_large(data_, capacity_ * sizeof(T));
            data_ = p;
            capacity_ = count;
        }
        size_ = count;
    }
    void swap(PodBuffer& o) noexcept
    {
        std::swap(data_, o.data_);
        std::swap(size_, o.size_);
        std::swap(capacity_, o.capacity_);
    }

private:
    T* data_ = nullptr;
    std::size_t size_ = 0, capacity_ = 0;
};

using WordBuffer = PodBuffer<std::uint32_t>;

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
    template <class Fn>
    void visit_sector(const std::uint32_t* const rows[3], std::uint32_t sector, Fn& fn) const;

    GridLayout layout_;
    Box bounds_{{0, 0, 0}, {1, 1, 1}};
    Vec3 inv_{1, 1, 1};
    WordBuffer order_, bitmask_, hierarchy_;
    BuildTimings timings_;
};

template <class Fn>
inline void Grid::visit_sector(const std::uint32_t* const rows[3], std::uint32_t sector,
                               Fn& fn) const
{
    const std::size_t w = std::size_t(sector) * kWordsPerSector;
    std::uint32_t words[kWordsPerSector];
#if defined(__SSE2__)
    // One 128-bit AND per sector; rows are 16-byte aligned (64-byte buffer, 16-byte rows).
    const __m128i v = _mm_and_si128(
        _mm_and_si128(_mm_load_si128(reinterpret_cast<const __m128i*>(rows[0] + w)),
                      _mm_load_si128(reinterpret_cast<const __m128i*>(rows[1] + w))),
        _mm_load_si128(reinterpret_cast<const __m128i*>(rows[2] + w)));
    if (_mm_movemask_epi8(_mm_cmpeq_epi32(v, _mm_setzero_si128())) == 0xFFFF) return;
    _mm_storeu_si128(reinterpret_cast<__m128i*>(words), v);
#else
    for (unsigned j = 0; j < kWordsPerSector; ++j)
        words[j] = rows[0][w + j] & rows[1][w + j] & rows[2][w + j];
#endif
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
#if defined(__SSE2__)
        const __m128i v = _mm_and_si128(
            _mm_and_si128(_mm_load_si128(reinterpret_cast<const __m128i*>(units[0] + u)),
                          _mm_load_si128(reinterpret_cast<const __m128i*>(units[1] + u))),
            _mm_load_si128(reinterpret_cast<const __m128i*>(units[2] + u)));
        if (_mm_movemask_epi8(_mm_cmpeq_epi32(v, _mm_setzero_si128())) == 0xFFFF) continue;
        _mm_storeu_si128(reinterpret_cast<__m128i*>(m), v);
#else
        for (unsigned j = 0; j < kWordsPerSector; ++j) m[j] = units[0][u + j] & units[1][u + j] & units[2][u + j];
#endif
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

}  // namespace hbig

#endif  // HBIG_GRID_H
