// Hand-worked layouts: the exact words, order and hierarchy bits of small
// grids (DESIGN.md §3), and the edge cases of the slab and Morton formulas.
#include "support/candidates_util.h"

#include <gtest/gtest.h>

#include <limits>

namespace hbig::test {
namespace {

using namespace support;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

/// Word w of sector 0 of (axis, slab) for a grid of one sector per slab.
std::uint32_t word(const Grid& g, unsigned axis, std::uint32_t slab, unsigned w = 0)
{
    return g.bitmask()[g.layout().row_offset(axis, slab) + w];
}

// Bounds [0,4]^3, R = 4, so slab = floor(x) clamped to 0..3.
//   e0 [0.5,0.5,0.5]-[0.9,0.5,3.0]   x 0..0, y 0..0, z 0..3
//   e1 [2,2,2]-[4,4,4]                x 2..3, y 2..3, z 2..3 (4 clamps to 3)
//   e2 [-10]^3-[-1]^3                 outside the bounds: culled
//   e3 [3.999,0,0]-[10,1,1]           x 3..3, y 0..1, z 0..1
std::vector<Box> small_entries()
{
    return {{{0.5f, 0.5f, 0.5f}, {0.9f, 0.5f, 3.0f}},
            {{2, 2, 2}, {4, 4, 4}},
            {{-10, -10, -10}, {-1, -1, -1}},
            {{3.999f, 0, 0}, {10, 1, 1}}};
}

BuildOptions small_options(Toggle sort, Toggle hierarchy)
{
    BuildOptions o;
    o.resolution = 4;
    o.bounds = Box{{0, 0, 0}, {4, 4, 4}};
    o.sort = sort;
    o.hierarchy = hierarchy;
    return o;
}

TEST(Layout, UnsortedWordsAreTheHandWorkedOnes)
{
    const Grid g = Grid::build(small_entries(), small_options(Toggle::Auto, Toggle::Auto));
    const GridLayout& L = g.layout();
    EXPECT_FALSE(L.sorted);
    EXPECT_FALSE(L.hierarchy);
    EXPECT_EQ(L.sectors, 1u);
    EXPECT_EQ(L.units, 0u);
    EXPECT_EQ(g.bitmask().size(), 3u * 4u * 4u);
    EXPECT_TRUE(g.hierarchy().empty());
    EXPECT_EQ(std::vector<std::uint32_t>(g.order().begin(), g.order().end()), (std::vector<std::uint32_t>{0, 1, 2, 3}));
    const std::uint32_t want[3][4] = {{0x1, 0x0, 0x2, 0xA}, {0x9, 0x8, 0x2, 0x2}, {0x9, 0x9, 0x3, 0x3}};
    for (unsigned a = 0; a < 3; ++a)
        for (std::uint32_t s = 0; s < 4; ++s) {
            EXPECT_EQ(word(g, a, s, 0), want[a][s]) << "axis " << a << " slab " << s;
            for (unsigned w = 1; w < 4; ++w) EXPECT_EQ(word(g, a, s, w), 0u) << "axis " << a << " slab " << s;
        }
    EXPECT_EQ(g.memory_bytes(), (48u + 4u) * 4u);
}

TEST(Layout, SortedOrderAndWordsAreTheHandWorkedOnes)
{
    // Centroids: e0 (0.7,0.5,1.75), e1 (3,3,3), e2 (-5.5,-5.5,-5.5), e3 (6.9995,0.5,0.5).
    // Morton cells: e2 (0,0,0), e0 (507,722,873), e3 (1023,722,722), e1 (696,1023,1023):
    // e0's top triple is 110, e1's and e3's 111; next triple e3 001 < e1 110.
    const Grid g = Grid::build(small_entries(), small_options(Toggle::On, Toggle::On));
    const GridLayout& L = g.layout();
    ASSERT_TRUE(L.sorted);
    ASSERT_TRUE(L.hierarchy);
    EXPECT_EQ(L.units, 1u);
    EXPECT_EQ(std::vector<std::uint32_t>(g.order().begin(), g.order().end()), (std::vector<std::uint32_t>{2, 0, 3, 1}));
    // Sorted bits: e2 -> bit 0 (culled, never set), e0 -> 0x2, e3 -> 0x4, e1 -> 0x8.
    const std::uint32_t want[3][4] = {{0x2, 0x0, 0x8, 0xC}, {0x6, 0x4, 0x8, 0x8}, {0x6, 0x6, 0xA, 0xA}};
    for (unsigned a = 0; a < 3; ++a)
        for (std::uint32_t s = 0; s < 4; ++s) {
            EXPECT_EQ(word(g, a, s, 0), want[a][s]) << "axis " << a << " slab " << s;
            // Hierarchy: bit 0 of word 0 iff sector 0 of this slab is non-zero.
            const std::size_t h = L.unit_row_offset(a, s);
            EXPECT_EQ(g.hierarchy()[h], want[a][s] != 0 ? 1u : 0u) << "axis " << a << " slab " << s;
            for (unsigned w = 1; w < 4; ++w) EXPECT_EQ(g.hierarchy()[h + w], 0u);
        }
    // The query reports original indices.
    EXPECT_EQ(grid_candidates(g, {3.5f, 3.5f, 3.5f}), (std::vector<std::uint32_t>{1}));
    EXPECT_EQ(grid_candidates(g, {3.5f, 0.5f, 0.5f}), (std::vector<std::uint32_t>{3}));
    EXPECT_EQ(grid_candidates(g, {0.5f, 0.5f, 2.5f}), (std::vector<std::uint32_t>{0}));
    EXPECT_TRUE(grid_candidates(g, {1.5f, 0.5f, 0.5f}).empty());
    EXPECT_TRUE(grid_candidates(g, {4.0001f, 0.5f, 0.5f}).empty());  // outside the bounds
}

TEST(Layout, EntryBitPositionsFollowSectorWordBit)
{
    // Entry k is bit k % 32 of word (k / 32) % 4 of sector k / 128; every
    // other entry lies outside the bounds. 16,640 entries: W = 130, two units.
    const std::uint32_t n = 16640, probe[] = {0, 31, 32, 127, 128, 200, 16511, 16512, 16639};
    for (std::uint32_t k : probe) {
        std::vector<Box> boxes(n, Box{{5, 5, 5}, {6, 6, 6}});
        boxes[k] = Box{{0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f}};
        BuildOptions o;
        o.resolution = 2;
        o.bounds = Box{{0, 0, 0}, {2, 2, 2}};
        o.sort = Toggle::Off;
        o.hierarchy = Toggle::On;
        const Grid g = Grid::build(boxes, o);
        const GridLayout& L = g.layout();
        ASSERT_EQ(L.sectors, 130u);
        ASSERT_EQ(L.units, 2u);
        for (unsigned a = 0; a < 3; ++a) {
            const std::uint32_t* row = g.bitmask().data() + L.row_offset(a, 0);
            for (std::size_t w = 0; w < L.row_words(); ++w)
                ASSERT_EQ(row[w], w == k / 32 ? 1u << (k % 32) : 0u) << "k " << k << " axis " << a << " word " << w;
            const std::uint32_t* other = g.bitmask().data() + L.row_offset(a, 1);
            for (std::size_t w = 0; w < L.row_words(); ++w) ASSERT_EQ(other[w], 0u);
            const std::uint32_t sector = k / 128;
            const std::uint32_t* units = g.hierarchy().data() + L.unit_row_offset(a, 0);
            for (std::size_t w = 0; w < L.unit_row_words(); ++w)
                ASSERT_EQ(units[w], w == sector / 32 ? 1u << (sector % 32) : 0u) << "k " << k << " word " << w;
        }
        EXPECT_EQ(grid_candidates(g, {0.5f, 0.5f, 0.5f}), (std::vector<std::uint32_t>{k}));
    }
}

TEST(Layout, SizesFollowTheFormula)
{
    for (std::size_t n : {0u, 1u, 128u, 129u, 16384u, 16385u}) {
        const GridLayout L = make_layout(n, 511, true, true);
        const std::size_t W = (n + 127) / 128, H = (W + 127) / 128;
        EXPECT_EQ(L.sectors, W);
        EXPECT_EQ(L.units, H);
        EXPECT_EQ(L.bytes(), 3 * 511 * (W + H) * 16 + 4 * n) << n;
    }
}

TEST(Layout, SlabFormulaEdgeCases)
{
    // lo = 0, R = 4, inv = 1.
    EXPECT_EQ(slab_of(0.0f, 0.0f, 1.0f, 4), 0u);
    EXPECT_EQ(slab_of(0.999999f, 0.0f, 1.0f, 4), 0u);
    EXPECT_EQ(slab_of(1.0f, 0.0f, 1.0f, 4), 1u);  // a slab boundary belongs to the upper slab
    EXPECT_EQ(slab_of(4.0f, 0.0f, 1.0f, 4), 3u);  // the upper face clamps into the last slab
    EXPECT_EQ(slab_of(-0.5f, 0.0f, 1.0f, 4), 0u);
    EXPECT_EQ(slab_of(1e30f, 0.0f, 1.0f, 4), 3u);
    EXPECT_EQ(slab_of(-1e30f, 0.0f, 1.0f, 4), 0u);
    EXPECT_EQ(slab_of(kInf, 0.0f, 1.0f, 4), 3u);
    EXPECT_EQ(slab_of(-kInf, 0.0f, 1.0f, 4), 0u);
    EXPECT_EQ(slab_of(kNaN, 0.0f, 1.0f, 4), 0u);
    EXPECT_EQ(slab_of(65535.5f, 0.0f, 1.0f, 65536), 65535u);
    EXPECT_EQ(slab_of(0.5f, 0.0f, 1.0f, 1), 0u);
    // The layout.h form equals the DESIGN form over a sweep of awkward values.
    const float xs[] = {-2.5f, -0.0f, 0.0f, 1e-40f, 0.49999997f, 0.5f, 1.0f, 2.9999998f, 3.0f, 3.5f, 4.0f, 7.0f, kInf, -kInf, kNaN};
    for (float x : xs)
        for (std::uint32_t R : {1u, 2u, 3u, 511u, 65536u})
            EXPECT_EQ(slab_of(x, 0.25f, float(R) / 3.5f, R), design_slab(x, 0.25f, float(R) / 3.5f, R)) << x << " R " << R;
}

TEST(Layout, MortonCodeInterleavesXLowest)
{
    EXPECT_EQ(morton_code(1, 0, 0), 1u);
    EXPECT_EQ(morton_code(0, 1, 0), 2u);
    EXPECT_EQ(morton_code(0, 0, 1), 4u);
    EXPECT_EQ(morton_code(2, 0, 0), 8u);
    EXPECT_EQ(morton_code(1023, 1023, 1023), 0x3FFFFFFFu);
    EXPECT_EQ(morton_spread(0x3FF), 0x09249249u);
    EXPECT_EQ(morton_cell(5.0f, 0.0f, 1024.0f / 5.0f), 1023u);  // the top clamps to 1023
    EXPECT_EQ(morton_cell(kNaN, 0.0f, 0.0f), 0u);
    const Vec3 s = morton_scale(Box{{0, 1, 2}, {4, 1, 3}});
    EXPECT_EQ(s.x, 256.0f);
    EXPECT_EQ(s.y, 0.0f);  // degenerate axis: q = 0
    EXPECT_EQ(s.z, 1024.0f);
}

TEST(Layout, DegenerateBoundsAreWidened)
{
    const std::vector<Box> one{{{1, 2, 3}, {1, 2, 3}}};
    const Box b = resolve_bounds(one, std::nullopt, 512);
    for (int a = 0; a < 3; ++a) {
        EXPECT_LT(b.lo[a], one[0].lo[a]);
        EXPECT_GT(b.hi[a], one[0].hi[a]);
        EXPECT_TRUE(std::isfinite(512.0f / (b.hi[a] - b.lo[a])));
    }
    const Grid g = Grid::build(one);
    EXPECT_EQ(grid_candidates(g, {1, 2, 3}), (std::vector<std::uint32_t>{0}));
    const Box empty = resolve_bounds({}, std::nullopt, 512);
    EXPECT_EQ(empty.lo.x, 0.0f);
    EXPECT_EQ(empty.hi.x, 1.0f);
}

}  // namespace
}  // namespace hbig::test
