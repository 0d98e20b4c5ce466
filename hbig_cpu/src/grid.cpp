// The CPU mirror of the HBIG build (DESIGN.md §3): validation, bounds,
// Morton sort, slab ranges, then bitmask and hierarchy in one sweep.
#include <hbig/grid.h>
#include <hbig/stopwatch.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <numeric>
#include <sstream>
#include <utility>
#include <vector>
#include <unistd.h>

namespace hbig {
namespace {


double physical_memory_bytes()
{
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page > 0 ? double(pages) * double(page)
                                 : std::numeric_limits<double>::infinity();
}

Box empty_box()
{
    constexpr float inf = std::numeric_limits<float>::infinity();
    return {{inf, inf, inf}, {-inf, -inf, -inf}};
}

Box merge(Box a, const Box& b)
{
    for (int i = 0; i < 3; ++i) {
        a.lo[i] = std::min(a.lo[i], b.lo[i]);
        a.hi[i] = std::max(a.hi[i], b.hi[i]);
    }
    return a;
}

bool finite(const Box& b)
{
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(b.lo[a]) || !std::isfinite(b.hi[a])) return false;
    return true;
}

/// Slab range of one entry on each axis (slabs fit 16 bits since R <= 65536).
/// A culled entry (outside the bounds) has lo > hi on axis 0 and sets no bits.
struct SlabRange {
    std::uint16_t lo[3], hi[3];
    bool culled() const { return lo[0] > hi[0]; }
};

/// One pass over the entries: their union, their centroids' union, and the
/// first entry with a non-finite coordinate or lo > hi (n if none).
struct EntrySummary {
    Box boxes = empty_box(), centroids = empty_box();
    std::size_t first_invalid = std::numeric_limits<std::size_t>::max();
};

bool valid(const Box& b)
{
    return finite(b) && b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z;
}

EntrySummary summarize(std::span<const Box> entries)
{
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, entries.size(), 4096), EntrySummary{},
        [&](const tbb::blocked_range<std::size_t>& r, EntrySummary acc) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const Box& b = entries[i];
                if (!valid(b)) {
                    acc.first_invalid = std::min(acc.first_invalid, i);
                    continue;
                }
                const Vec3 c = centroid(b);
                acc.boxes = merge(acc.boxes, b);
                acc.centroids = merge(acc.centroids, Box{c, c});
            }
            return acc;
        },
        [](EntrySummary a, const EntrySummary& b) {
            a.boxes = merge(a.boxes, b.boxes);
            a.centroids = merge(a.centroids, b.centroids);
            a.first_invalid = std::min(a.first_invalid, b.first_invalid);
            return a;
        });
}

[[noreturn]] void throw_invalid(const Box& b, std::size_t i)
{
    if (!finite(b)) throw Error("entry " + std::to_string(i) + " has a NaN or infinite coordinate");
    for (int a = 0; a < 3; ++a)
        if (b.lo[a] > b.hi[a]) throw Error("entry " + std::to_string(i) + " has lo > hi on axis " + std::string(1, "xyz"[a]));
    throw Error("entry " + std::to_string(i) + " is invalid");
}

/// The grid bounds: the given ones (validated) or the union, widened where degenerate.
Box finish_bounds(const std::optional<Box>& given, const Box& entry_union, std::size_t n, std::uint32_t resolution)
{
    Box b;
    if (given) {
        b = *given;
        if (!finite(b)) throw Error("grid bounds have a NaN or infinite coordinate");
        for (int a = 0; a < 3; ++a)
            if (b.lo[a] > b.hi[a]) throw Error("grid bounds have lo > hi on axis " + std::string(1, "xyz"[a]));
    } else if (n == 0) {
        b = {{0, 0, 0}, {1, 1, 1}};
    } else {
        b = entry_union;
    }
    for (int a = 0; a < 3; ++a) {
        // Widen until R / extent is a positive finite float; each step doubles.
        float d = std::max({std::fabs(b.lo[a]), std::fabs(b.hi[a]), 1.0f}) * 0x1p-20f;
        while (!(b.hi[a] - b.lo[a] > 0.0f) || !std::isfinite(float(resolution) / (b.hi[a] - b.lo[a]))) {
            b.lo[a] = std::max(b.lo[a] - d, -std::numeric_limits<float>::max());
            b.hi[a] = std::min(b.hi[a] + d, std::numeric_limits<float>::max());
            d *= 2.0f;
        }
    }
    return b;
}

