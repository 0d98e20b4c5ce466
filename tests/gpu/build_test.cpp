// The GPU builder against the CPU mirror, word for word (DESIGN.md §3, §4):
// sizes, resolutions, sort x hierarchy variants, numerical stress, repeated
// builds on one context, both bitmask kernels, the staging path, limits.
#include "gpu_fixture.h"

#include "vk.h"  // white box: the context's device, for the validation check

#include <cmath>
#include <limits>
#include <random>

namespace hbig::test {
namespace {

BuildOptions options(std::uint32_t resolution, Toggle sort = Toggle::Auto, Toggle hierarchy = Toggle::Auto)
{
    BuildOptions o;
    o.resolution = resolution;
    o.sort = sort;
    o.hierarchy = hierarchy;
    return o;
}

/// Random boxes of sizes spread over decades, some of them degenerate.
std::vector<Box> mixed_boxes(std::uint32_t n, std::uint64_t seed, float offset, float extent)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<Box> boxes(n);
    for (Box& b : boxes) {
        const float size = extent * std::pow(10.0f, -3.0f * u(rng)) * (u(rng) < 0.1f ? 0.0f : 1.0f);
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = offset + extent * u(rng);
            b.hi[a] = b.lo[a] + size * u(rng);
        }
    }
    return boxes;
}

TEST_F(Gpu, ReportsTheDeviceAndItsLimits)
{
    const GpuDeviceInfo& d = builder().context().device();
    EXPECT_FALSE(d.name.empty());
    EXPECT_GT(d.subgroup_size, 0u);
    EXPECT_GE(d.max_workgroup_invocations, 128u);
    EXPECT_GE(d.max_shared_memory, 16384u);
    EXPECT_GE(d.max_storage_buffer_range, 1u << 27);
    EXPECT_GT(builder().pipeline_ms(), 0.0);
}

TEST_F(Gpu, SelectsDevicesByIndexAndName)
{
    const GpuDeviceInfo& d = builder().context().device();
    GpuContextOptions by_index;
    by_index.device = std::to_string(d.index);
    EXPECT_EQ(GpuContext(by_index).device().name, d.name);
    GpuContextOptions by_name;
    by_name.device = d.name.substr(0, 4);
    EXPECT_EQ(GpuContext(by_name).device().name.substr(0, 4), d.name.substr(0, 4));
    GpuContextOptions missing;
    missing.device = "no-such-device-anywhere";
    try {
        GpuContext c(missing);
        ADD_FAILURE() << "a missing device was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("no-such-device-anywhere"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(d.name), std::string::npos) << e.what();
    }
    GpuContextOptions bad_index;
    bad_index.device = "99";
    EXPECT_THROW(GpuContext{bad_index}, Error);
}

TEST_F(Gpu, EmptyInputGivesAnEmptyGrid)
{
    expect_same({}, options(512));
    Grid g = builder().build({}, options(512));
    EXPECT_EQ(g.entries(), 0u);
    EXPECT_TRUE(g.bitmask().empty());
}

TEST_F(Gpu, MatchesTheCpuForEverySizeUpTo65536)
{
    for (std::uint32_t n : {1u, 2u, 3u, 31u, 32u, 33u, 127u, 128u, 129u, 255u, 257u, 1000u, 1023u, 1024u, 1025u,
                            2047u, 2049u, 4097u, 10000u, 16383u, 16385u, 32769u, 65535u, 65536u})
        expect_same(room_boxes(n, n), options(512), {}, "room boxes");
}

TEST_F(Gpu, MatchesTheCpuFor262144Entries)
{
    expect_same(room_boxes(262144, 7), options(512), {}, "room boxes");
}

// A million entries (issue 15): every buffer within lavapipe's 128 MiB
// storage range at R = 512 (64 MiB of bitmask per axis), the CPU's bytes.
TEST_F(Gpu, MatchesTheCpuFor1048576Entries)
{
    expect_same(room_boxes(1048576, 8), options(512), {}, "room boxes");
}

