// The HBIG's candidates equal, set for set, the DESIGN.md §3 predicate
// (written independently in support/candidates_util.h) and contain every box
// that contains the point.
#include "support/candidates_util.h"
#include "scenegen/room.h"

#include <gtest/gtest.h>

#include <set>
#include <tuple>

namespace hbig::test {
namespace {

using namespace support;

/// Checks every probe point of a built grid against the predicate; reports the first mismatch.
void expect_matches_predicate(const Grid& g, const std::vector<Box>& boxes, const std::vector<Vec3>& pts,
                              const std::string& what)
{
    const std::uint32_t R = g.layout().resolution;
    for (const Vec3& p : pts) {
        const std::vector<std::uint32_t> got = grid_candidates(g, p);
        ASSERT_TRUE(std::adjacent_find(got.begin(), got.end()) == got.end())
            << what << ": duplicate candidate at " << str(p);
        const std::vector<std::uint32_t> want = design_candidates(boxes, g.bounds(), R, p);
        ASSERT_EQ(want, got) << what << ": first mismatch at " << str(p) << ": " << first_difference(want, got);
        const std::vector<std::uint32_t> inside = containing(boxes, p);
        ASSERT_TRUE(std::includes(got.begin(), got.end(), inside.begin(), inside.end()))
            << what << ": false negative at " << str(p) << ": " << first_difference(inside, got);
    }
}

/// The batched query over pts gives every point its one-point candidates,
/// in the same order, and visits the points in ascending order.
void expect_batch_matches_single(const Grid& g, const std::vector<Vec3>& pts, const std::string& what)
{
    std::vector<std::vector<std::uint32_t>> batch(pts.size());
    std::size_t last = 0;
    g.for_each_candidate(std::span<const Vec3>(pts), [&](std::size_t k, std::uint32_t e) {
        ASSERT_GE(k, last) << what;
        last = k;
        batch[k].push_back(e);
    });
    for (std::size_t k = 0; k < pts.size(); ++k) {
        std::vector<std::uint32_t> one;
        g.for_each_candidate(pts[k], [&](std::uint32_t e) { one.push_back(e); });
        ASSERT_EQ(one, batch[k]) << what << ": batched query differs at point " << k << " " << str(pts[k]);
    }
}

class Candidates : public ::testing::TestWithParam<std::tuple<std::size_t, std::uint32_t>> {};

TEST_P(Candidates, EqualPredicateForEverySortAndHierarchyVariant)
{
    const auto [n, R] = GetParam();
    const std::vector<Box> boxes = mixed_boxes(n, kScene, 1000 + n);
    const Toggle toggles[] = {Toggle::On, Toggle::Off};
    for (Toggle sort : toggles)
        for (Toggle hierarchy : toggles) {
            BuildOptions o;
            o.resolution = R;
            o.sort = sort;
            o.hierarchy = hierarchy;
            const Grid g = Grid::build(boxes, o);
            ASSERT_EQ(g.layout().sorted, sort == Toggle::On);
            ASSERT_EQ(g.layout().hierarchy, hierarchy == Toggle::On);
            ASSERT_EQ(g.memory_bytes(), (g.bitmask().size() + g.hierarchy().size() + n) * 4);
            const std::string what = "n=" + std::to_string(n) + " R=" + std::to_string(R) +
                                     (sort == Toggle::On ? " sorted" : " unsorted") +
                                     (hierarchy == Toggle::On ? " hierarchy" : " flat");
            const std::vector<Vec3> pts = probe_points(boxes, g.bounds(), R, point_budget(n), 7 * n + R);
            expect_matches_predicate(g, boxes, pts, what);
            expect_batch_matches_single(g, pts, what);
        }
}

INSTANTIATE_TEST_SUITE_P(Sizes, Candidates,
                         ::testing::Combine(::testing::Values(0, 1, 127, 128, 129, 1023, 1024, 1025, 65536),
                                            ::testing::Values(1u, 2u, 511u, 512u, 65536u)),
                         [](const auto& info) {
                             return "n" + std::to_string(std::get<0>(info.param)) + "_R" +
                                    std::to_string(std::get<1>(info.param));
                         });

TEST(CandidatesAuto, SortAndHierarchySwitchOnAtTheThreshold)
{
    for (std::size_t n : {1023u, 1024u}) {
        const Grid g = Grid::build(mixed_boxes(n, kScene, 5));
        EXPECT_EQ(g.layout().sorted, n >= kAutoThreshold) << n;
        EXPECT_EQ(g.layout().hierarchy, n >= kAutoThreshold) << n;
        EXPECT_EQ(g.layout().units, n >= kAutoThreshold ? 1u : 0u) << n;
    }
}

TEST(CandidatesAuto, LightLikeBoxesMatchPredicate)
{
    // Many small boxes (the renderer's case) with sorting and the hierarchy on.
    const std::vector<Box> boxes = room_boxes(20000, 3, {.per_point = 10.0});
    const Grid g = Grid::build(boxes);
    ASSERT_TRUE(g.layout().sorted && g.layout().hierarchy);
    expect_matches_predicate(g, boxes, probe_points(boxes, g.bounds(), 512, 2000, 4), "light-like n=20000");
}

TEST(CandidatesAuto, DefaultBoundsAreTheUnionOfTheBoxes)
{
    const std::vector<Box> boxes = mixed_boxes(500, kScene, 9);
    Box u = boxes[0];
    for (const Box& b : boxes)
        for (int a = 0; a < 3; ++a) {
            u.lo[a] = std::min(u.lo[a], b.lo[a]);
            u.hi[a] = std::max(u.hi[a], b.hi[a]);
        }
    const Grid g = Grid::build(boxes);
    for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(g.bounds().lo[a], u.lo[a]);
        EXPECT_EQ(g.bounds().hi[a], u.hi[a]);
        EXPECT_EQ(g.inv()[a], float(kDefaultResolution) / (u.hi[a] - u.lo[a]));
    }
}

TEST(CandidatesAuto, RebuildWithOtherSizesGivesTheSameWordsAsAFreshBuild)
{
    // Storage is reused across rebuilds: no stale words may survive.
    Grid g;
    const std::pair<std::size_t, std::uint32_t> sizes[] = {{5000, 512}, {300, 17}, {70000, 256}, {0, 4}, {1500, 1000}};
    for (const auto& [n, R] : sizes) {
        const std::vector<Box> boxes = mixed_boxes(n, kScene, n);
        BuildOptions o;
        o.resolution = R;
        g.rebuild(boxes, o);
        const Grid fresh = Grid::build(boxes, o);
        ASSERT_TRUE(std::equal(g.order().begin(), g.order().end(), fresh.order().begin(), fresh.order().end())) << n;
        ASSERT_TRUE(std::equal(g.bitmask().begin(), g.bitmask().end(), fresh.bitmask().begin(), fresh.bitmask().end()))
            << n;
        ASSERT_TRUE(std::equal(g.hierarchy().begin(), g.hierarchy().end(), fresh.hierarchy().begin(),
                               fresh.hierarchy().end()))
            << n;
    }
}

TEST(CandidatesAuto, ThreadCountDoesNotChangeTheWords)
{
    const std::vector<Box> boxes = mixed_boxes(9000, kScene, 11);
    BuildOptions one, two;
    one.threads = 1;
    two.threads = 2;
    const Grid a = Grid::build(boxes, one), b = Grid::build(boxes, two);
    EXPECT_TRUE(std::equal(a.bitmask().begin(), a.bitmask().end(), b.bitmask().begin(), b.bitmask().end()));
    EXPECT_TRUE(std::equal(a.hierarchy().begin(), a.hierarchy().end(), b.hierarchy().begin(), b.hierarchy().end()));
    EXPECT_TRUE(std::equal(a.order().begin(), a.order().end(), b.order().begin(), b.order().end()));
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

TEST(CandidatesBatch, PointsWithMoreSectorsThanTheQueueHoldsOutsidePointsAndNanAreAnsweredAsOneByOne)
{
    // 20,000 small boxes plus every 50th box spanning the whole scene: each
    // point's hierarchy lets through every sector (157 > the 48 a pending
    // query holds), so the batch falls back to the one-point query there;
    // points outside the bounds and NaN sit between them in the span.
    std::vector<Box> boxes = mixed_boxes(20000, kScene, 99);
    for (std::size_t i = 0; i < boxes.size(); i += 50) boxes[i] = kScene;
    for (Toggle hierarchy : {Toggle::On, Toggle::Off}) {
        BuildOptions o;
        o.resolution = 64;
        o.hierarchy = hierarchy;
        o.sort = Toggle::Off;  // sorted, the scene-wide boxes would share a few sectors
        const Grid g = Grid::build(boxes, o);
        std::vector<Vec3> pts = probe_points(boxes, g.bounds(), 64, 3000, 5);
        std::set<std::uint32_t> sectors;
        g.for_each_candidate(pts[1], [&](std::uint32_t e) { sectors.insert(e / 128); });
        ASSERT_GT(sectors.size(), 48u);  // more than a pending query holds
        for (std::size_t k = 0; k < pts.size(); k += 7) pts[k] = Vec3{-100.0f, 1.0f, 3.0f};
        for (std::size_t k = 3; k < pts.size(); k += 11) pts[k] = Vec3{NAN, 1.0f, 3.0f};
        expect_batch_matches_single(g, pts, hierarchy == Toggle::On ? "overflow, hierarchy" : "overflow, flat");
        // Short spans: none, one, two (the pipeline's start and end).
        for (std::size_t n : {0u, 1u, 2u, 3u})
            expect_batch_matches_single(g, std::vector<Vec3>(pts.begin() + 1, pts.begin() + 1 + long(n)), "short span");
    }
    // An empty grid has no candidates anywhere.
    const Grid empty = Grid::build({}, {});
    std::size_t calls = 0;
    const std::vector<Vec3> pts{{1, 2, 3}, {4, 5, 6}};
    empty.for_each_candidate(std::span<const Vec3>(pts), [&](std::size_t, std::uint32_t) { ++calls; });
    EXPECT_EQ(calls, 0u);
}

}  // namespace
}  // namespace hbig::test