/// Per-thread scratch of the sweep: entries bucketed by first and last slab,
/// the current words, active entries per sector, current hierarchy words.
struct SweepScratch {
    std::vector<std::uint32_t> first, last, by_first, by_last, cur, active, unit;
};

/// Stable LSD radix sort of 30-bit keys (3 passes of 10 bits) carrying the
/// original indices; equal keys keep their input order.
void radix_sort_by_key(WordBuffer& keys, WordBuffer& values, WordBuffer& keys2, WordBuffer& values2)
{
    const std::size_t n = keys.size();
    keys2.resize(n);
    values2.resize(n);
    constexpr unsigned kDigitBits = kMortonBits, kDigits = 1u << kDigitBits;
    for (unsigned pass = 0; pass < 3; ++pass) {
        const unsigned shift = pass * kDigitBits;
        std::array<std::uint32_t, kDigits> count{};
        for (std::size_t i = 0; i < n; ++i) ++count[(keys[i] >> shift) & (kDigits - 1)];
        std::uint32_t sum = 0;
        for (auto& c : count) sum += std::exchange(c, sum);
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint32_t d = (keys[i] >> shift) & (kDigits - 1);
            const std::uint32_t dst = count[d]++;
            keys2[dst] = keys[i];
            values2[dst] = values[i];
        }
        keys.swap(keys2);
        values.swap(values2);
    }
}

}  // namespace

/// Buffers a build needs besides the grid itself. They live in a small
/// process-wide pool, so that builds after the first, of any grid, allocate
/// (and page-fault) nothing but the grid's own storage.
struct BuildScratch {
    WordBuffer keys, values, keys2, values2;
    PodBuffer<SlabRange> ranges, sorted_ranges;
    tbb::enumerable_thread_specific<SweepScratch> sweep;
    std::size_t bytes() const
    {
        return (keys.capacity() + values.capacity() + keys2.capacity() + values2.capacity()) * 4 +
               (ranges.capacity() + sorted_ranges.capacity()) * sizeof(SlabRange);
    }
};

namespace {

/// Scratch for one build: taken from the pool (or made), given back after.
class PooledScratch {
public:
    PooledScratch()
    {
        const std::lock_guard<std::mutex> lock(mutex());
        if (!pool().empty()) {
            s_ = std::move(pool().back());
            pool().pop_back();
        } else {
            s_ = std::make_unique<BuildScratch>();
        }
    }
    ~PooledScratch()
    {
        // Keep a few, and none that grew past 256 MiB (a one-off huge build).
        constexpr std::size_t kKeep = 4, kMaxBytes = std::size_t(256) << 20;
        const std::lock_guard<std::mutex> lock(mutex());
        if (pool().size() < kKeep && s_->bytes() <= kMaxBytes) pool().push_back(std::move(s_));
    }
    PooledScratch(const PooledScratch&) = delete;
    PooledScratch& operator=(const PooledScratch&) = delete;
    BuildScratch& operator*() { return *s_; }

private:
    static std::mutex& mutex()
    {
        static std::mutex m;
        return m;
    }
    static std::vector<std::unique_ptr<BuildScratch>>& pool()
    {
        static std::vector<std::unique_ptr<BuildScratch>> p;
        return p;
    }
    std::unique_ptr<BuildScratch> s_;
};

}  // namespace

