// Lookup::rebuild and EntrySet::rebuild: a structure rebuilt frame after
// frame into its own memory answers every point exactly as a fresh build
// over the same boxes does (the same candidates in the same order), through
// counts that grow, shrink and reach zero; with the counts unchanged it
// keeps its arrays.
#include "support/candidates_util.h"

#include "lookup/entry_set.h"
#include "lookup/registry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

namespace hbig::test {
namespace {

using namespace support;

const Box kScene{{-4.0f, 0.0f, -3.0f}, {5.0f, 2.5f, 6.0f}};

/// Frame f's boxes: another seed each frame, the counts of a sequence whose
/// entries come and go.
std::vector<Box> frame_boxes(int f)
{
    static const std::size_t counts[] = {2000, 1900, 700, 0, 2500, 2400};
    return mixed_boxes(counts[f], kScene, 1000 + std::uint64_t(f));
}

constexpr int kFrames = 6;

std::vector<std::uint32_t> answers(const Lookup& l, const std::vector<Vec3>& points, std::vector<std::size_t>& ends)
{
    std::vector<std::uint32_t> out;
    ends.clear();
    for (const Vec3& p : points) {
        l.candidates(p, out);
        ends.push_back(out.size());
    }
    return out;
}

TEST(LookupRebuild, EveryStrategyRebuiltInPlaceAnswersAsAFreshBuild)
{
    const std::vector<Vec3> points = probe_points(mixed_boxes(2000, kScene, 1000), kScene, 512, 3000, 77);
    std::vector<std::string> names = studied_strategies(EntryUse::Lights);
    for (const std::string& d : studied_strategies(EntryUse::Decals))
        if (std::find(names.begin(), names.end(), d) == names.end()) names.push_back(d);
    for (const std::string& name : names) {
        LookupOptions options;
        options.backend = Backend::Cpu;
        options.hbig.threads = 2;
        std::unique_ptr<Lookup> kept = make_lookup(name, frame_boxes(0), options);
        bool in_place = true;
        for (int f = 1; f < kFrames; ++f) {
            const std::vector<Box> boxes = frame_boxes(f);
            const bool rebuilt = kept->rebuild(boxes, options);
            if (!rebuilt) {
                in_place = false;
                kept = make_lookup(name, boxes, options);
            }
            const std::unique_ptr<Lookup> fresh = make_lookup(name, boxes, options);
            std::vector<std::size_t> want_ends, got_ends;
            const std::vector<std::uint32_t> want = answers(*fresh, points, want_ends);
            const std::vector<std::uint32_t> got = answers(*kept, points, got_ends);
            ASSERT_EQ(got_ends, want_ends) << name << ", frame " << f;
            ASSERT_EQ(got, want) << name << ", frame " << f;
            EXPECT_EQ(kept->stats().memory_bytes, fresh->stats().memory_bytes) << name << ", frame " << f;
        }
        // Every strategy of the project rebuilds in place but the lossy
        // embree-anyhit:K, which is made anew.
        EXPECT_EQ(in_place, name.rfind("embree-anyhit", 0) != 0) << name;
    }
}

TEST(LookupRebuild, EntrySetRebuiltIntoItsMemoryEqualsAFreshOneAndKeepsItsArrays)
{
    // Items partly outside the geometry (culled, or cut), in a shuffled order.
    const EntryBounds where{{{-3.0f, 0.0f, -2.0f}, {4.0f, 2.0f, 5.0f}}, true};
    const std::vector<Vec3> points = probe_points(mixed_boxes(2000, kScene, 1000), kScene, 512, 2000, 78);
    for (const char* name : {"hbig", "grid:32", "embree", "brute"}) {
        LookupOptions options;
        options.backend = Backend::Cpu;
        options.hbig.threads = 2;
        EntrySet set;
        const Box* first_box = nullptr;
        std::size_t most = 0;  // the most entries so far
        int kept_arrays = 0;
        for (int f = 0; f < kFrames; ++f) {
            const std::vector<Box> boxes = frame_boxes(f);
            std::vector<std::uint32_t> order;
            for (std::uint32_t i = 0; i < boxes.size(); ++i)
                if (i % 7 != 3) order.push_back(std::uint32_t((std::uint64_t(i) * 7919u) % boxes.size()));
            std::sort(order.begin(), order.end());
            order.erase(std::unique(order.begin(), order.end()), order.end());
            std::reverse(order.begin(), order.end());
            set.rebuild(boxes, order, where, name, options);
            const EntrySet fresh(boxes, order, where, name, options);
            ASSERT_EQ(set.size(), fresh.size()) << name << ", frame " << f;
            ASSERT_EQ(set.culled(), fresh.culled()) << name << ", frame " << f;
            ASSERT_EQ(set.identity(), fresh.identity()) << name << ", frame " << f;
            ASSERT_EQ(set.lookup() == nullptr, fresh.lookup() == nullptr) << name << ", frame " << f;
            for (std::uint32_t e = 0; e < set.size(); ++e) {
                ASSERT_EQ(set.item(e), fresh.item(e)) << name << ", frame " << f << ", entry " << e;
                ASSERT_EQ(std::memcmp(&set.box(e), &fresh.box(e), sizeof(Box)), 0) << name << ", frame " << f << ", entry " << e;
            }
            std::vector<std::uint32_t> got, want;
            for (const Vec3& p : points) {
                set.candidates(p, got);
                fresh.candidates(p, want);
                ASSERT_EQ(got, want) << name << ", frame " << f << " at " << str(p);
            }
            // No more entries than an earlier frame had: the arrays stay
            // where they were; and after the first frame the lookup is rebuilt.
            if (f > 0 && set.size() > 0 && set.size() <= most) {
                EXPECT_EQ(&set.box(0), first_box) << name << ", frame " << f;
                ++kept_arrays;
            }
            if (set.size() > most) {
                most = set.size();
                first_box = &set.box(0);
            }
            if (f > 0 && set.size() > 0) {
                EXPECT_TRUE(set.rebuilt_in_place()) << name << ", frame " << f;
            }
        }
        EXPECT_GE(kept_arrays, 2) << name << ": the sequence must have frames with no more entries than before";
    }
}

TEST(LookupRebuild, CandidateCachesDoNotServeARebuiltSetTheCellsOfItsLastFrame)
{
    const EntryBounds where{kScene, true};
    LookupOptions options;
    options.backend = Backend::Cpu;
    const std::vector<Box> a = mixed_boxes(500, kScene, 5), b = mixed_boxes(500, kScene, 6);
    std::vector<std::uint32_t> order(500);
    for (std::uint32_t i = 0; i < 500; ++i) order[i] = i;
    EntrySet set(a, order, where, "hbig", options);
    CandidateCache cache;
    const Vec3 p{0.5f, 1.0f, 1.5f};
    const std::vector<std::uint32_t> before = set.candidates(p, cache);
    set.rebuild(b, order, where, "hbig", options);
    const EntrySet fresh(b, order, where, "hbig", options);
    std::vector<std::uint32_t> want;
    fresh.candidates(p, want);
    EXPECT_EQ(set.candidates(p, cache), want);
    EXPECT_NE(before, want) << "the two frames must differ at the point";
}

}  // namespace
}  // namespace hbig::test
