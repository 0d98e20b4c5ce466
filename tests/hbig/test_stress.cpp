// Numerical stress (DESIGN.md §3, §9): scenes far from the origin, tiny and
// huge extents, zero-size and identical boxes, identical centroids, boxes far
// larger than the bounds, extreme finite values; NaN and Inf are refused.
#include "support/candidates_util.h"
#include "support/room_util.h"

#include "lookup/registry.h"

#include <gtest/gtest.h>

#include <limits>

namespace hbig::test {
namespace {

using namespace support;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

/// For every sort x hierarchy variant: candidates equal the predicate and
/// include every containing box; then every strategy agrees with brute
/// after the exact test.
void check_all(const std::vector<Box>& boxes, const std::vector<Vec3>& extra_points, const std::string& what,
               std::optional<Box> bounds = std::nullopt, std::uint32_t R = 512)
{
    BuildOptions base;
    base.resolution = R;
    base.bounds = bounds;
    const Box B = resolve_bounds(boxes, bounds, R);
    std::vector<Vec3> pts = probe_points(boxes, B, R, 1500, boxes.size() + 17);
    pts.insert(pts.end(), extra_points.begin(), extra_points.end());
    for (Toggle sort : {Toggle::On, Toggle::Off})
        for (Toggle hierarchy : {Toggle::On, Toggle::Off}) {
            BuildOptions o = base;
            o.sort = sort;
            o.hierarchy = hierarchy;
            const Grid g = Grid::build(boxes, o);
            for (const Vec3& p : pts) {
                const std::vector<std::uint32_t> got = grid_candidates(g, p);
                const std::vector<std::uint32_t> want = design_candidates(boxes, g.bounds(), R, p);
                ASSERT_EQ(want, got) << what << ": at " << str(p) << ": " << first_difference(want, got);
                const std::vector<std::uint32_t> inside = containing(boxes, p);
                if (g.bounds().contains(p)) {  // no false negatives inside the bounds
                    ASSERT_TRUE(std::includes(got.begin(), got.end(), inside.begin(), inside.end()))
                        << what << ": false negative at " << str(p) << ": " << first_difference(inside, got);
                }
            }
        }
    if (bounds) return;
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    lo.hbig = base;
    for (const char* name : {"hbig", "grid:16", "grid:32", "embree"}) {
        const std::unique_ptr<Lookup> lookup = make_lookup(name, boxes, lo);
        std::vector<std::uint32_t> got;
        for (const Vec3& p : pts) {
            got.clear();
            lookup->candidates(p, got);
            std::erase_if(got, [&](std::uint32_t e) { return !boxes[e].contains(p); });
            std::sort(got.begin(), got.end());
            const std::vector<std::uint32_t> want = containing(boxes, p);
            ASSERT_EQ(want, got) << what << ", " << name << ": at " << str(p) << ": " << first_difference(want, got);
        }
    }
}

/// Room lights of one size, about two per point.
std::vector<Box> room_lights(std::uint32_t n, float offset, float scale, std::uint64_t seed)
{
    return room_boxes(n, seed, {.per_point = 2.0, .jitter = 0.0f, .offset = offset, .scale = scale});
}

TEST(Stress, ScenesFarFromTheOrigin)
{
    for (float offset : {1e4f, 1e6f, 1e7f}) check_all(room_lights(3000, offset, 1, 1), {}, "offset " + std::to_string(offset));
}

TEST(Stress, NegativeOffsets)
{
    check_all(room_lights(2000, -1e6f, 1, 2), {}, "offset -1e6");
}

TEST(Stress, TinyAndHugeExtents)
{
    check_all(room_lights(3000, 0, 1e-6f, 3), {}, "extent 1e-6");
    check_all(room_lights(3000, 0, 1e6f, 4), {}, "extent 1e6");
    check_all(room_lights(1500, 1e4f, 1e-6f, 5), {}, "extent 1e-6 at 1e4");
}

TEST(Stress, ZeroSizeBoxes)
{
    std::vector<Box> boxes = room_lights(2000, 0, 1, 6);
    std::vector<Vec3> at;
    for (Box& b : boxes) {
        b.hi = b.lo;
        at.push_back(b.lo);
    }
    check_all(boxes, at, "zero-size boxes");
}

TEST(Stress, AllBoxesIdentical)
{
    const Box one{{1, 2, 3}, {4, 5, 6}};
    check_all(std::vector<Box>(1500, one), {one.lo, one.hi, {2.5f, 3.5f, 4.5f}}, "identical boxes");
    // Identical points: the bounds are degenerate on every axis and widened.
    const Box point{{7, -8, 9}, {7, -8, 9}};
    const std::vector<Box> points(1200, point);
    check_all(points, {point.lo}, "identical point boxes");
    const Grid g = Grid::build(points);
    EXPECT_EQ(grid_candidates(g, point.lo).size(), points.size());
}

TEST(Stress, AllCentroidsIdentical)
{
    // Same centre, different sizes: all Morton codes tie, so the stable sort keeps the input order.
    std::vector<Box> boxes;
    for (int i = 0; i < 2000; ++i) {
        const float h = 0.001f * float(1 + i);
        boxes.push_back({{5 - h, 5 - h, 5 - h}, {5 + h, 5 + h, 5 + h}});
    }
    const Grid g = Grid::build(boxes);
    ASSERT_TRUE(g.layout().sorted);
    for (std::uint32_t k = 0; k < boxes.size(); ++k) ASSERT_EQ(g.order()[k], k);
    check_all(boxes, {{5, 5, 5}}, "identical centroids");
}

TEST(Stress, BoxesFarLargerThanTheBounds)
{
    std::vector<Box> boxes = room_lights(1500, 0, 1, 7);
    for (std::size_t i = 0; i < boxes.size(); i += 3) boxes[i] = {{-1e30f, -1e30f, -1e30f}, {1e30f, 1e30f, 1e30f}};
    const Box bounds{{10, 4, 4}, {12, 6, 6}};
    check_all(boxes, {}, "huge boxes, explicit bounds", bounds);
    check_all(boxes, {}, "huge boxes, default bounds");
}

TEST(Stress, ExtremeFiniteValues)
{
    const float big = std::numeric_limits<float>::max();
    std::vector<Box> boxes = room_lights(1100, 0, 1, 8);
    boxes.push_back({{-big, -big, -big}, {big, big, big}});
    boxes.push_back({{big, big, big}, {big, big, big}});
    boxes.push_back({{-big, 0, 0}, {-big, 1, 1}});
    check_all(boxes, {{big, big, big}, {-big, 0.5f, 0.5f}, {1, 1, 1}}, "values near FLT_MAX");
}

TEST(Stress, NanAndInfAreRefusedNamingTheEntry)
{
    const float bad[] = {kNaN, kInf, -kInf};
    for (float v : bad)
        for (int a = 0; a < 6; ++a) {
            std::vector<Box> boxes = room_lights(50, 0, 1, 9);
            float* f = a < 3 ? &boxes[42].lo[a] : &boxes[42].hi[a - 3];
            *f = v;
            try {
                Grid::build(boxes);
                FAIL() << "accepted " << v;
            } catch (const Error& e) {
                EXPECT_NE(std::string(e.what()).find("entry 42"), std::string::npos) << e.what();
            }
            for (const char* name : {"grid:16", "embree", "brute"}) EXPECT_THROW(make_lookup(name, boxes), Error) << name;
        }
}

TEST(Stress, InvalidBoundsOptionsAndSizesAreRefused)
{
    const std::vector<Box> boxes = room_lights(10, 0, 1, 10);
    BuildOptions o;
    o.bounds = Box{{0, 0, 0}, {kNaN, 1, 1}};
    EXPECT_THROW(Grid::build(boxes, o), Error);
    o.bounds = Box{{0, 2, 0}, {1, 1, 1}};
    EXPECT_THROW(Grid::build(boxes, o), Error);
    std::vector<Box> inverted = boxes;
    std::swap(inverted[3].lo.y, inverted[3].hi.y);
    EXPECT_THROW(Grid::build(inverted), Error);
    BuildOptions r;
    r.resolution = 0;
    EXPECT_THROW(Grid::build(boxes, r), Error);
    r.resolution = kMaxResolution + 1;
    EXPECT_THROW(Grid::build(boxes, r), Error);
    // A grid no machine holds is refused with its size, before any allocation.
    try {
        make_layout(std::size_t(1) << 30, kMaxResolution, true, true);
        FAIL() << "accepted a grid of many TiB";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("MiB"), std::string::npos) << e.what();
    }
}

TEST(Stress, PointsWithNanOrInfHaveNoCandidates)
{
    const std::vector<Box> boxes{{{-1e30f, -1e30f, -1e30f}, {1e30f, 1e30f, 1e30f}}};
    const Grid g = Grid::build(boxes);
    for (Vec3 p : {Vec3{kNaN, 0, 0}, Vec3{0, kNaN, 0}, Vec3{0, 0, kNaN}, Vec3{kInf, 0, 0}, Vec3{0, -kInf, 0}})
        EXPECT_TRUE(grid_candidates(g, p).empty()) << str(p);
    EXPECT_EQ(grid_candidates(g, {0, 0, 0}).size(), 1u);
}

}  // namespace
}  // namespace hbig::test
