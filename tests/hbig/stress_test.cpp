// Numerical stress (DESIGN.md §3, §9): scenes far from the origin, tiny and
// huge extents, zero-size and identical boxes, identical centroids, boxes far
// larger than the bounds, extreme finite values (support/stress_util.h); NaN
// and Inf are refused.
#include "support/candidates_util.h"
#include "scenegen/room.h"
#include "support/stress_util.h"

#include <gtest/gtest.h>

#include <limits>

namespace hbig::test {
namespace {

using namespace support;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint32_t kResolution = 512;

/// For every sort x hierarchy variant: candidates equal the predicate and
/// include every containing box inside the bounds.
class StressScenes : public ::testing::TestWithParam<StressScene> {};

TEST_P(StressScenes, GridEqualsThePredicateWithNoFalseNegatives)
{
    const StressScene& scene = GetParam();
    const std::vector<Box>& boxes = scene.boxes;
    const std::vector<Vec3> pts = stress_points(scene, kResolution);
    for (Toggle sort : {Toggle::On, Toggle::Off})
        for (Toggle hierarchy : {Toggle::On, Toggle::Off}) {
            BuildOptions o;
            o.resolution = kResolution;
            o.bounds = scene.bounds;
            o.sort = sort;
            o.hierarchy = hierarchy;
            const Grid g = Grid::build(boxes, o);
            for (const Vec3& p : pts) {
                const std::vector<std::uint32_t> got = grid_candidates(g, p);
                const std::vector<std::uint32_t> want = design_candidates(boxes, g.bounds(), kResolution, p);
                ASSERT_EQ(want, got) << scene.name << ": at " << str(p) << ": " << first_difference(want, got);
                const std::vector<std::uint32_t> inside = containing(boxes, p);
                if (g.bounds().contains(p)) {  // no false negatives inside the bounds
                    ASSERT_TRUE(std::includes(got.begin(), got.end(), inside.begin(), inside.end()))
                        << scene.name << ": false negative at " << str(p) << ": " << first_difference(inside, got);
                }
            }
        }
}

INSTANTIATE_TEST_SUITE_P(Scenes, StressScenes, ::testing::ValuesIn(stress_scenes()),
                         [](const auto& info) { return info.param.name; });

TEST(Stress, IdenticalPointBoxesAreAllCandidatesOfThePoint)
{
    const StressScene scene = stress_scene("identical_point_boxes");
    const Grid g = Grid::build(scene.boxes);
    EXPECT_EQ(grid_candidates(g, scene.boxes[0].lo).size(), scene.boxes.size());
}

TEST(Stress, AllCentroidsIdenticalKeepTheInputOrder)
{
    // All Morton codes tie, so the stable sort keeps the input order.
    const StressScene scene = stress_scene("identical_centroids");
    const Grid g = Grid::build(scene.boxes);
    ASSERT_TRUE(g.layout().sorted);
    for (std::uint32_t k = 0; k < scene.boxes.size(); ++k) ASSERT_EQ(g.order()[k], k);
}

TEST(Stress, NanAndInfAreRefusedNamingTheEntry)
{
    for (const std::vector<Box>& boxes : invalid_entry_sets()) {
        try {
            Grid::build(boxes);
            FAIL() << "accepted entry " << kInvalidEntry << ": " << str(boxes[kInvalidEntry].lo) << " - "
                   << str(boxes[kInvalidEntry].hi);
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("entry " + std::to_string(kInvalidEntry)), std::string::npos)
                << e.what();
        }
    }
}

TEST(Stress, InvalidBoundsOptionsAndSizesAreRefused)
{
    const std::vector<Box> boxes = room_boxes(10, 10);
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
