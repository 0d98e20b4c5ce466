// The rendering studies of `hbig bench` (lights, decals, ablation, error, sampling, scale, rays)
// run with --quick, write their tables and plots, and report what they must:
// every exact strategy renders the reference's image, embree-anyhit:K's
// error falls as K grows, the ablation's variants see the same candidates.
// Nothing here asserts a speed.
#include "run_hbig.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace hbig::test {
namespace {

nlohmann::json run_study(const std::string& study, const std::filesystem::path& dir)
{
    const std::string out = (dir / study).string();
    const RunResult r = run_hbig("bench " + study + " --quick --work '" + (dir / "work").string() + "' --out '" + out + "'", dir);
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(out + ".csv"));
    const nlohmann::json j = nlohmann::json::parse(slurp(out + ".json"));
    EXPECT_FALSE(j["context"]["machine"].get<std::string>().empty());
    for (const auto& row : j["rows"])
        for (const char* key : {"strategy", "builder", "threads", "machine", "resolution"}) EXPECT_TRUE(row.contains(key)) << key << row.dump();
    return j;
}

TEST(BenchStudies, LightsEveryExactStrategyRendersTheReferenceImage)
{
    const auto dir = scratch_dir("bench_lights");
    const nlohmann::json j = run_study("lights", dir);
    ASSERT_EQ(j["rows"].size(), 2u * 2u * 5u);  // two counts, path and multi-view, five strategies
    std::set<std::string> contexts;
    for (const auto& row : j["rows"]) {
        contexts.insert(row["context"].get<std::string>());
        EXPECT_TRUE(row["identical"].get<bool>()) << row.dump();
        EXPECT_EQ(row["same_image_as"], "brute") << row.dump();
        EXPECT_GT(row["render_ms"].get<double>(), 0.0);
        EXPECT_GE(row["candidates_per_point"].get<double>(), row["in_range_per_point"].get<double>()) << row.dump();
    }
    EXPECT_EQ(contexts, (std::set<std::string>{"path", "multiview"}));
    EXPECT_TRUE(j["context"]["ratios_at_largest"]["multiview"].contains("grid:32"));
    EXPECT_TRUE(std::filesystem::exists(dir / "lights_multiview.png"));
}

TEST(BenchStudies, DecalsExactStrategiesMatchBruteAndAnyhitCountsItsDrops)
{
    const auto dir = scratch_dir("bench_decals");
    const nlohmann::json j = run_study("decals", dir);
    ASSERT_EQ(j["rows"].size(), 2u * 6u);
    for (const auto& row : j["rows"]) {
        const std::string s = row["strategy"];
        if (s.starts_with("embree-anyhit")) {
            // It differs exactly when it dropped something.
            EXPECT_EQ(row["decals_dropped"].get<double>() > 0, row["differing_pixels_percent"].get<double>() > 0) << row.dump();
        } else {
            EXPECT_EQ(row["differing_pixels_percent"], 0.0) << row.dump();
            EXPECT_EQ(row["rmse"], 0.0) << row.dump();
            EXPECT_EQ(row["decals_dropped"], 0) << row.dump();
        }
    }
}

TEST(BenchStudies, AblationVariantsSeeTheSameCandidates)
{
    const auto dir = scratch_dir("bench_ablation");
    const nlohmann::json j = run_study("ablation", dir);
    ASSERT_EQ(j["rows"].size(), 2u * 4u);  // two contexts, sort x hierarchy
    std::map<std::string, double> candidates;
    for (const auto& row : j["rows"]) {
        const std::string context = row["context"];
        if (!candidates.count(context)) candidates[context] = row["candidates_per_point"];
        EXPECT_EQ(row["candidates_per_point"], candidates[context]) << row.dump();
        EXPECT_EQ(row["total_ms"].get<double>() > row["render_ms"].get<double>(), true) << row.dump();
    }
    EXPECT_EQ(j["context"]["render_ratios"]["multiview"].size(), 3u);
}

TEST(BenchStudies, RaysTheTracerFindsWhatEmbreeAloneFinds)
{
    // The study exits 1 when the tracer's hits or occluders differ from a
    // bare Embree loop's; here the rows say the same: every tracer row
    // agrees with its bare loop, and the shadow rays exist.
    const auto dir = scratch_dir("bench_rays");
    const nlohmann::json j = run_study("rays", dir);
    ASSERT_EQ(j["rows"].size(), 7u);
    std::size_t shadow = 0;
    for (const auto& row : j["rows"]) {
        const std::string v = row["variant"];
        EXPECT_GT(row["rays"].get<std::size_t>(), 0u) << row.dump();
        if (v.find("tracer") != std::string::npos || v.find("bare") != std::string::npos) {
            EXPECT_EQ(row["same_as_bare"], 1.0) << row.dump();
        }
        if (v.starts_with("shadow")) shadow = row["rays"];
        if (v.find("packets") != std::string::npos) {
            EXPECT_GT(row["same_as_bare"].get<double>(), 0.9) << row.dump();
        }
    }
    EXPECT_GT(shadow, j["context"]["shadow_points"].get<std::size_t>());  // several lights in range a point
    EXPECT_GT(j["context"]["camera_hits"].get<std::size_t>(), 0u);
}