TEST_F(Gpu, MatchesTheCpuAtEveryResolutionClass)
{
    for (std::uint32_t r : {1u, 2u, 511u, 512u})
        for (std::uint32_t n : {1u, 200u, 3000u}) expect_same(room_boxes(n, n + r), options(r), {}, "room boxes");
    // The largest resolution with few entries keeps the bitmask small.
    for (std::uint32_t n : {1u, 129u, 1100u}) expect_same(room_boxes(n, n), options(65536), {}, "room boxes");
    expect_same(mixed_boxes(700, 3, 0.0f, 1.0f), options(65536, Toggle::On, Toggle::On), {}, "mixed boxes");
}

TEST_F(Gpu, MatchesTheCpuForEverySortAndHierarchyVariant)
{
    for (Toggle sort : {Toggle::Auto, Toggle::On, Toggle::Off})
        for (Toggle hierarchy : {Toggle::Auto, Toggle::On, Toggle::Off})
            for (std::uint32_t n : {77u, 1024u, 5000u})
                expect_same(room_boxes(n, n * 3), options(100, sort, hierarchy), {},
                            "sort " + std::to_string(int(sort)) + " hierarchy " + std::to_string(int(hierarchy)));
}

TEST_F(Gpu, MatchesTheCpuUnderNumericalStress)
{
    for (float offset : {1e4f, 1e6f, 1e7f, -1e7f})
        expect_same(mixed_boxes(3000, 11, offset, 10.0f), options(512), {}, "offset " + std::to_string(offset));
    for (float extent : {1e-6f, 1e6f})
        expect_same(mixed_boxes(3000, 12, 0.0f, extent), options(512), {}, "extent " + std::to_string(extent));
    expect_same(mixed_boxes(2000, 13, 5.0f, 1e-6f), options(511), {}, "extent 1e-6 at offset 5");

    // Zero-size boxes, on grid lines and anywhere.
    std::vector<Box> points = mixed_boxes(2500, 14, 0.0f, 8.0f);
    for (Box& b : points) b.hi = b.lo;
    for (std::size_t i = 0; i < 200; ++i) points[i].lo = points[i].hi = Vec3{float(i % 9), 0.0f, 8.0f};
    expect_same(points, options(8), {}, "zero-size boxes");
    expect_same(points, options(512), {}, "zero-size boxes");

    // Identical boxes (stable order), identical centroids of different boxes.
    expect_same(std::vector<Box>(3000, Box{{1, 2, 3}, {4, 5, 6}}), options(512), {}, "identical boxes");
    std::vector<Box> same_centre(3000);
    for (std::size_t i = 0; i < same_centre.size(); ++i) {
        const float h = 0.001f * float(i + 1);
        same_centre[i] = {{2 - h, 3 - h, 4 - h}, {2 + h, 3 + h, 4 + h}};
    }
    expect_same(same_centre, options(512), {}, "identical centroids");
    // One axis degenerate for the centroids only.
    std::vector<Box> flat = mixed_boxes(2000, 15, 0.0f, 3.0f);
    for (Box& b : flat) b.lo.y = -1.0f, b.hi.y = 1.0f;
    expect_same(flat, options(512), {}, "centroids flat in y");

    // Explicit bounds: boxes far larger than the bounds, boxes outside them
    // (culled), boxes touching a face (closed test).
    BuildOptions o = options(512);
    o.bounds = Box{{0, 0, 0}, {1, 1, 1}};
    std::vector<Box> big = mixed_boxes(3000, 16, -2.0f, 5.0f);
    for (std::size_t i = 0; i < 300; ++i) big[i] = {{-1e6f, -1e6f, -1e6f}, {1e6f, 1e6f, 1e6f}};
    for (std::size_t i = 300; i < 400; ++i) big[i] = {{1.0f, 0.5f, 0.5f}, {2.0f, 0.6f, 0.6f}};
    for (std::size_t i = 400; i < 500; ++i) big[i] = {{1.0001f, 0.5f, 0.5f}, {2.0f, 0.6f, 0.6f}};
    expect_same(big, o, {}, "explicit bounds");
    o.bounds = Box{{3, 3, 3}, {3, 3, 3}};  // degenerate: widened on the host
    expect_same(big, o, {}, "degenerate explicit bounds");

    // Huge coordinates: centroids overflow nothing, differences do.
    const float m = std::numeric_limits<float>::max();
    std::vector<Box> huge = mixed_boxes(1500, 17, 0.0f, 1.0f);
    huge[0] = {{-m, -m, -m}, {m, m, m}};
    huge[1] = {{m, m, m}, {m, m, m}};
    huge[2] = {{-m, 0, 0}, {-m, 0, 0}};
    expect_same(huge, options(512), {}, "coordinates near FLT_MAX");
}

