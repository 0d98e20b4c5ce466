// The CPU mirror of the HBIG build (DESIGN.md §3): validation, bounds,
// Morton sort, slab ranges, then bitmask and hierarchy in one sweep.
#include <hbig/grid.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <sstream>
#include <sys/mman.h>
#include <unistd.h>

namespace hbig {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0)
{
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string mib(double bytes)
{
    std::ostringstream s;
    s.precision(1);
    s << std::fixed << bytes / (1024.0 * 1024.0) << " MiB";
    return s.str();
}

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

template <class F>
Box parallel_union(std::size_t n, F box_of)
{
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, 4096), empty_box(),
        [&](const tbb::blocked_range<std::size_t>& r, Box acc) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const Box b = box_of(i);
                acc = merge(acc, b);
            }
            return acc;
        },
        merge);
}

bool finite(const Box& b)
{
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(b.lo[a]) || !std::isfinite(b.hi[a])) return false;
    return true;
}

/// Slab range of one sorted entry on each axis; culled entries set no bits.
struct SlabRange {
    std::uint32_t lo[3], hi[3];
    bool culled;
};

/// Per-thread scratch of the sweep: start/stop events of one block of
/// 16 words (4 sectors) for every slab, and one hierarchy word per slab.
struct SweepScratch {
    std::vector<std::uint32_t> start, stop, unit_word;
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

/// Buffers a build needs besides the grid itself, kept across rebuilds so a
/// steady-state rebuild allocates (and page-faults) nothing.
struct BuildScratch {
    WordBuffer keys, values, keys2, values2;
    PodBuffer<SlabRange> ranges;
    tbb::enumerable_thread_specific<SweepScratch> sweep;
};

void Grid::ScratchFree::operator()(BuildScratch* s) const { delete s; }

namespace {

/// Fills order with the stable Morton order of the entries' centroids.
void morton_order(std::span<const Box> entries, std::uint32_t* order, BuildScratch& scratch)
{
    const std::size_t n = entries.size();
    const Box cbounds = parallel_union(n, [&](std::size_t i) {
        const Vec3 c = centroid(entries[i]);
        return Box{c, c};
    });
    const Vec3 scale = morton_scale(cbounds);
    WordBuffer& keys = scratch.keys;
    WordBuffer& values = scratch.values;
    keys.resize(n);
    values.resize(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t i = r.begin(); i != r.end(); ++i) {
                              const Vec3 c = centroid(entries[i]);
                              keys[i] = morton_code(morton_cell(c.x, cbounds.lo.x, scale.x),
                                                    morton_cell(c.y, cbounds.lo.y, scale.y),
                                                    morton_cell(c.z, cbounds.lo.z, scale.z));
                              values[i] = std::uint32_t(i);
                          }
                      });
    radix_sort_by_key(keys, values, scratch.keys2, scratch.values2);
    std::copy_n(values.data(), n, order);
}

constexpr unsigned kBlockSectors = 4;
constexpr unsigned kBlockWords = kBlockSectors * kWordsPerSector;  // one 64-byte cache line
constexpr unsigned kGroupSectors = kWordBits;  // sectors behind one hierarchy word

/// One sector's four words: OR in the entries that start at this slab,
/// store, note whether the sector is non-zero, drop the entries that end here.
struct SectorSweep {
#if defined(__SSE2__)
    __m128i cur = _mm_setzero_si128();
    bool step(const std::uint32_t* start, const std::uint32_t* stop, std::uint32_t* out)
    {
        const __m128i v = _mm_or_si128(cur, _mm_load_si128(reinterpret_cast<const __m128i*>(start)));
        _mm_store_si128(reinterpret_cast<__m128i*>(out), v);
        cur = _mm_andnot_si128(_mm_load_si128(reinterpret_cast<const __m128i*>(stop)), v);
        return _mm_movemask_epi8(_mm_cmpeq_epi32(v, _mm_setzero_si128())) != 0xFFFF;
    }
#else
    std::uint32_t cur[kWordsPerSector] = {};
    bool step(const std::uint32_t* start, const std::uint32_t* stop, std::uint32_t* out)
    {
        std::uint32_t any = 0;
        for (unsigned j = 0; j < kWordsPerSector; ++j) {
            const std::uint32_t v = cur[j] | start[j];
            out[j] = v;
            any |= v;
            cur[j] = v & ~stop[j];
        }
        return any != 0;
    }
#endif
};