TEST(BenchStudies, ErrorStudiesShowErrorFallingWithCostAndNoneForAnExactLookup)
{
    const auto dir = scratch_dir("bench_error");
    const nlohmann::json j = run_study("error", dir);
    std::map<std::string, std::vector<nlohmann::json>> by;
    for (const auto& row : j["rows"]) by[row["study"].get<std::string>()].push_back(row);
    ASSERT_EQ(by["cutoff"].size(), 6u);
    // A smaller cutoff (larger radii) comes nearer the reference.
    EXPECT_LT(by["cutoff"].back()["rmse"].get<double>(), by["cutoff"].front()["rmse"].get<double>());
    ASSERT_EQ(by["sampling"].size(), 4u);
    for (const auto& row : by["sampling"]) EXPECT_GT(row["rmse"].get<double>(), 0.0);
    ASSERT_EQ(by["anyhit"].size(), 5u);
    EXPECT_EQ(by["anyhit"][0]["rmse"], 0.0);  // the exact reference itself
    EXPECT_GE(by["anyhit"][1]["decals_dropped"].get<double>(), by["anyhit"][4]["decals_dropped"].get<double>());
    ASSERT_EQ(by["resolution"].size(), 2u);
    for (const auto& row : by["resolution"]) EXPECT_EQ(row["rmse"], 0.0) << "resolution must not change the image";
    EXPECT_GT(by["resolution"][0]["candidates_per_point"].get<double>(), by["resolution"][1]["candidates_per_point"].get<double>());
}

TEST(BenchStudies, SamplingComparesHbigWithTheLightBvhAgainstAConvergedReference)
{
    const auto dir = scratch_dir("bench_sampling");
    const nlohmann::json j = run_study("sampling", dir);
    // --quick: 512 lights, ranged (hbig all, one, bvh 1 and 4) and unranged
    // (three cutoffs, one, bvh 1 and 4, hybrid 4, pou 8, slc, slc-one), and the
    // Cornell box with 64 lights unranged, 1 and 2 spp.
    ASSERT_EQ(j["rows"].size(), (4u + 10u + 10u) * 2u);
    for (const auto& row : j["rows"]) {
        EXPECT_GT(row["relative_rmse"].get<double>(), 0.0) << row.dump();
        EXPECT_LT(row["relative_rmse"].get<double>(), 10.0) << row.dump();
        EXPECT_EQ(row["strategy"], row["method"].get<std::string>().starts_with("bvh") ? "light-bvh" : "hbig") << row.dump();
    }
    ASSERT_EQ(j["structures"].size(), 3u);
    for (const auto& s : j["structures"]) {
        // Eight lanes a node: at least lights / 7 nodes, at most one per two lights.
        const int lights = s["lights"].get<int>();
        EXPECT_GE(s["light_bvh_nodes"].get<int>(), lights / 7) << s.dump();
        EXPECT_LE(s["light_bvh_nodes"].get<int>(), lights / 2) << s.dump();
        EXPECT_GT(s["light_bvh_sample_ns"].get<double>(), 0.0);
        EXPECT_GT(s["drawn_fraction"].get<double>(), 0.5) << "most samples must find a light";
        EXPECT_GT(s["light_bvh_sample_ns_of_16"].get<double>(), 0.0);
        // Stratified samples are each one descent: the same lights are drawn as often.
        EXPECT_NEAR(s["drawn_fraction_of_16"].get<double>(), s["drawn_fraction"].get<double>(), 0.05) << s.dump();
    }
    std::map<std::string, double> bias;
    for (const auto& f : j["fits"])
        if (!f["ranged"].get<bool>() && f["scene"] == "atrium") bias[f["method"].get<std::string>()] = f["bias"].get<double>();
    // A larger cutoff (smaller radii) is more biased.
    EXPECT_GT(bias["hbig all, cutoff x4"], bias["hbig all, cutoff x0.25"]);
    ASSERT_EQ(j["headline"].size(), 3u);
    EXPECT_TRUE(j["headline"][1].contains("default_cutoff_bias"));
    EXPECT_EQ(j["headline"][1]["hybrid_method"], "hybrid 4");
    for (const int k : {1, 2}) {
        // The default's figures: its mean against the reference (stochastic
        // culling is unbiased: near 1 even at --quick's 2 spp), its blocks'
        // error, its rebuilds' share of the render.
        const nlohmann::json& h = j["headline"][k];
        EXPECT_EQ(h["default_method"], "slc-one 8 (default)");
        EXPECT_NEAR(h["default_mean_ratio"].get<double>(), 1.0, 0.25) << h.dump();
        EXPECT_GT(h["default_block_rmse"].get<double>(), 0.0) << h.dump();
        EXPECT_GT(h["default_pass_share_cpu"].get<double>(), 0.0) << h.dump();
        EXPECT_LT(h["default_pass_share_cpu"].get<double>(), 1.0) << h.dump();
    }
    EXPECT_EQ(j["headline"][2]["scene"], "cornell");
    // The references are cached in --work: a second run renders none and
    // measures every error against the very same reference.
    for (const auto& s : j["structures"]) EXPECT_FALSE(s["reference_cached"].get<bool>()) << s.dump();
    const nlohmann::json again = run_study("sampling", dir);
    for (const auto& s : again["structures"]) EXPECT_TRUE(s["reference_cached"].get<bool>()) << s.dump();
    ASSERT_EQ(again["rows"].size(), j["rows"].size());
    for (std::size_t i = 0; i < j["rows"].size(); ++i)
        EXPECT_EQ(again["rows"][i]["relative_rmse"], j["rows"][i]["relative_rmse"]) << j["rows"][i].dump();
    EXPECT_TRUE(std::filesystem::exists(dir / "sampling_512_ranged.png") || std::system("command -v gnuplot >/dev/null") != 0);
}