TEST_F(Gpu, RepeatedBuildsOnOneContextAreIdentical)
{
    const std::vector<Box> big = room_boxes(65536, 21), small = room_boxes(100, 22);
    const Grid cpu_big = Grid::build(big, options(512)), cpu_small = Grid::build(small, options(512));
    Grid g;
    builder().build(big, options(512), g);
    EXPECT_EQ(first_difference(cpu_big, g), "") << "first big build";
    builder().build(small, options(512), g);
    EXPECT_EQ(first_difference(cpu_small, g), "") << "small build after a big one";
    builder().build(big, options(512), g);
    EXPECT_EQ(first_difference(cpu_big, g), "") << "big build after a small one";
    // Changing options between builds of one size leaves nothing behind.
    builder().build(big, options(512, Toggle::Off, Toggle::Off), g);
    EXPECT_EQ(first_difference(Grid::build(big, options(512, Toggle::Off, Toggle::Off)), g), "") << "unsorted";
    builder().build(big, options(512), g);
    EXPECT_EQ(first_difference(cpu_big, g), "") << "sorted again";
}

TEST_F(Gpu, EveryBitmaskKernelGivesTheSameBytes)
{
    GpuBuildOptions paper, separate;
    paper.bitmask = BitmaskKernel::Paper;
    separate.hierarchy_in_sweep = false;
    for (const GpuBuildOptions& g : {paper, separate}) {
        const std::string what = g.bitmask == BitmaskKernel::Paper ? "paper kernel" : "sweep, separate hierarchy";
        expect_same(room_boxes(65536, 31), options(512), g, what);
        expect_same(room_boxes(1000, 32), options(100, Toggle::Off, Toggle::On), g, what);
        expect_same(room_boxes(300, 33), options(65536), g, what);
        expect_same(mixed_boxes(2000, 34, 1e6f, 1.0f), options(511), g, what);
    }
}

TEST_F(Gpu, SweepSegmentsJoinExactlyAtLargeResolution)
{
    // Bounds [0, 65536] at R = 65536: slab(x) = floor(x). Entries start, end
    // and cross the sweep's segment boundaries (multiples of 1024) exactly.
    BuildOptions o = options(65536, Toggle::Off, Toggle::On);
    o.bounds = Box{{0, 0, 0}, {65536, 65536, 65536}};
    std::vector<Box> boxes;
    const float full_lo = 0.0f, full_hi = 65536.0f;
    for (float k : {1.0f, 2.0f, 7.0f, 63.0f}) {
        const float b = 1024.0f * k;
        for (auto [lo, hi] : {std::pair{b - 0.5f, b - 0.5f}, {b - 0.5f, b + 0.5f}, {b + 0.5f, b + 0.5f},
                              {b - 1024.5f, b - 0.5f}, {b, b + 1023.5f}, {b - 3.5f, b + 2047.5f}})
            boxes.push_back({{lo, full_lo, lo}, {hi, full_hi, hi}});
    }
    boxes.push_back({{0, 0, 0}, {65536, 65536, 65536}});
    boxes.push_back({{65535.5f, 0, 65535.5f}, {65535.5f, 1, 65535.5f}});
    expect_same(boxes, o, {}, "segment boundaries");
    GpuBuildOptions separate;
    separate.hierarchy_in_sweep = false;
    expect_same(boxes, o, separate, "segment boundaries, separate hierarchy");
}