/// Sweeps the slabs of one block of `sectors` (1..4) sectors; bits of
/// non-zero sectors go to unit_word[s] from bit `shift`.
template <unsigned kSectors>
void sweep_block(std::uint32_t R, std::size_t row, const std::uint32_t* start, const std::uint32_t* stop,
                 std::uint32_t* out, std::uint32_t* unit_word, unsigned shift, bool hierarchy)
{
    SectorSweep sweep[kSectors];
    for (std::uint32_t s = 0; s < R; ++s, out += row, start += kBlockWords, stop += kBlockWords) {
        std::uint32_t bits = 0;
        for (unsigned i = 0; i < kSectors; ++i)
            bits |= std::uint32_t(sweep[i].step(start + i * kWordsPerSector, stop + i * kWordsPerSector,
                                                 out + i * kWordsPerSector))
                    << i;
        if (hierarchy) unit_word[s] |= bits << shift;
    }
}

/// Writes every bitmask word of sectors [32g, 32g + 32) on one axis, and
/// hierarchy word g of every slab. A sweep over the slabs adds an entry's
/// bit at its first slab and drops it after its last, so each output word
/// is written exactly once, a cache line at a time.
void sweep_group(const GridLayout& L, unsigned axis, std::uint32_t group,
                 std::span<const SlabRange> ranges, std::uint32_t* bitmask,
                 std::uint32_t* hierarchy, SweepScratch& scratch)
{
    const std::uint32_t R = L.resolution;
    if (scratch.start.size() < std::size_t(R) * kBlockWords) {
        scratch.start.assign(std::size_t(R) * kBlockWords, 0);
        scratch.stop.assign(std::size_t(R) * kBlockWords, 0);
        scratch.unit_word.resize(R);
    }
    std::uint32_t* start = scratch.start.data();
    std::uint32_t* stop = scratch.stop.data();
    std::uint32_t* unit_word = scratch.unit_word.data();
    if (L.hierarchy) std::fill_n(unit_word, R, 0u);

    const std::uint32_t first = group * kGroupSectors;
    const std::uint32_t last = std::min(L.sectors, first + kGroupSectors);
    const std::size_t row = L.row_words();
    for (std::uint32_t block = first; block < last; block += kBlockSectors) {
        const std::size_t k0 = std::size_t(block) * kSectorEntries;
        const std::size_t k1 = std::min<std::size_t>(L.entries, k0 + kBlockSectors * kSectorEntries);
        const auto for_each_event = [&](auto&& fn) {
            for (std::size_t k = k0; k < k1; ++k) {
                const SlabRange& r = ranges[k];
                if (r.culled) continue;
                const std::size_t j = (k - k0) / kWordBits;
                fn(start[std::size_t(r.lo[axis]) * kBlockWords + j], stop[std::size_t(r.hi[axis]) * kBlockWords + j],
                   1u << (k % kWordBits));
            }
        };
        for_each_event([](std::uint32_t& st, std::uint32_t& sp, std::uint32_t bit) {
            st |= bit;
            sp |= bit;
        });
        std::uint32_t* out = bitmask + L.row_offset(axis, 0) + std::size_t(block) * kWordsPerSector;
        const unsigned shift = block % kGroupSectors;
        switch (std::min(kBlockSectors, L.sectors - block)) {
        case 4: sweep_block<4>(R, row, start, stop, out, unit_word, shift, L.hierarchy); break;
        case 3: sweep_block<3>(R, row, start, stop, out, unit_word, shift, L.hierarchy); break;
        case 2: sweep_block<2>(R, row, start, stop, out, unit_word, shift, L.hierarchy); break;
        default: sweep_block<1>(R, row, start, stop, out, unit_word, shift, L.hierarchy); break;
        }
        // Only the touched events need clearing for the next block.
        for_each_event([](std::uint32_t& st, std::uint32_t& sp, std::uint32_t) { st = sp = 0; });
    }
    if (L.hierarchy)
        for (std::uint32_t s = 0; s < R; ++s) hierarchy[L.unit_row_offset(axis, s) + group] = unit_word[s];
}

}  // namespace

namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
constexpr std::size_t kMapThreshold = std::size_t(256) << 10;

std::size_t mapped_size(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }
}