TEST(BenchStudies, ScaleRunsEveryCountAndStrategyInItsOwnProcess)
{
    const auto dir = scratch_dir("bench_scale");
    const nlohmann::json j = run_study("scale", dir);
    ASSERT_EQ(j["rows"].size(), (2u + 1u) * 3u);  // --quick: 256 and 1,024 lights, 256 decals; hbig, grid:32, embree
    std::map<std::string, std::set<std::uint32_t>> counts;
    for (const auto& row : j["rows"]) {
        counts[row["kind"].get<std::string>()].insert(row["count"].get<std::uint32_t>());
        EXPECT_GT(row["load_ms"].get<double>(), 0.0) << row.dump();
        EXPECT_GT(row["render_ms"].get<double>(), 0.0) << row.dump();
        EXPECT_GT(row["peak_mib"].get<double>(), 1.0) << row.dump();
        EXPECT_GT(row["file_mib"].get<double>(), 0.0) << row.dump();
        EXPECT_NEAR(row["load_per_render"].get<double>(), row["load_ms"].get<double>() / row["render_ms"].get<double>(), 1e-9);
        EXPECT_GT(row["render_cpu_ms"].get<double>(), 0.0) << row.dump();
        // Every strategy here is exact: the first renders the reference, the others its very image.
        EXPECT_EQ(row["same_image_as"], row["strategy"] == "hbig" ? "(reference)" : "hbig") << row.dump();
        if (row["kind"] == "lights") {
            EXPECT_GT(row["candidates_per_point"].get<double>(), 0.0) << row.dump();
        }
    }
    EXPECT_EQ(counts["lights"], (std::set<std::uint32_t>{256, 1024}));
    EXPECT_EQ(counts["decals"], (std::set<std::uint32_t>{256}));
}

TEST(BenchStudies, DynamicRebuildsEveryStructureEveryFrameAsAFreshBuildWould)
{
    const auto dir = scratch_dir("bench_dynamic");
    const nlohmann::json j = run_study("dynamic", dir);  // exits 1 if a rebuilt HBIG differs from a fresh build
    std::map<std::string, std::set<int>> frames;
    std::set<std::uint32_t> counts;
    for (const auto& row : j["rows"]) {
        const std::string s = row["strategy"].get<std::string>();
        frames[row["kind"].get<std::string>() + " " + (s == "hbig" ? s + " " + row["builder"].get<std::string>() : s)].insert(row["frame"].get<int>());
        EXPECT_GT(row["rebuild_ms"].get<double>(), 0.0) << row.dump();
        EXPECT_GT(row["entries"].get<std::size_t>(), 0u) << row.dump();
        EXPECT_EQ(row["hbig_as_fresh"], true) << row.dump();
        if (row["kind"] == "meshes") continue;  // the Embree scene's updates: no render of their own
        counts.insert(row["count"].get<std::uint32_t>());
        EXPECT_GT(row["render_ms"].get<double>(), 0.0) << row.dump();
    }
    EXPECT_EQ(counts, (std::set<std::uint32_t>{256, 1024}));  // --quick
    for (const char* kind : {"lights", "decals"})
        for (const char* s : {"hbig cpu", "grid:32", "embree"})
            EXPECT_EQ(frames[std::string(kind) + " " + s], (std::set<int>{0, 1, 2})) << kind << " " << s;
    // The deformed meshes, updated three ways and traced after two of them, frame after frame.
    for (const char* s : {"rebuild", "fresh", "refit", "trace", "trace refit"})
        EXPECT_EQ(frames[std::string("meshes ") + s], (std::set<int>{1, 2, 3})) << s;
    bool sets_ratio = false;
    for (const auto& r : j["ratios"]) sets_ratio = sets_ratio || r.dump().find("sampler + decal set") != std::string::npos;
    EXPECT_TRUE(sets_ratio) << j["ratios"].dump();
    EXPECT_FALSE(j["ratios"].empty());
    EXPECT_TRUE(std::filesystem::exists(dir / "dynamic_rebuild.png") || std::system("command -v gnuplot > /dev/null") != 0);
}

}  // namespace
}  // namespace hbig::test
