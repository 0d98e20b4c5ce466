// Numerical stress for every exact lookup strategy (DESIGN.md §5, §9): on
// the stress scenes of support/stress_util.h, after the in-range test, each
// reports exactly the boxes that contain the point; entries with NaN or
// infinite coordinates are refused.
#include "support/candidates_util.h"
#include "support/stress_util.h"

#include "lookup/registry.h"

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

using namespace support;

constexpr std::uint32_t kResolution = 512;

/// The scenes with default bounds: with explicit bounds, a strategy need not
/// report boxes outside them.
std::vector<StressScene> default_bounds_scenes()
{
    std::vector<StressScene> scenes = stress_scenes();
    std::erase_if(scenes, [](const StressScene& s) { return s.bounds.has_value(); });
    return scenes;
}

class LookupStressScenes : public ::testing::TestWithParam<StressScene> {};

TEST_P(LookupStressScenes, EveryExactStrategyEqualsBruteAfterTheExactTest)
{
    const StressScene& scene = GetParam();
    const std::vector<Box>& boxes = scene.boxes;
    const std::vector<Vec3> pts = stress_points(scene, kResolution);
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    lo.hbig.resolution = kResolution;
    for (const std::string& name : studied_strategies(EntryUse::Lights, /*exact_only=*/true)) {
        const std::unique_ptr<Lookup> lookup = make_lookup(name, boxes, lo);
        std::vector<std::uint32_t> got;
        for (const Vec3& p : pts) {
            got.clear();
            lookup->candidates(p, got);
            std::erase_if(got, [&](std::uint32_t e) { return !boxes[e].contains(p); });
            std::sort(got.begin(), got.end());
            const std::vector<std::uint32_t> want = containing(boxes, p);
            ASSERT_EQ(want, got) << scene.name << ", " << name << ": at " << str(p) << ": "
                                 << first_difference(want, got);
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Scenes, LookupStressScenes, ::testing::ValuesIn(default_bounds_scenes()),
                         [](const auto& info) { return info.param.name; });

TEST(LookupStress, NanAndInfAreRefused)
{
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    for (const std::vector<Box>& boxes : invalid_entry_sets())
        for (const std::string& name : studied_strategies(EntryUse::Lights, /*exact_only=*/true))
            EXPECT_THROW(make_lookup(name, boxes, lo), Error) << name;
}

}  // namespace
}  // namespace hbig::test
