// Every exact lookup strategy (DESIGN.md §5) reports every box that contains
// the point, no duplicates, and after the in-range test exactly brute's
// boxes; bad strategy names and parameters are refused.
#include "support/candidates_util.h"

#include "lookup/registry.h"

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

using namespace support;

/// Every exact strategy of the registry, after keeping only containing boxes,
/// equals brute; those whose candidates are exact (embree, brute) need no
/// filtering.
class Strategies : public ::testing::TestWithParam<std::size_t> {};

TEST_P(Strategies, AllAgreeExactlyAfterTheExactTest)
{
    const std::size_t n = GetParam();
    const std::vector<Box> boxes = mixed_boxes(n, kScene, 77 + n);
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    const std::unique_ptr<Lookup> brute = make_lookup("brute", boxes, lo);
    const Box B = resolve_bounds(boxes, std::nullopt, kDefaultResolution);
    const std::vector<Vec3> pts = probe_points(boxes, B, kDefaultResolution, point_budget(n), 13 + n);
    for (const std::string& name : studied_strategies(EntryUse::Lights, /*exact_only=*/true)) {
        const std::unique_ptr<Lookup> lookup = make_lookup(name, boxes, lo);
        std::vector<std::uint32_t> got, want;
        for (const Vec3& p : pts) {
            got.clear();
            want.clear();
            lookup->candidates(p, got);
            brute->candidates(p, want);
            std::sort(got.begin(), got.end());
            ASSERT_TRUE(std::adjacent_find(got.begin(), got.end()) == got.end()) << name << ": duplicate at " << str(p);
            ASSERT_TRUE(std::includes(got.begin(), got.end(), want.begin(), want.end()))
                << name << " n=" << n << ": false negative at " << str(p) << ": " << first_difference(want, got);
            if (!lookup->exact()) std::erase_if(got, [&](std::uint32_t e) { return !boxes[e].contains(p); });
            ASSERT_EQ(want, got) << name << " n=" << n << " at " << str(p) << ": " << first_difference(want, got);
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Sizes, Strategies, ::testing::Values(0, 1, 127, 128, 129, 1023, 1024, 1025, 65536),
                         [](const auto& info) { return "n" + std::to_string(info.param); });

TEST(Strategies, UnknownNamesAndBadParametersAreRefused)
{
    const std::vector<Box> boxes = mixed_boxes(10, kScene, 1);
    for (const char* bad : {"nope", "grid:", "grid:0", "grid:x", "grid:513", "grid:16x", "HBIG"})
        EXPECT_THROW(make_lookup(bad, boxes), Error) << bad;
}

}  // namespace
}  // namespace hbig::test