TEST_F(Gpu, ValidationMessagesReachTheTests)
{
    // A deliberately invalid call on a context of its own proves that the
    // layer and the messenger are live (so a silent suite means no messages).
    std::size_t seen = 0;
    GpuContextOptions o;
    o.validation = true;
    o.on_validation_message = [&](const std::string&) { ++seen; };
    GpuContext c(o);
    VkBufferCreateInfo bi{};
    bi.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
    bi.size = 0;  // VUID-VkBufferCreateInfo-size-00912
    bi.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    VkBuffer b = VK_NULL_HANDLE;
    if (vkCreateBuffer(c.impl().vk.device, &bi, nullptr, &b) == VK_SUCCESS && b != VK_NULL_HANDLE)
        vkDestroyBuffer(c.impl().vk.device, b, nullptr);
    EXPECT_GT(seen, 0u);
    EXPECT_EQ(c.validation_messages(), seen);
}

TEST_F(Gpu, StagingPathGivesTheSameBytes)
{
    GpuBuildOptions staging;
    staging.force_staging = true;
    expect_same(room_boxes(20000, 41), options(512), staging, "staging");
    expect_same(room_boxes(500, 42), options(64, Toggle::Off, Toggle::Off), staging, "staging");
    expect_same(room_boxes(20000, 41), options(512), {}, "mapped after staging");
}

TEST_F(Gpu, ReportsStepTimings)
{
    // The hierarchy as a step of its own, so that every step has a time.
    GpuBuildOptions separate;
    separate.hierarchy_in_sweep = false;
    Grid g;
    builder().build(room_boxes(65536, 51), options(512), g, separate);
    const GpuTimings& t = builder().timings();
    if (builder().context().device().timestamps) {
        EXPECT_GT(t.sort_ms, 0.0);
        EXPECT_GT(t.ranges_ms, 0.0);
        EXPECT_GT(t.bitmask_ms, 0.0);
        EXPECT_GT(t.hierarchy_ms, 0.0);
        EXPECT_GE(t.device_ms, t.sort_ms + t.bitmask_ms);
    }
    EXPECT_GT(t.readback_ms, 0.0);
    EXPECT_GE(t.submit_ms, t.device_ms * 0.99);
    EXPECT_GE(t.total_ms, t.submit_ms + t.readback_ms);
}

// --- per-axis buffers split at maxStorageBufferRange (issue 15) ---------------

/// A validated context whose storage range is capped at `cap` bytes (as a
/// device with that limit would report), its builder and its messages.
class CappedBuilder {
public:
    explicit CappedBuilder(std::uint64_t cap) : context_(options(cap, messages_)), builder_(context_) {}
    GpuBuilder& builder() { return builder_; }
    const std::vector<std::string>& messages() const { return messages_; }

    /// Builds into a grid that holds another build's words first (so a slab
    /// no part writes keeps stale words) and compares with the CPU mirror.
    void expect_same(const std::vector<Box>& entries, const BuildOptions& o, const GpuBuildOptions& gpu,
                     std::uint32_t want_parts, const std::string& what)
    {
        Grid g;
        builder_.build(room_boxes(std::uint32_t(entries.size()), 99), o, g, gpu);
        builder_.build(entries, o, g, gpu);
        EXPECT_EQ(first_difference(Grid::build(entries, o), g), "")
            << what << " (n = " << entries.size() << ", R = " << o.resolution << ")";
        EXPECT_EQ(builder_.timings().axis_parts, want_parts) << what;
    }

private:
    static GpuContextOptions options(std::uint64_t cap, std::vector<std::string>& log)
    {
        GpuContextOptions o;
        o.validation = true;
        o.on_validation_message = [&log](const std::string& m) { log.push_back(m); };
        o.max_storage_buffer_range = cap;
        return o;
    }
    std::vector<std::string> messages_;  // before the context, which writes to it
    GpuContext context_;
    GpuBuilder builder_;
};

/// Bytes of one slab row of the bitmask for n entries: ceil(n / 128) sectors of 16 bytes.
std::uint64_t row_bytes(std::uint32_t n) { return std::uint64_t(sectors_for(n)) * 16; }

TEST_F(Gpu, ACappedStorageRangeIsReportedAndObeyed)
{
    CappedBuilder capped(1u << 20);
    EXPECT_EQ(capped.builder().context().device().max_storage_buffer_range, 1u << 20);
    const std::uint64_t device = builder().context().device().max_storage_buffer_range;
    GpuContextOptions above;
    above.max_storage_buffer_range = device + 1;  // a cap above the device's limit changes nothing
    EXPECT_EQ(GpuContext(above).device().max_storage_buffer_range, device);
    EXPECT_TRUE(capped.messages().empty());
}

