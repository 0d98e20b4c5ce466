// embree-anyhit:K keeps at most K of the boxes that contain a point (a
// subset, never a false positive), counts the ones it dropped exactly, and
// equals brute wherever no more than K boxes overlap, faces and corners included.
#include "support/candidates_util.h"
#include "scenegen/room.h"

#include "lookup/registry.h"

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

using namespace support;

TEST(EmbreeAnyHit, KeepsAtMostKContainingBoxesAndCountsTheRest)
{
    // Stacks of many overlapping boxes: large cubes, so most points lie in several.
    const std::vector<Box> boxes = room_boxes(3000, 21, {.per_point = 15.0});
    const Box B = resolve_bounds(boxes, std::nullopt, 512);
    const std::vector<Vec3> pts = probe_points(boxes, B, 512, 3000, 22);
    for (std::uint32_t k : {1u, 2u, 4u, 8u}) {
        const std::unique_ptr<Lookup> anyhit = make_lookup("embree-anyhit:" + std::to_string(k), boxes);
        EXPECT_FALSE(anyhit->exact());
        std::size_t stacked = 0;
        for (const Vec3& p : pts) {
            std::vector<std::uint32_t> got;
            const std::uint32_t dropped = anyhit->candidates_counting_drops(p, got);
            std::sort(got.begin(), got.end());
            const std::vector<std::uint32_t> inside = containing(boxes, p);
            ASSERT_TRUE(std::includes(inside.begin(), inside.end(), got.begin(), got.end()))
                << "K=" << k << " at " << str(p) << ": not a subset: " << first_difference(inside, got);
            ASSERT_EQ(got.size(), std::min<std::size_t>(k, inside.size())) << "K=" << k << " at " << str(p);
            ASSERT_EQ(dropped, inside.size() - got.size()) << "K=" << k << " at " << str(p);
            stacked += inside.size() > k;
        }
        EXPECT_GT(stacked, 0u) << "the scene must have stacks deeper than K=" << k;
    }
}

TEST(EmbreeAnyHit, EqualsBruteWhenKIsLargeEnough)
{
    for (float offset : {0.0f, 1e4f, 1e6f}) {
        const Box scene{{offset, offset, offset}, {offset + 30, offset + 13, offset + 14}};
        const std::vector<Box> boxes = mixed_boxes(1500, scene, 23);
        const Box B = resolve_bounds(boxes, std::nullopt, 512);
        const std::unique_ptr<Lookup> anyhit = make_lookup("embree-anyhit:1024", boxes);
        for (const Vec3& p : probe_points(boxes, B, 512, 3000, 24)) {
            std::vector<std::uint32_t> got;
            ASSERT_EQ(anyhit->candidates_counting_drops(p, got), 0u) << str(p);
            std::sort(got.begin(), got.end());
            ASSERT_EQ(got, containing(boxes, p)) << "offset " << offset << " at " << str(p);
        }
    }
}

TEST(EmbreeAnyHit, OtherStrategiesDropNothing)
{
    const std::vector<Box> boxes = room_boxes(500, 25, {.per_point = 6.0});
    LookupOptions o;
    o.backend = Backend::Cpu;
    for (const std::string& name : studied_strategies(EntryUse::Decals, /*exact_only=*/true)) {
        const std::unique_ptr<Lookup> l = make_lookup(name, boxes, o);
        std::vector<std::uint32_t> out;
        EXPECT_EQ(l->candidates_counting_drops({15, 6, 7}, out), 0u) << name;
    }
}

TEST(EmbreeAnyHit, BadLimitsAreRefused)
{
    const std::vector<Box> boxes = room_boxes(5, 26);
    for (const char* bad : {"embree-anyhit:", "embree-anyhit:0", "embree-anyhit:1025", "embree-anyhit:4x", "embree-anyhit"})
        EXPECT_THROW(make_lookup(bad, boxes), Error) << bad;
}

}  // namespace
}  // namespace hbig::test
