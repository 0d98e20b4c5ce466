// `hbig bench lookup|build|stress --quick` run, write their CSV and JSON, and
// report the ratios, so the benchmarks cannot rot (they assert nothing about
// speed); `hbig bench --list` and `--strategies` print the study table and
// the studied strategies; bad options exit 2.
#include "run_hbig.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <sstream>
#include <vector>

namespace hbig::test {
namespace {

TEST(BenchCli, LookupQuickWritesCsvAndJson)
{
    const auto dir = scratch_dir("bench_lookup");
    const RunResult r = run_hbig("bench lookup --quick --out '" + (dir / "b").string() + "'", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("embree / hbig"), std::string::npos) << r.out;
    const std::string csv = slurp(dir / "b.csv");
    EXPECT_EQ(csv.rfind("machine,threads,resolution,strategy", 0), 0u);
    const nlohmann::json j = nlohmann::json::parse(slurp(dir / "b.json"));
    EXPECT_EQ(j["rows"].size(), 2u * 8u);  // two entry counts, eight strategies or variants
    for (const auto& row : j["rows"]) {
        EXPECT_GT(row["uniform_ns_per_point"].get<double>(), 0.0);
        EXPECT_GT(row["candidates_per_point"].get<double>(), 0.0);
    }
    EXPECT_FALSE(j["ratios"].empty());
    // The renderer points: every exact strategy but the oracle over the
    // scattered atrium, all finding the same lights in range.
    const nlohmann::json& renderer = j["renderer_points"];
    ASSERT_EQ(renderer.size(), 4u);
    for (const auto& row : renderer) {
        EXPECT_GT(row["points"].get<std::size_t>(), 0u) << row.dump();
        EXPECT_GT(row["ns_per_point"].get<double>(), 0.0) << row.dump();
        EXPECT_GE(row["candidates_per_point"].get<double>(), row["in_range_per_point"].get<double>()) << row.dump();
        EXPECT_EQ(row["in_range_per_point"], renderer[0]["in_range_per_point"]) << row.dump();
        EXPECT_GT(row["in_range_per_point"].get<double>(), 0.0) << row.dump();
    }
    EXPECT_TRUE(std::filesystem::exists(dir / "b_renderer.csv"));
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

TEST(BenchCli, BuildQuickWritesEveryStrategyAndAPlot)
{
    const auto dir = scratch_dir("bench_build");
    const RunResult r = run_hbig("bench build --quick --out '" + (dir / "b").string() + "'", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(slurp(dir / "b.json"));
    EXPECT_EQ(j["rows"].size(), 2u * 6u);  // two entry counts, six structures
    std::set<std::string> names;
    for (const auto& row : j["rows"]) {
        names.insert(row["strategy"].get<std::string>());
        EXPECT_GT(row["build_ms"].get<double>(), 0.0) << row.dump();
        EXPECT_GT(row["bytes"].get<double>(), 0.0) << row.dump();
    }
    EXPECT_EQ(names, (std::set<std::string>{"hbig cpu", "hbig gpu", "grid:16", "grid:32", "embree", "embree-anyhit:4"}));
    EXPECT_TRUE(std::filesystem::exists(dir / "b_time.png"));
    EXPECT_NE(r.out.find("build embree"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

TEST(BenchCli, StressQuickFindsNoFalseNegativesAtAnyOffset)
{
    const auto dir = scratch_dir("bench_stress");
    const RunResult r = run_hbig("bench stress --quick --work '" + (dir / "work").string() + "' --out '" + (dir / "s").string() + "'", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(slurp(dir / "s.json"));
    EXPECT_EQ(j["context"]["false_negatives"], 0);
    // Rendered: the atrium moved by every offset, each strategy's image equal to brute's
    // (far from the origin the grid bounds once lost hit points a few ulps outside them).
    EXPECT_EQ(j["context"]["render"]["every_strategy_same_image"], true) << j["context"]["render"].dump();
    EXPECT_EQ(j["context"]["render"]["rows"].size(), 9u * 5u);
    EXPECT_EQ(j["rows"].size(), 9u * 6u);  // offsets 0, 1e0 .. 1e7, six strategies
    for (const auto& row : j["rows"]) {
        EXPECT_EQ(row["false_negatives"], 0) << row.dump();
        EXPECT_GE(row["candidates_per_point"].get<double>(), row["in_range_per_point"].get<double>()) << row.dump();
    }
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

std::vector<std::string> lines(const std::string& text)
{
    std::vector<std::string> out;
    std::istringstream s(text);
    for (std::string line; std::getline(s, line);) out.push_back(line);
    return out;
}

TEST(BenchCli, ListPrintsEveryStudyOfTheTable)
{
    const auto dir = scratch_dir("bench_list");
    const RunResult r = run_hbig("bench --list", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const std::vector<std::string> studies = lines(r.out);
    ASSERT_FALSE(studies.empty());
    for (const std::string& line : studies) {
        const std::string name = line.substr(0, line.find(' '));
        const RunResult help = run_hbig("bench " + name + " --help", dir);
        EXPECT_EQ(help.status, 0) << name << ": " << help.err;
        EXPECT_NE(help.out.find("--out"), std::string::npos) << name << " has no --out";
        EXPECT_NE(help.out.find("--quick"), std::string::npos) << name << " has no --quick";
    }
}

TEST(BenchCli, StrategiesListsSpecAndBuilderReferenceFirst)
{
    const auto dir = scratch_dir("bench_strategies");
    for (const char* use : {"lights", "decals"}) {
        const RunResult r = run_hbig(std::string("bench --strategies ") + use, dir);
        ASSERT_EQ(r.status, 0) << r.err;
        const std::vector<std::string> specs = lines(r.out);
        ASSERT_GE(specs.size(), 2u) << r.out;
        EXPECT_EQ(specs.front(), "brute cpu") << use;
        EXPECT_NE(std::find(specs.begin(), specs.end(), "hbig gpu"), specs.end()) << r.out;
        for (const std::string& line : specs) {
            const std::string build = line.substr(line.find(' ') + 1);
            EXPECT_TRUE(build == "cpu" || build == "gpu") << line;
        }
    }
}

TEST(BenchCli, BadOptionsExitTwo)
{
    const auto dir = scratch_dir("bench_bad_options");
    for (const char* bad : {"bench", "bench nope", "bench --strategies nope", "bench lights --build tpu", "bench lookup --resolution 0",
                            "bench decals --sort maybe", "bench build --threads x", "bench gpu --no-such-option"}) {
        const RunResult r = run_hbig(bad, dir);
        EXPECT_EQ(r.status, 2) << bad << ": " << r.err;
        EXPECT_FALSE(r.err.empty()) << bad;
    }
}

}  // namespace
}  // namespace hbig::test