namespace {

/// Slab ranges of every entry in input order and, when sorting, its Morton
/// key: one pass that reads each box once.
void ranges_and_keys(std::span<const Box> entries, const Box& bounds, Vec3 inv, std::uint32_t R,
                     const Box* centroid_bounds, BuildScratch& scratch)
{
    const std::size_t n = entries.size();
    scratch.ranges.resize(n);
    Vec3 scale;
    if (centroid_bounds) {
        scale = morton_scale(*centroid_bounds);
        scratch.keys.resize(n);
        scratch.values.resize(n);
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const Box& b = entries[i];
            SlabRange& sr = scratch.ranges[i];
            for (int a = 0; a < 3; ++a) {
                sr.lo[a] = std::uint16_t(slab_of(b.lo[a], bounds.lo[a], inv[a], R));
                sr.hi[a] = std::uint16_t(slab_of(b.hi[a], bounds.lo[a], inv[a], R));
            }
            if (!b.overlaps(bounds)) sr.lo[0] = 1, sr.hi[0] = 0;
            if (centroid_bounds) {
                const Vec3 c = centroid(b);
                const Box& C = *centroid_bounds;
                scratch.keys[i] = morton_code(morton_cell(c.x, C.lo.x, scale.x), morton_cell(c.y, C.lo.y, scale.y),
                                              morton_cell(c.z, C.lo.z, scale.z));
                scratch.values[i] = std::uint32_t(i);
            }
        }
    });
}

constexpr unsigned kGroupSectors = kWordBits;        // sectors behind one hierarchy word
constexpr unsigned kChunkSectors = 2 * kGroupSectors;  // sectors per sweep task (1 KiB of each row)

/// Writes the bitmask words of sectors [64c, 64c + 64) on one axis for every
/// slab, and their hierarchy words. A scanline sweep: entries are bucketed by
/// first and last slab; going up the slabs, an entry's bit joins the current
/// words at its first slab and leaves after its last, and each slab's row
/// segment is one contiguous copy of the current words. Per-sector counts of
/// active entries give the hierarchy bits without testing any word. So every
/// output word is written exactly once, in rows, at close to memset speed.
void sweep_chunk(const GridLayout& L, unsigned axis, std::uint32_t chunk, std::span<const SlabRange> ranges,
                 std::uint32_t* bitmask, std::uint32_t* hierarchy, SweepScratch& S)
{
    const std::uint32_t R = L.resolution;
    const std::uint32_t c0 = chunk * kChunkSectors, c1 = std::min(L.sectors, c0 + kChunkSectors);
    const std::size_t k0 = std::size_t(c0) * kSectorEntries, k1 = std::min<std::size_t>(L.entries, std::size_t(c1) * kSectorEntries);
    const std::size_t words = std::size_t(c1 - c0) * kWordsPerSector;
    // Hierarchy words this task owns; the last task also zeroes the unit row's tail.
    const std::size_t h0 = c0 / kGroupSectors;
    const std::size_t h1 = c1 >= L.sectors ? L.unit_row_words() : (c1 + kGroupSectors - 1) / kGroupSectors;

    // Bucket the entries by first and last slab (counting sort; ascending k within a slab).
    S.first.assign(std::size_t(R) + 1, 0);
    S.last.assign(std::size_t(R) + 1, 0);
    for (std::size_t k = k0; k < k1; ++k)
        if (!ranges[k].culled()) {
            ++S.first[std::size_t(ranges[k].lo[axis]) + 1];
            ++S.last[std::size_t(ranges[k].hi[axis]) + 1];
        }
    for (std::uint32_t s = 0; s < R; ++s) {
        S.first[s + 1] += S.first[s];
        S.last[s + 1] += S.last[s];
    }
    S.by_first.resize(S.first[R]);
    S.by_last.resize(S.last[R]);
    std::uint32_t* at_first = S.first.data();  // used as fill cursors, then restored
    std::uint32_t* at_last = S.last.data();
    for (std::size_t k = k0; k < k1; ++k) {
        const SlabRange& r = ranges[k];
        if (r.culled()) continue;
        S.by_first[at_first[r.lo[axis]]++] = std::uint32_t(k - k0);
        S.by_last[at_last[r.hi[axis]]++] = std::uint32_t(k - k0);
    }
    // Each cursor now holds the next slab's start: shift back by one.
    for (std::uint32_t s = R; s > 0; --s) {
        at_first[s] = at_first[s - 1];
        at_last[s] = at_last[s - 1];
    }
    at_first[0] = at_last[0] = 0;
    S.cur.assign(words, 0);
    S.active.assign(c1 - c0, 0);
    // Covers the chunk's sectors, and with a hierarchy the words this task writes.
    S.unit.assign(std::max<std::size_t>(L.hierarchy ? h1 - h0 : 0, (c1 - c0 + kGroupSectors - 1) / kGroupSectors), 0);
    std::uint32_t* cur = S.cur.data();
    std::uint32_t* unit = S.unit.data();
    std::uint32_t* active = S.active.data();
    const std::uint32_t group0 = c0 % kGroupSectors;  // 0: chunks start on hierarchy words
    for (std::uint32_t s = 0; s < R; ++s) {
        for (std::uint32_t i = S.first[s]; i < S.first[s + 1]; ++i) {
            const std::uint32_t e = S.by_first[i], sector = e / kSectorEntries + group0;
            cur[e / kWordBits] |= 1u << (e % kWordBits);
            unit[sector / kWordBits] |= std::uint32_t(active[sector]++ == 0) << (sector % kWordBits);
        }
        std::memcpy(bitmask + L.row_offset(axis, s) + std::size_t(c0) * kWordsPerSector, cur,
                    words * sizeof(std::uint32_t));
        if (L.hierarchy)
            std::memcpy(hierarchy + L.unit_row_offset(axis, s) + h0, unit, (h1 - h0) * sizeof(std::uint32_t));
        for (std::uint32_t i = S.last[s]; i < S.last[s + 1]; ++i) {
            const std::uint32_t e = S.by_last[i], sector = e / kSectorEntries + group0;
            cur[e / kWordBits] &= ~(1u << (e % kWordBits));
            unit[sector / kWordBits] &= ~(std::uint32_t(--active[sector] == 0) << (sector % kWordBits));
        }
    }
}

}  // namespace