void* allocate_large(std::size_t bytes)
{
    if (bytes == 0) return nullptr;
    if (bytes < kMapThreshold) return ::operator new(bytes, std::align_val_t(64));
    bytes = mapped_size(bytes);
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p, bytes, MADV_HUGEPAGE);  // a hint: without THP the pages are just small
#endif
    return p;
}

void free_large(void* p, std::size_t bytes) noexcept
{
    if (!p) return;
    if (bytes < kMapThreshold)
        ::operator delete(p, std::align_val_t(64));
    else
        munmap(p, mapped_size(bytes));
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
                    std::to_string(resolution) + " needs " + mib(bytes) + ", more than the " +
                    mib(limit) + " of memory this machine has");
    return L;
}

void validate_entries(std::span<const Box> entries)
{
    for (std::size_t i = 0; i < entries.size(); ++i) {
        const Box& b = entries[i];
        if (!finite(b))
            throw Error("entry " + std::to_string(i) + " has a NaN or infinite coordinate");
        for (int a = 0; a < 3; ++a)
            if (b.lo[a] > b.hi[a])
                throw Error("entry " + std::to_string(i) + " has lo > hi on axis " +
                            std::string(1, "xyz"[a]));
    }
}

Box resolve_bounds(std::span<const Box> entries, const std::optional<Box>& bounds,
                   std::uint32_t resolution)
{
    Box b;
    if (bounds) {
        b = *bounds;
        if (!finite(b)) throw Error("grid bounds have a NaN or infinite coordinate");
        for (int a = 0; a < 3; ++a)
            if (b.lo[a] > b.hi[a]) throw Error("grid bounds have lo > hi on axis " + std::string(1, "xyz"[a]));
    } else if (entries.empty()) {
        b = {{0, 0, 0}, {1, 1, 1}};
    } else {
        b = parallel_union(entries.size(), [&](std::size_t i) { return entries[i]; });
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
    const auto t0 = Clock::now();
    validate_entries(entries);
    const std::size_t n = entries.size();
    const GridLayout L =
        make_layout(n, options.resolution, resolve(options.sort, n), resolve(options.hierarchy, n));
    tbb::task_arena arena(options.threads == 0 ? tbb::task_arena::automatic : int(options.threads));
    BuildTimings t;
    arena.execute([&] {
        const Box bounds = resolve_bounds(entries, options.bounds, L.resolution);
        try {
            reset(L, bounds);
        } catch (const std::bad_alloc&) {
            throw Error("cannot allocate " + mib(double(L.bytes())) + " for the HBIG of " +
                        std::to_string(n) + " entries at resolution " + std::to_string(L.resolution));
        }

        auto t1 = Clock::now();
        if (!scratch_) scratch_.reset(new BuildScratch);
        BuildScratch& scratch = *scratch_;
        if (L.sorted)
            morton_order(entries, order_.data(), scratch);
        else
            std::iota(order_.begin(), order_.end(), 0u);
        t.sort_ms = ms_since(t1);

        t1 = Clock::now();
        PodBuffer<SlabRange>& ranges = scratch.ranges;
        ranges.resize(n);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t k = r.begin(); k != r.end(); ++k) {
                                  const Box& b = entries[order_[k]];
                                  SlabRange& sr = ranges[k];
                                  sr.culled = !b.overlaps(bounds_);
                                  for (unsigned a = 0; a < kAxes; ++a) {
                                      sr.lo[a] = slab(a, b.lo[int(a)]);
                                      sr.hi[a] = slab(a, b.hi[int(a)]);
                                  }
                              }
                          });
        t.ranges_ms = ms_since(t1);

        t1 = Clock::now();
        // With a hierarchy, every hierarchy word gets a task: groups past the
        // last sector only write their (zero) hierarchy words.
        const std::uint32_t groups = L.hierarchy ? std::uint32_t(L.unit_row_words())
                                                 : (L.sectors + kGroupSectors - 1) / kGroupSectors;
        tbb::parallel_for(std::uint32_t(0), kAxes * groups, [&](std::uint32_t task) {
            sweep_group(L, task / groups, task % groups, {ranges.data(), ranges.size()}, bitmask_.data(),
                        hierarchy_.data(), scratch.sweep.local());
        });
        t.bitmask_ms = ms_since(t1);
    });
    t.total_ms = ms_since(t0);
    timings_ = t;
}

}  // namespace hbig
