// `hbig query --build gpu` and `--build cpu` print identical candidates
// (DESIGN.md §8), and --stats names the GPU and its step times.
#include "../cli/run_hbig.h"
#include "gpu_fixture.h"

#include <nlohmann/json.hpp>

#include <random>

namespace hbig::test {
namespace {

/// "" when equal, else the first differing line (0-based) of both texts.
std::string first_line_difference(const std::string& a, const std::string& b)
{
    std::istringstream sa(a), sb(b);
    std::string la, lb;
    for (int line = 0;; ++line) {
        const bool ea = !std::getline(sa, la), eb = !std::getline(sb, lb);
        if (ea && eb) return "";
        if (ea != eb || la != lb)
            return "line " + std::to_string(line) + ": gpu \"" + (ea ? "<end>" : la) + "\", cpu \"" +
                   (eb ? "<end>" : lb) + "\"";
    }
}

TEST_F(Gpu, QueryBuildGpuPrintsWhatBuildCpuPrints)
{
    const auto dir = scratch_dir("gpu_query");
    std::ostringstream boxes, points;
    boxes.precision(9);
    points.precision(9);
    for (const Box& b : room_boxes(2000, 81))
        boxes << b.lo.x << ' ' << b.lo.y << ' ' << b.lo.z << ' ' << b.hi.x << ' ' << b.hi.y << ' ' << b.hi.z << '\n';
    std::mt19937_64 rng(82);
    std::uniform_real_distribution<float> ux(-1, 31), uy(-1, 14), uz(-1, 15);
    for (int i = 0; i < 2000; ++i) points << ux(rng) << ' ' << uy(rng) << ' ' << uz(rng) << '\n';
    write_text(dir / "boxes.txt", boxes.str());
    write_text(dir / "points.txt", points.str());
    const std::string files = "--boxes '" + (dir / "boxes.txt").string() + "' --points '" +
                              (dir / "points.txt").string() + "'";
    for (const std::string variant : {"", " --sort off --hierarchy on --resolution 77", " --resolution 65536"}) {
        const RunResult cpu = run_hbig("query " + files + " --build cpu" + variant, dir);
        const RunResult gpu = run_hbig("query " + files + " --build gpu --stats" + variant, dir);
        ASSERT_EQ(cpu.status, 0) << cpu.err;
        ASSERT_EQ(gpu.status, 0) << gpu.err;
        EXPECT_FALSE(cpu.out.empty());
        EXPECT_EQ(first_line_difference(gpu.out, cpu.out), "") << "variant:" << variant;
        // --stats: the JSON on stderr after any notice line.
        const nlohmann::json j = nlohmann::json::parse(gpu.err.substr(gpu.err.find('{')));
        EXPECT_EQ(j["build"], "gpu") << gpu.err;
        EXPECT_TRUE(j["build_phases_ms"].contains("upload")) << gpu.err;
        EXPECT_TRUE(j["build_phases_ms"].contains("readback")) << gpu.err;
        EXPECT_TRUE(j.contains("pipeline_ms")) << gpu.err;
    }
    // Choosing the device by index works; a missing one is an error naming it.
    const RunResult by_index = run_hbig("query " + files + " --build gpu --vk-device 0", dir);
    EXPECT_EQ(by_index.status, 0) << by_index.err;
    const RunResult missing = run_hbig("query " + files + " --build gpu --vk-device no-such-gpu", dir);
    EXPECT_NE(missing.status, 0);
    EXPECT_NE(missing.err.find("no-such-gpu"), std::string::npos) << missing.err;
}

TEST_F(Gpu, ADeviceLimitIsARunFailureNotBadInput)
{
    // Valid boxes whose 24-byte-per-entry box buffer exceeds the device's
    // storage range (capped with HBIG_VK_MAX_STORAGE_RANGE, as a smaller
    // device would report it): exit 1, naming the limit, no output file. The
    // same input builds on the GPU without the cap, and on the CPU.
    const auto dir = scratch_dir("gpu_limit");
    std::ostringstream boxes;
    boxes.precision(9);
    for (const Box& b : room_boxes(400, 61))
        boxes << b.lo.x << ' ' << b.lo.y << ' ' << b.lo.z << ' ' << b.hi.x << ' ' << b.hi.y << ' ' << b.hi.z << '\n';
    write_text(dir / "boxes.txt", boxes.str());
    std::ostringstream points;
    for (int i = 0; i < 30; ++i)
        for (int j = 0; j < 13; ++j) points << i + 0.5 << ' ' << j + 0.25 << ' ' << (i * 7 + j) % 14 + 0.5 << '\n';
    write_text(dir / "points.txt", points.str());
    const std::string args = "query --boxes '" + (dir / "boxes.txt").string() + "' --points '" + (dir / "points.txt").string() +
                             "' --resolution 4096 -o '" + (dir / "out.txt").string() + "'";
    // The child hbig inherits the variable; this process's context is made already.
    const auto with_cap = [&](const char* cap, const std::string& a) {
        setenv("HBIG_VK_MAX_STORAGE_RANGE", cap, 1);
        const RunResult r = run_hbig(a, dir);
        unsetenv("HBIG_VK_MAX_STORAGE_RANGE");
        return r;
    };
    const RunResult capped = with_cap("8K", args + " --build gpu");
    EXPECT_EQ(capped.status, 1) << capped.err;
    EXPECT_NE(capped.err.find("maxStorageBufferRange"), std::string::npos) << capped.err;
    EXPECT_NE(capped.err.find("entry-box"), std::string::npos) << capped.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.txt"));
    const RunResult bad = with_cap("lots", args + " --build gpu");
    EXPECT_NE(bad.status, 0);
    EXPECT_NE(bad.err.find("HBIG_VK_MAX_STORAGE_RANGE=\"lots\""), std::string::npos) << bad.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.txt"));
    // 40 KiB: the boxes fit, each axis's bitmask (4096 rows of 64 bytes) splits in 7.
    const RunResult split = with_cap("40K", args + " --build gpu --stats");
    ASSERT_EQ(split.status, 0) << split.err;
    ASSERT_NE(split.err.find("\"axis_parts\": 7"), std::string::npos) << split.err;
    const std::string split_out = slurp(dir / "out.txt");
    ASSERT_EQ(run_hbig(args + " --build cpu", dir).status, 0);
    EXPECT_EQ(first_line_difference(split_out, slurp(dir / "out.txt")), "");
    EXPECT_NE(split_out.find(' '), std::string::npos) << "no point had candidates";
}

TEST_F(Gpu, BenchGpuQuickRunsAndFindsTheSameBytes)
{
    const auto dir = scratch_dir("bench_gpu");
    const RunResult r = run_hbig("bench gpu --quick --out '" + (dir / "b").string() + "'", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("LP_NUM_THREADS="), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("paper kernel / sweep kernel"), std::string::npos) << r.out;
    const nlohmann::json j = nlohmann::json::parse(slurp(dir / "b.json"));
    EXPECT_EQ(j["rows"].size(), 2u * 3u);  // two entry counts: CPU mirror, sweep, paper
    for (const auto& row : j["rows"]) EXPECT_TRUE(row["identical"].get<bool>());
}

}  // namespace
}  // namespace hbig::test