TEST_F(Gpu, SplitAxesGiveTheCpuBytesForEveryPartShape)
{
    // n = 1000: rows of 8 sectors, 128 bytes, and 24,000 bytes of boxes, so
    // a 24,000-byte range (the least these entries need) holds 187 slabs.
    const std::uint32_t n = 1000;
    CappedBuilder capped(24 * n);
    GpuBuildOptions paper, separate, staging;
    paper.bitmask = BitmaskKernel::Paper;
    separate.hierarchy_in_sweep = false;
    staging.force_staging = true;
    const std::vector<Box> boxes = room_boxes(n, 81), mixed = mixed_boxes(n, 82, 1e6f, 1.0f);
    for (const auto& [gpu, what] : {std::pair{GpuBuildOptions{}, "sweep"}, {paper, "paper kernel"},
                                    {separate, "sweep, separate hierarchy"}, {staging, "staging"}}) {
        capped.expect_same(boxes, options(187), gpu, 1, what);   // fits exactly
        capped.expect_same(boxes, options(188), gpu, 2, what);   // one slab more: 2 x 94
        capped.expect_same(boxes, options(561), gpu, 3, what);   // 3 x 187
        capped.expect_same(boxes, options(1000), gpu, 6, what);  // 5 x 167 and 165
        capped.expect_same(mixed, options(4096, Toggle::On, Toggle::On), gpu, 22, what);  // 21 x 187 and 169
        // No sort, no hierarchy; sort without hierarchy.
        capped.expect_same(boxes, options(300, Toggle::Off, Toggle::Off), gpu, 2, what);
        capped.expect_same(mixed, options(300, Toggle::On, Toggle::Off), gpu, 2, what);
    }
    EXPECT_TRUE(capped.messages().empty()) << capped.messages().front();
}

TEST_F(Gpu, SplitPartsAndSweepSegmentsJoinExactly)
{
    // Bounds [0, 4096] at R = 4096: slab(x) = floor(x). n = 300 (48-byte
    // rows) under a 72,000-byte range: parts of 1366 slabs, so part
    // boundaries (1366, 2732) fall between the sweep's 1024-slab segments
    // (which restart at each part: 1024, 2390, 3756). Entries start, end and
    // cross every kind of boundary exactly.
    const std::uint32_t n = 300;
    BuildOptions o = options(4096, Toggle::Off, Toggle::On);
    o.bounds = Box{{0, 0, 0}, {4096, 4096, 4096}};
    std::vector<Box> boxes;
    for (float b : {1024.0f, 1366.0f, 2048.0f, 2390.0f, 2732.0f, 3756.0f}) {
        for (auto [lo, hi] : {std::pair{b - 0.5f, b - 0.5f}, {b - 0.5f, b + 0.5f}, {b + 0.5f, b + 0.5f},
                              {b - 1000.5f, b - 0.5f}, {b, b + 999.5f}, {b - 3.5f, b + 1600.5f}})
            boxes.push_back({{lo, 0, lo}, {std::min(hi, 4096.0f), 4096, std::min(hi, 4096.0f)}});
    }
    boxes.push_back({{0, 0, 0}, {4096, 4096, 4096}});
    boxes.push_back({{4095.5f, 0, 4095.5f}, {4095.5f, 1, 4095.5f}});
    const std::size_t distinct = boxes.size();
    while (boxes.size() < n) boxes.push_back(boxes[boxes.size() % distinct]);
    CappedBuilder capped(1500 * row_bytes(n));
    GpuBuildOptions separate, paper;
    separate.hierarchy_in_sweep = false;
    paper.bitmask = BitmaskKernel::Paper;
    capped.expect_same(boxes, o, {}, 3, "parts of 1366 slabs");
    capped.expect_same(boxes, o, separate, 3, "parts of 1366 slabs, separate hierarchy");
    capped.expect_same(boxes, o, paper, 3, "parts of 1366 slabs, paper kernel");
    EXPECT_TRUE(capped.messages().empty()) << capped.messages().front();
}