void* allocate_large(std::size_t bytes)
{
    if (bytes == 0) return nullptr;
    return ::operator new(bytes, std::align_val_t(64));
}

void free_large(void* p, std::size_t) noexcept { ::operator delete(p, std::align_val_t(64)); }

std::string mib_string(double bytes)
{
    std::ostringstream s;
    s.precision(1);
    s << std::fixed << bytes / (1024.0 * 1024.0) << " MiB";
    return s.str();
}

GridLayout make_layout(std::size_t entries, std::uint32_t resolution, bool sorted,
                       bool hierarchy)
{
    if (resolution < 1 || resolution > kMaxResolution)
        throw Error("HBIG resolution " + std::to_string(resolution) + " is outside 1.." +
                    std::to_string(kMaxResolution));
    if (entries > (std::size_t(1) << 31))
        throw Error("HBIG cannot index " + std::to_string(entries) + " entries (at most 2^31)");
    GridLayout L;
    L.entries = std::uint32_t(entries);
    L.resolution = resolution;
    L.sectors = sectors_for(L.entries);
    L.sorted = sorted;
    L.hierarchy = hierarchy;
    L.units = hierarchy ? units_for(L.sectors) : 0;
    // Sizes are at most 3 * 2^16 * (2^24 + 2^17) * 16 bytes: no overflow in 64 bits.
    const double bytes = double(L.bytes());
    const double limit = physical_memory_bytes();
    if (bytes > limit)
        throw Error("HBIG of " + std::to_string(entries) + " entries at resolution " +
                    std::to_string(resolution) + " needs " + mib_string(bytes) + ", more than the " +
                    mib_string(limit) + " of memory this machine has");
    return L;
}

void validate_entries(std::span<const Box> entries)
{
    for (std::size_t i = 0; i < entries.size(); ++i)
        if (!valid(entries[i])) throw_invalid(entries[i], i);
}

