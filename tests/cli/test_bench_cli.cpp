// `hbig bench lookup --quick` runs, writes its CSV and JSON, and reports the
// ratios, so the benchmark cannot rot (it asserts nothing about speed).
#include "run_hbig.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

TEST(BenchCli, LookupQuickWritesCsvAndJson)
{
    const auto dir = scratch_dir("bench_lookup");
    const RunResult r = run_hbig("bench lookup --quick --csv '" + (dir / "b.csv").string() + "' --json '" +
                                     (dir / "b.json").string() + "'",
                                 dir);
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
}

}  // namespace
}  // namespace hbig::test