TEST_F(Gpu, PartsShrinkAndGrowAcrossBuildsOnOneBuilder)
{
    // n = 2000 (256-byte rows) under a 64 KiB range: 256 slabs per part.
    // Part counts 1 -> 8 -> 2 -> 8 on one builder: sets and buffers are
    // reallocated or kept as needed, every build still the CPU's bytes.
    const std::uint32_t n = 2000;
    CappedBuilder capped(256 * row_bytes(n));
    const std::vector<Box> boxes = room_boxes(n, 83);
    capped.expect_same(boxes, options(256), {}, 1, "1 part");
    capped.expect_same(boxes, options(2048), {}, 8, "8 parts");
    capped.expect_same(boxes, options(512), {}, 2, "2 parts");
    capped.expect_same(room_boxes(n / 2, 84), options(4096), {}, 8, "fewer entries, 8 parts");
    EXPECT_TRUE(capped.messages().empty()) << capped.messages().front();
}

// lavapipe's own 128 MiB range: 16,640 entries at R = 65536 need 136 MiB of
// bitmask per axis, built in two parts per axis (on a device with a larger
// range in one), the CPU's bytes either way.
TEST_F(Gpu, MatchesTheCpuBeyondTheStorageRange)
{
    const GpuDeviceInfo& d = builder().context().device();
    const std::uint64_t limit = d.max_allocation ? std::min(d.max_storage_buffer_range, d.max_allocation)
                                                 : d.max_storage_buffer_range;
    const std::uint32_t n = 16640;
    const std::uint64_t slabs_per_part = std::min<std::uint64_t>(65536, limit / row_bytes(n));
    Grid g;
    const std::vector<Box> boxes = room_boxes(n, 61);
    builder().build(boxes, options(65536), g);
    EXPECT_EQ(builder().timings().axis_parts, (65536 + slabs_per_part - 1) / slabs_per_part);
    if (limit < 65536ull * row_bytes(n)) {
        EXPECT_GE(builder().timings().axis_parts, 2u);
    }
    EXPECT_EQ(first_difference(Grid::build(boxes, options(65536)), g), "");
}

// A million entries at R = 2048 (issue 15): 256 MiB of bitmask per axis, two
// parts per axis on lavapipe.
TEST_F(Gpu, MatchesTheCpuFor1048576EntriesBeyondTheStorageRange)
{
    const std::vector<Box> boxes = room_boxes(1048576, 9);
    Grid g;
    builder().build(boxes, options(2048), g);
    const std::uint64_t range = builder().context().device().max_storage_buffer_range;
    if (range < 2048ull * row_bytes(1048576)) {
        EXPECT_GE(builder().timings().axis_parts, 2u);
    }
    EXPECT_EQ(first_difference(Grid::build(boxes, options(2048)), g), "");
}

TEST_F(Gpu, RefusesWhatCannotBeSplitNamingTheSizes)
{
    // The box buffer (24 bytes per entry) is not split: 400 entries need
    // 9,600 bytes, beyond an 8 KiB range. Refused, naming the limit and sizes.
    CappedBuilder capped(8192);
    try {
        Grid g;
        capped.builder().build(room_boxes(400, 61), options(512), g);
        ADD_FAILURE() << "a box buffer beyond maxStorageBufferRange was accepted";
    } catch (const GpuError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("maxStorageBufferRange"), std::string::npos) << what;
        EXPECT_NE(what.find("entry-box"), std::string::npos) << what;
        EXPECT_NE(what.find("MiB"), std::string::npos) << what;
    }
    // The builder is still usable: 300 entries, 48-byte rows, 170 slabs a part.
    capped.expect_same(room_boxes(300, 62), options(512), {}, 4, "after a refusal");
    EXPECT_TRUE(capped.messages().empty()) << capped.messages().front();
}

TEST_F(Gpu, RejectsInvalidEntriesLikeTheCpu)
{
    std::vector<Box> bad = room_boxes(10, 71);
    bad[3].lo.x = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(builder().build(bad, options(512)), Error);
    bad[3] = {{1, 1, 1}, {0, 2, 2}};
    EXPECT_THROW(builder().build(bad, options(512)), Error);
    EXPECT_THROW(builder().build(room_boxes(10, 72), options(0)), Error);
}

}  // namespace
}  // namespace hbig::test
