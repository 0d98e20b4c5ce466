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

TEST_P(Strategies, ABatchOfPointsGetsEachPointsOwnCandidatesInOrder)
{
    // Lookup::candidates over a span (the HBIG's three queries in flight):
    // point k's candidates, in the same order, as the one-point query gives
    // them, appended after what out held; points outside the bounds and
    // runs of empty points included.
    const std::size_t n = GetParam();
    const std::vector<Box> boxes = mixed_boxes(n, kScene, 91 + n);
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    const Box B = resolve_bounds(boxes, std::nullopt, kDefaultResolution);
    std::vector<Vec3> pts = probe_points(boxes, B, kDefaultResolution, point_budget(n), 17 + n);
    pts.insert(pts.begin() + std::ptrdiff_t(pts.size() / 2), 5, Vec3{1e30f, 1e30f, 1e30f});  // outside, five in a row
    pts.push_back(Vec3{-1e30f, 0, 0});
    for (const StrategyInfo& row : strategy_table())
        for (const std::uint32_t parameter : row.studied.empty() ? std::vector<std::uint32_t>{0} : row.studied) {
            const std::string spec = parameter ? std::string(row.name) + ":" + std::to_string(parameter) : std::string(row.name);
            const std::unique_ptr<Lookup> lookup = make_lookup(spec, boxes, lo);
            std::vector<std::uint32_t> out{7, 7}, one;  // what out held stays in front
            std::vector<std::size_t> ends{2};
            lookup->candidates(std::span<const Vec3>(pts), out, ends);
            ASSERT_EQ(ends.size(), pts.size() + 1) << spec;
            ASSERT_EQ(ends.back(), out.size()) << spec;
            EXPECT_EQ(out[0], 7u);
            EXPECT_EQ(out[1], 7u);
            for (std::size_t k = 0; k < pts.size(); ++k) {
                one.clear();
                lookup->candidates(pts[k], one);
                const std::vector<std::uint32_t> got(out.begin() + std::ptrdiff_t(ends[k]), out.begin() + std::ptrdiff_t(ends[k + 1]));
                ASSERT_EQ(got, one) << spec << " n=" << n << " point " << k << " at " << str(pts[k]);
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
