// Stochastic light culling (lights/sampler_slc.cpp, `--light-sampling slc`
// and `slc-one`, the default): unbiased against the exact no-cutoff sum over
// seeds (a broken weight fails it), every ranged light kept as `all` keeps
// it, the image a pure function of (scene, options, seed) whatever the exact
// strategy, thread count or crop, the automatic tau, and what the EXR and
// --stats record.
#include "tracer_util.h"

#include "lights/light.h"
#include "lights/sampler_registry.h"
#include "output/exr_output.h"
#include "output/render_stats.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

namespace hbig::test {
namespace {

const std::filesystem::path kCornell = std::filesystem::path(HBIG_SOURCE_DIR) / "scenes" / "cornell" / "cornell.glb";

/// The mean and standard error of the image means of seeds 1..seeds.
struct SeedMean {
    double mean = 0, se = 0;
};
SeedMean over_seeds(const std::filesystem::path& scene, RenderRequest r, int seeds)
{
    std::vector<double> means;
    for (int s = 1; s <= seeds; ++s) {
        r.frame.seed = std::uint64_t(s);
        means.push_back(mean_red(render_file(scene, r)));
    }
    SeedMean m;
    for (const double x : means) m.mean += x;
    m.mean /= double(seeds);
    double var = 0;
    for (const double x : means) var += (x - m.mean) * (x - m.mean);
    m.se = std::sqrt(var / double(seeds - 1) / double(seeds));
    return m;
}

TEST(StochasticCulling, MeanOverSeedsIsTheExactSum)
{
    // 600 lights without range over a plane, direct light at the pixel
    // centres: the exact sum is every light at every point (--light-cutoff
    // 0). Each seed draws new radii; the mean over seeds must be that sum
    // within 5 standard errors, for both samplers, at a tau that culls
    // hard (most of the light comes from beyond the xi = 1 radius). The
    // deterministic cutoff at the same tau is far darker: what a lost
    // weight 1 / P(d) would give.
    const auto dir = fresh_dir();
    const auto scene = lit_plane(dir, 600);
    RenderRequest r = plane_request();
    r.frame.spp = 4;
    const double exact = mean_red(render_file(scene, r));
    r.cutoff = 4.0f * kDefaultLightCutoff;
    const double cut = mean_red(render_file(scene, r));
    EXPECT_LT(cut, 0.9 * exact) << "the scene must need the lights beyond the cutoff";
    for (const char* sampler : {"slc", "slc-one"}) {
        r.sampling.sampler = sampler;
        const SeedMean m = over_seeds(scene, r, 32);
        std::cout << sampler << ": mean " << m.mean << " +- " << m.se << " against " << exact << " (cut off: " << cut << ")\n";
        EXPECT_NEAR(m.mean, exact, 5.0 * m.se) << sampler;
        EXPECT_LT(m.se, 0.006 * exact) << sampler << ": the test must be sharp enough to see a 3% bias";
    }
}

TEST(StochasticCulling, PixelsConvergeToTheExactImage)
{
    // Not only the mean: each pixel's error falls with the samples like an
    // unbiased estimator's (1/sqrt(spp)), and it is below the light BVH's
    // at the same draws.
    const auto dir = fresh_dir();
    const auto scene = lit_plane(dir, 600);
    RenderRequest r = plane_request();
    const RenderImage exact = render_file(scene, r);
    r.cutoff = std::nullopt;  // the sampler's own tau
    r.sampling.sampler = "slc-one";
    std::vector<double> errors;
    for (int spp : {2, 8, 32}) {
        r.frame.spp = spp;
        errors.push_back(rmse(render_file(scene, r), exact));
    }
    std::cout << "slc-one RMSE at 2, 8, 32 spp: " << errors[0] << ", " << errors[1] << ", " << errors[2] << "\n";
    for (int k = 0; k < 2; ++k) {
        EXPECT_LT(errors[k + 1], 0.65 * errors[k]);
        EXPECT_GT(errors[k + 1], 0.35 * errors[k]);
    }
    RenderRequest b = r;
    b.frame.spp = 8;
    b.sampling = {"bvh", 8, false};
    r.frame.spp = 8;
    r.sampling.samples = 8;
    EXPECT_LT(rmse(render_file(scene, r), exact), rmse(render_file(scene, b), exact));
}

TEST(StochasticCulling, RangedLightsRenderAsAll)
{
    // Every light ranged: nothing to cull, no pass rebuilt, and the image
    // is `all`'s bit for bit (each light in range taken for sure).
    const auto dir = fresh_dir();
    ranged_lights_scene(dir);
    RenderRequest r;
    r.frame.width = r.frame.height = 24;
    r.frame.spp = 3;
    r.integrator.max_depth = 1;
    r.strategy = "hbig";
    const RenderImage all = render_file(dir / "ranged.glb", r);
    for (const char* sampler : {"slc", "slc-one"}) {
        r.sampling.sampler = sampler;
        r.cutoff = std::nullopt;
        const RenderResult result = render(render_job(dir / "ranged.glb", r));
        expect_same_image(result.image, all, sampler);
        EXPECT_EQ(result.counters.light_passes, 0u) << sampler;
        EXPECT_TRUE(result.unbiased) << sampler;
    }
}

TEST(StochasticCulling, NoCutoffTakesEveryLightForSure)
{
    // tau 0: no culling, every light without range everywhere: `all` with
    // --light-cutoff 0, bit for bit, and no pass.
    const auto dir = fresh_dir();
    const auto scene = lit_plane(dir, 100);
    RenderRequest r = plane_request();
    r.frame.spp = 2;
    r.frame.jitter = true;
    const RenderImage all = render_file(scene, r);
    r.sampling.sampler = "slc-one";
    const RenderResult result = render(render_job(scene, r));
    expect_same_image(result.image, all, "slc-one, --light-cutoff 0");
    EXPECT_EQ(result.counters.light_passes, 0u);
}

TEST(StochasticCulling, ImageIsTheSameForEveryExactStrategyThreadCountAndCrop)
{
    const auto dir = fresh_dir();
    const auto scene = many_lights_scene(dir);
    RenderRequest r;
    r.frame.width = 40;
    r.frame.height = 30;
    r.frame.spp = 3;
    r.frame.seed = 7;
    r.integrator.max_depth = 1;
    r.sampling = {"slc-one", std::nullopt, false};
    r.cutoff = std::nullopt;
    r.strategy = "hbig";
    r.threads = 2;
    const RenderResult base = render(render_job(scene, r));
    EXPECT_EQ(base.counters.light_passes, 3u);
    EXPECT_GT(base.light_cutoff, 0.0f);
    EXPECT_GT(base.counters.paths.in_range, 0u);
    for (const std::string& spec : studied_strategies(EntryUse::Lights, /*exact_only=*/true)) {
        r.strategy = spec;
        expect_same_image(render_file(scene, r), base.image, spec);
    }
    r.strategy = "hbig";
    r.threads = 1;
    expect_same_image(render_file(scene, r), base.image, "one thread");
    // A crop renders the same pixels as the whole frame.
    r.threads = 2;
    r.frame.window = {5, 29, 3, 21};
    const RenderImage crop = render_file(scene, r);
    ASSERT_EQ(crop.bounds.width(), 24);
    for (int y = 3; y < 21; ++y)
        for (int x = 5; x < 29; ++x)
            for (int c = 0; c < 4; ++c)
                ASSERT_EQ(crop.rgba[(std::size_t(y - 3) * 24 + std::size_t(x - 5)) * 4 + std::size_t(c)],
                          base.image.rgba[(std::size_t(y) * 40 + std::size_t(x)) * 4 + std::size_t(c)])
                    << x << "," << y;
    // Another seed: other radii, another image.
    r.frame.window = {};
    r.frame.seed = 8;
    EXPECT_NE(render_file(scene, r).rgba, base.image.rgba);
}

TEST(StochasticCulling, AutomaticTauIsExactForFewLightsAndCullsMany)
{
    const auto dir = fresh_dir();
    RenderRequest r = plane_request();
    r.cutoff = std::nullopt;
    r.sampling = {"slc-one", std::nullopt, false};
    // 40 lights: no more than the lights a point aims to find: every one taken.
    const RenderResult few = render(render_job(lit_plane(dir, 40), r));
    EXPECT_EQ(few.light_cutoff, 0.0f);
    EXPECT_EQ(few.counters.light_passes, 0u);
    // 600: a tau whose points find about 48 in range.
    const RenderResult many = render(render_job(lit_plane(dir, 600), r));
    EXPECT_GT(many.light_cutoff, 0.0f);
    EXPECT_EQ(many.counters.light_passes, 1u);
    const double in_range = many.per_shading_point(many.counters.paths.in_range);
    EXPECT_GT(in_range, 16.0);
    EXPECT_LT(in_range, 144.0);
}

TEST(StochasticCulling, TheExrAndStatsSayWhetherTheImageIsUnbiased)
{
    const auto dir = fresh_dir();
    const auto scene = many_lights_scene(dir);
    RenderRequest r;
    r.frame.width = r.frame.height = 16;
    r.frame.spp = 1;
    r.sampling = LightSamplingChoice{};
    r.cutoff = std::nullopt;
    RenderJob job = render_job(scene, r);
    const RenderResult unbiased = render(job);
    const auto string_of = [](const ExrMetadata& meta, const std::string& key) {
        for (const auto& [k, v] : meta.strings)
            if (k == key) return v;
        return std::string("(missing)");
    };
    EXPECT_TRUE(unbiased.unbiased);
    EXPECT_EQ(string_of(render_metadata(job, unbiased), "hbig:estimator"), "unbiased");
    EXPECT_EQ(string_of(render_metadata(job, unbiased), "hbig:lightSampling"), kDefaultLightSampler);
    EXPECT_EQ(render_stats(job, unbiased)["unbiased"], true);
    EXPECT_EQ(render_stats(job, unbiased)["light_samples"], 8);
    EXPECT_GT(render_stats(job, unbiased)["time_ms"]["light_pass_builds"].get<double>(), 0.0);
    for (const std::string& w : unbiased.warnings) EXPECT_EQ(w.find("biased"), std::string::npos) << w;

    job.light_sampling.sampler = "all";
    const RenderResult biased = render(job);
    EXPECT_FALSE(biased.unbiased);
    EXPECT_NE(string_of(render_metadata(job, biased), "hbig:estimator").find("biased: --light-sampling all cuts the 2048 lights"),
              std::string::npos)
        << string_of(render_metadata(job, biased), "hbig:estimator");
    EXPECT_EQ(render_stats(job, biased)["unbiased"], false);
    int warned = 0;
    for (const std::string& w : biased.warnings) warned += w.find("the image is biased") != std::string::npos;
    EXPECT_EQ(warned, 1);
    // No cutoff: `all` is exact, and says so.
    job.lookups.light_cutoff = 0.0f;
    EXPECT_TRUE(render(job).unbiased);
    // Shadows off is a bias of its own, whatever the sampler.
    job.light_sampling.sampler = "slc-one";
    job.lookups.light_cutoff = std::nullopt;
    job.integrator.shadows = false;
    const RenderResult open = render(job);
    EXPECT_FALSE(open.unbiased);
    EXPECT_NE(open.bias.find("--shadows off"), std::string::npos) << open.bias;
}

TEST(StochasticCulling, CommandLineWarnsOnceForABiasedMode)
{
    const auto dir = fresh_dir();
    const auto scene = many_lights_scene(dir);
    std::string err;
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + (dir / "a.exr").string() + " --res 16x16 --spp 1 --light-sampling all", &err),
              0)
        << err;
    std::size_t warnings = 0;
    for (std::size_t at = err.find("the image is biased"); at != std::string::npos; at = err.find("the image is biased", at + 1))
        ++warnings;
    EXPECT_EQ(warnings, 1u) << err;
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + (dir / "b.exr").string() + " --res 16x16 --spp 1", &err), 0) << err;
    EXPECT_EQ(err.find("biased"), std::string::npos) << err;
}

}  // namespace
}  // namespace hbig::test