Box resolve_bounds(std::span<const Box> entries, const std::optional<Box>& bounds,
                   std::uint32_t resolution)
{
    return finish_bounds(bounds, bounds ? Box{} : summarize(entries).boxes, entries.size(), resolution);
}

Vec3 inverse_extent(const Box& b, std::uint32_t resolution)
{
    const float r = float(resolution);
    return {r / (b.hi.x - b.lo.x), r / (b.hi.y - b.lo.y), r / (b.hi.z - b.lo.z)};
}

Vec3 morton_scale(const Box& c)
{
    Vec3 s;
    for (int a = 0; a < 3; ++a) {
        const float e = c.hi[a] - c.lo[a];
        s[a] = e > 0.0f ? kMortonCells / e : 0.0f;
    }
    return s;
}

Grid Grid::build(std::span<const Box> entries, const BuildOptions& options)
{
    Grid g;
    g.rebuild(entries, options);
    return g;
}

void Grid::reset(const GridLayout& layout, const Box& bounds)
{
    layout_ = layout;
    bounds_ = bounds;
    inv_ = inverse_extent(bounds, layout.resolution);
    order_.resize(layout.entries);
    bitmask_.resize(layout.bitmask_words());
    hierarchy_.resize(layout.hierarchy_words());
    timings_ = {};
}

void Grid::rebuild(std::span<const Box> entries, const BuildOptions& options)
{
    const Stopwatch total;
    const std::size_t n = entries.size();
    const GridLayout L =
        make_layout(n, options.resolution, resolve(options.sort, n), resolve(options.hierarchy, n));
    tbb::task_arena arena(options.threads == 0 ? tbb::task_arena::automatic : int(options.threads));
    BuildTimings t;
    arena.execute([&] {
        // Validation, the default bounds and the centroid box in one pass.
        const EntrySummary summary = summarize(entries);
        if (summary.first_invalid < n) throw_invalid(entries[summary.first_invalid], summary.first_invalid);
        const Box bounds = finish_bounds(options.bounds, summary.boxes, n, L.resolution);
        try {
            reset(L, bounds);
        } catch (const std::bad_alloc&) {
            throw Error("cannot allocate " + mib_string(double(L.bytes())) + " for the HBIG of " +
                        std::to_string(n) + " entries at resolution " + std::to_string(L.resolution));
        }
        PooledScratch pooled;
        BuildScratch& scratch = *pooled;

        Stopwatch phase;
        ranges_and_keys(entries, bounds_, inv_, L.resolution, L.sorted ? &summary.centroids : nullptr, scratch);
        t.ranges_ms = phase.ms();

        phase.restart();
        const SlabRange* ranges = scratch.ranges.data();
        if (L.sorted) {
            radix_sort_by_key(scratch.keys, scratch.values, scratch.keys2, scratch.values2);
            std::copy_n(scratch.values.data(), n, order_.data());
            // Ranges in sorted order, so the sweep reads them sequentially.
            scratch.sorted_ranges.resize(n);
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
                for (std::size_t k = r.begin(); k != r.end(); ++k) scratch.sorted_ranges[k] = ranges[order_[k]];
            });
            ranges = scratch.sorted_ranges.data();
        } else {
            std::iota(order_.begin(), order_.end(), 0u);
        }
        t.sort_ms = phase.ms();

        phase.restart();
        const std::uint32_t chunks = std::max(1u, (L.sectors + kChunkSectors - 1) / kChunkSectors);
        if (L.entries > 0)
            tbb::parallel_for(std::uint32_t(0), kAxes * chunks, [&](std::uint32_t task) {
                sweep_chunk(L, task / chunks, task % chunks, {ranges, n}, bitmask_.data(), hierarchy_.data(),
                            scratch.sweep.local());
            });
        t.bitmask_ms = phase.ms();
    });
    t.total_ms = total.ms();
    timings_ = t;
}

}  // namespace hbig
