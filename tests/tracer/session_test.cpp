// The render session (render/session.h): one RenderJob renders the same
// image whether the session loads the scene, takes one loaded before, or
// renders entry sets built apart; jobs that cannot render are refused
// before anything loads; the result reports what was built and the metadata
// and --stats JSON are made from it (DESIGN.md §2, §7).
#include "tracer_util.h"

#include "lookup/registry.h"
#include "output/exr_output.h"
#include "output/render_stats.h"
#include "render/session.h"
#include "scene/gltf_loader.h"

#include <gtest/gtest.h>

#include <string>

namespace hbig::test {
namespace {

RenderJob small_job(const std::filesystem::path& file, const std::string& lights)
{
    RenderJob job;
    job.scene_file = file;
    job.frame.width = 24;
    job.frame.height = 20;
    job.frame.spp = 2;
    job.frame.seed = 5;
    job.integrator.max_depth = 2;
    job.threads = 2;
    job.lookups.lights = lights;
    job.lookups.options.backend = Backend::Cpu;
    return job;
}

/// The message of the Error that render(job) throws ("(none)" when none is).
std::string render_error(const RenderJob& job)
{
    try {
        render(job);
    } catch (const Error& e) {
        return e.what();
    }
    return "(none)";
}

TEST(Session, LoadedPreparedAndPrebuiltRendersAreTheSameImage)
{
    const auto dir = fresh_dir();
    const auto file = many_lights_scene(dir);
    RenderJob job = small_job(file, "hbig");
    const RenderResult loaded = render(job);
    EXPECT_GT(loaded.times.load, 0.0);
    EXPECT_EQ(loaded.lights_in_scene, 2049u);
    EXPECT_EQ(loaded.lights.strategy, "hbig");
    EXPECT_EQ(loaded.lights.entries + loaded.lights.culled, loaded.lights_in_scene);
    ASSERT_TRUE(loaded.lights.stats.has_value());
    EXPECT_GT(loaded.lights.stats->memory_bytes, 0u);
    EXPECT_EQ(loaded.decals.strategy, "none") << "no decals: no decal structure";
    EXPECT_FALSE(loaded.decals.stats.has_value());
    EXPECT_GT(loaded.counters.paths.shading_points, 0u);

    job.scene = PreparedScene::load(file, 2);
    const RenderResult prepared = render(job);
    expect_same_image(prepared.image, loaded.image, "a PreparedScene");
    EXPECT_EQ(prepared.times.load, 0.0) << "the load was not this render's";

    for (const std::string& spec : studied_strategies(EntryUse::Lights, /*exact_only=*/true)) {
        job.lookups.lights = spec;
        const EntrySets sets = build_entry_sets(job.scene->scene(), job.lookups, job.threads);
        const RenderResult prebuilt = render(job, sets);
        expect_same_image(prebuilt.image, loaded.image, "entry sets built apart, " + spec);
        EXPECT_EQ(prebuilt.counters.paths.in_range, loaded.counters.paths.in_range) << spec;
    }
}

TEST(Session, JobsThatCannotRenderAreRefusedBeforeLoading)
{
    RenderJob job = small_job("/nonexistent/never-loaded.glb", "hbig");
    job.lookups.lights = "embree-anyhit:4";
    try {
        validate(job);
        FAIL() << "a decal-only strategy for lights";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("--lights"), std::string::npos) << e.what();
        EXPECT_EQ(e.exit_status(), kExitInput);
    }
    // A bad spec is refused where it is written: a strategy is parsed once.
    EXPECT_THROW(job.lookups.lights = "grid:0", Error);
    EXPECT_THROW(job.lookups.decals = "nope", Error);
    job.lookups.lights = "hbig";
    job.lookups.decals = "hbig";
    job.lookups.decals = "grid:16";
    EXPECT_NO_THROW(validate(job));
    job.lookups.decals = std::nullopt;  // no decal structure at all
    EXPECT_NO_THROW(validate(job));
    job.frame.window = {0, 25, 0, 20};  // one pixel wider than the frame
    EXPECT_THROW(validate(job), Error);
    job.frame.window = {};
    job.frame.view_offset = INFINITY;
    EXPECT_THROW(validate(job), Error);
    job.frame.view_offset = 0.1f;
    EXPECT_NO_THROW(validate(job));
    // The file is only opened by render().
    const std::string missing = render_error(job);
    EXPECT_NE(missing.find("never-loaded.glb"), std::string::npos) << missing;
}

TEST(Session, UnknownCameraNamesTheScenesCameras)
{
    const auto dir = fresh_dir();
    RenderJob job = small_job(many_lights_scene(dir), "brute");
    job.camera = "nope";
    const std::string unknown = render_error(job);
    EXPECT_NE(unknown.find("no camera 'nope'"), std::string::npos) << unknown;
}

TEST(Session, MetadataAndStatsComeFromTheResult)
{
    const auto dir = fresh_dir();
    RenderJob job = small_job(many_lights_scene(dir), "grid:16");
    job.frame.view_cols = 2;
    job.light_sampling.sampler = "one";
    const RenderResult r = render(job);
    EXPECT_EQ(r.image.full_width, 48);
    const ExrMetadata meta = render_metadata(job, r);
    const auto string_of = [&](const std::string& key) {
        for (const auto& [k, v] : meta.strings)
            if (k == key) return v;
        return std::string("(missing)");
    };
    EXPECT_EQ(string_of("hbig:lights"), "grid:16");
    EXPECT_EQ(string_of("hbig:lightSampling"), "one");
    EXPECT_EQ(string_of("hbig:views"), "2x1");
    EXPECT_EQ(string_of("hbig:seed"), "5");
    EXPECT_EQ(string_of("hbig:decals"), "none");
    const nlohmann::json j = render_stats(job, r);
    EXPECT_EQ(j["strategy"], "grid:16");
    EXPECT_EQ(j["light_entries"], r.lights.entries);
    EXPECT_EQ(j["shading_points"], r.counters.paths.shading_points);
    EXPECT_EQ(j["width"], 48);
    EXPECT_DOUBLE_EQ(j["in_range_per_shading_point"].get<double>(), r.per_shading_point(r.counters.paths.in_range));
}

TEST(Session, ASceneWithNothingThatEmitsLightRendersWithAWarning)
{
    const auto dir = fresh_dir();
    const auto file = many_lights_scene(dir);
    RenderJob job = small_job(file, "hbig");
    const RenderResult lit = render(job);
    for (const std::string& w : lit.warnings) EXPECT_EQ(w.find("nothing emits light"), std::string::npos) << w;

    Scene dark = load_scene(file);
    dark.lights.clear();
    for (Material& m : dark.materials) m.emissive = glm::vec3(0.0f);
    job.scene = std::make_shared<const PreparedScene>(std::move(dark), 2);
    const RenderResult r = render(job);
    ASSERT_FALSE(r.warnings.empty());
    EXPECT_NE(r.warnings.back().find("nothing emits light"), std::string::npos) << r.warnings.back();
    EXPECT_EQ(r.lights.entries, 0u);
    EXPECT_FALSE(r.lights.stats.has_value()) << "no light: no lookup built";
    for (std::size_t i = 0; i < r.image.rgba.size(); i += 4) ASSERT_EQ(r.image.rgba[i], 0.0f);
}

}  // namespace
}  // namespace hbig::test
