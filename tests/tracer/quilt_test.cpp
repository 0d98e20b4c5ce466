// Multi-view quilts (--views CxR --view-offset D) and the forward-shading
// switches of the multi-view context (--shadows off, --shade-candidates),
// DESIGN.md §7: every view is the image of its own shifted camera, all views
// share one lookup build, and shading every candidate changes the time only.
#include "tracer_util.h"
#include "lookup/registry.h"

#include "embree/embree.h"
#include "output/exr_output.h"
#include "render/camera.h"
#include "lights/light_set.h"
#include "scene/gltf_loader.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

namespace hbig::test {
namespace {

constexpr int kViewW = 20, kViewH = 14, kCols = 3, kRows = 2;
constexpr float kOffset = 0.35f;

struct Fixture {
    Scene scene;
    EmbreeDevice device{2};
    SceneGeometry geometry;
    std::unique_ptr<LightSampler> lights;  ///< --light-sampling all over the strategy
    Fixture(const std::filesystem::path& file, const std::string& strategy)
        : scene(load_scene(file)), geometry(scene, device), lights(make_light_sampler(scene, inputs(strategy)))
    {
    }
    static LightSamplerInputs inputs(const std::string& strategy)
    {
        LightSamplerInputs in;
        in.choice.sampler = "all";
        in.lookup = strategy;
        in.options = cpu_options();
        in.cutoff = 5.0f / 256.0f;
        in.threads = 2;
        return in;
    }
    static LookupOptions cpu_options()
    {
        LookupOptions lo;
        lo.backend = Backend::Cpu;
        lo.hbig.sort = lo.hbig.hierarchy = Toggle::On;
        return lo;
    }
};

/// A job of views of w x h (one view until the caller says otherwise).
RenderJob direct_job(int w, int h)
{
    RenderJob s;
    s.frame.width = w;
    s.frame.height = h;
    s.frame.spp = 1;
    s.frame.jitter = false;  // camera rays through pixel centres; depth 0 draws no other random number
    s.integrator.max_depth = 0;
    s.threads = 2;
    return s;
}

TEST(Quilt, EveryViewIsTheImageOfItsShiftedCamera)
{
    const auto dir = fresh_dir();
    const Fixture f(many_lights_scene(dir), "hbig");
    const Camera& base = f.scene.cameras.at(0);
    RenderJob s = direct_job(kViewW, kViewH);
    s.frame.view_cols = kCols;
    s.frame.view_rows = kRows;
    const std::vector<PerspectiveCamera> views = quilt_cameras(base, kViewW, kViewH, kCols, kRows, kOffset);
    ASSERT_EQ(views.size(), std::size_t(kCols * kRows));
    RenderCounters counters;
    const RenderImage quilt = render_image(f.scene, f.geometry, {f.lights.get(), nullptr}, views, s, counters);
    EXPECT_EQ(counters.camera_rays, std::uint64_t(kViewW * kCols * kViewH * kRows));

    bool views_differ = false;
    for (int r = 0; r < kRows; ++r)
        for (int c = 0; c < kCols; ++c) {
            // The camera this view must have: moved along its own right and up axes.
            Camera moved = base;
            const glm::vec3 shift((float(c) - 1.0f) * kOffset, (0.5f - float(r)) * kOffset, 0.0f);
            moved.camera_to_world = glm::translate(base.camera_to_world, shift);
            const PerspectiveCamera cam(moved, kViewW, kViewH);
            RenderCounters single_counters;
            const RenderImage single =
                render_image(f.scene, f.geometry, {f.lights.get(), nullptr}, cam, direct_job(kViewW, kViewH), single_counters);
            for (int y = 0; y < kViewH; ++y)
                for (int x = 0; x < kViewW; ++x) {
                    const std::size_t q = std::size_t(r * kViewH + y) * std::size_t(kViewW * kCols) + std::size_t(c * kViewW + x);
                    const std::size_t p = std::size_t(y) * kViewW + std::size_t(x);
                    for (int k = 0; k < 4; ++k)
                        ASSERT_EQ(quilt.rgba[q * 4 + std::size_t(k)], single.rgba[p * 4 + std::size_t(k)])
                            << "view " << c << "," << r << " pixel " << x << "," << y;
                    ASSERT_EQ(quilt.depth[q], single.depth[p]);
                    ASSERT_EQ(quilt.in_range[q], single.in_range[p]);
                    // The first view's pixels against the same pixel of the centre-most camera.
                    if (c != 1 && quilt.rgba[q * 4] != quilt.rgba[(q - std::size_t((c - 1) * kViewW)) * 4]) views_differ = true;
                }
        }
    EXPECT_TRUE(views_differ) << "the offset must move the cameras";
}

TEST(Quilt, ZeroOffsetRepeatsOneView)
{
    const auto dir = fresh_dir();
    const Fixture f(many_lights_scene(dir), "grid:16");
    RenderJob s = direct_job(kViewW, kViewH);
    s.frame.view_cols = s.frame.view_rows = 2;
    const std::vector<PerspectiveCamera> views = quilt_cameras(f.scene.cameras.at(0), kViewW, kViewH, 2, 2, 0.0f);
    RenderCounters counters;
    const RenderImage quilt = render_image(f.scene, f.geometry, {f.lights.get(), nullptr}, views, s, counters);
    for (int y = 0; y < kViewH; ++y)
        for (int x = 0; x < kViewW; ++x) {
            const auto at = [&](int vx, int vy) {
                return quilt.rgba[(std::size_t(vy * kViewH + y) * std::size_t(2 * kViewW) + std::size_t(vx * kViewW + x)) * 4];
            };
            ASSERT_EQ(at(0, 0), at(1, 0));
            ASSERT_EQ(at(0, 0), at(0, 1));
            ASSERT_EQ(at(0, 0), at(1, 1));
        }
}

TEST(ForwardShading, ShadingEveryCandidateGivesTheSameImageForEveryStrategy)
{
    const auto dir = fresh_dir();
    const auto file = many_lights_scene(dir);
    RenderRequest r;
    const RenderJob direct = direct_job(32, 32);
    r.frame = direct.frame;
    r.integrator = direct.integrator;
    r.threads = direct.threads;
    r.frame.spp = 2;
    r.frame.jitter = true;
    r.integrator.max_depth = 1;
    r.sort_on = r.hierarchy_on = true;
    r.strategy = "brute";
    const RenderImage in_range_only = render_file(file, r);
    r.sampling.shade_candidates = true;
    for (const std::string& s : studied_strategies(EntryUse::Lights, /*exact_only=*/true)) {
        r.strategy = s;
        expect_same_image(render_file(file, r), in_range_only, s + " shading every candidate");
    }
    // The candidates counted are the lookup's (grid:16 reports many more than it shades to effect).
    r.strategy = "grid:16";
    const RenderImage grid = render_file(file, r);
    double grid_candidates = 0, exact_candidates = 0;
    for (std::size_t i = 0; i < grid.candidates.size(); ++i) {
        grid_candidates += grid.candidates[i];
        exact_candidates += in_range_only.candidates[i];
    }
    EXPECT_GT(grid_candidates, 1.5 * exact_candidates);
    r.sampling.sampler = "one";
    r.sampling.shade_candidates = false;
    r.strategy = "brute";
    const RenderImage one = render_file(file, r);
    r.sampling.shade_candidates = true;
    r.strategy = "hbig";
    expect_same_image(render_file(file, r), one, "hbig shading every candidate, one light sampled");
}

TEST(ForwardShading, NoShadowsLetsEveryLightThrough)
{
    const auto dir = fresh_dir();
    const auto file = many_lights_scene(dir);
    const Fixture f(file, "hbig");
    RenderJob s = direct_job(24, 24);
    RenderCounters shadowed_counters, open_counters;
    const PerspectiveCamera cam(f.scene.cameras.at(0), 24, 24);
    const RenderImage shadowed = render_image(f.scene, f.geometry, {f.lights.get(), nullptr}, cam, s, shadowed_counters);
    s.integrator.shadows = false;
    const RenderImage open = render_image(f.scene, f.geometry, {f.lights.get(), nullptr}, cam, s, open_counters);
    EXPECT_GT(shadowed_counters.paths.shadow_rays, 0u);
    EXPECT_EQ(open_counters.paths.shadow_rays, 0u);
    // Occlusion only removes light: never darker without shadows, brighter somewhere.
    double gained = 0;
    for (std::size_t i = 0; i < open.rgba.size(); i += 4)
        for (int c = 0; c < 3; ++c) {
            ASSERT_GE(open.rgba[i + std::size_t(c)], shadowed.rgba[i + std::size_t(c)] * (1.0f - 1e-5f)) << "pixel " << i / 4;
            gained += open.rgba[i + std::size_t(c)] - shadowed.rgba[i + std::size_t(c)];
        }
    EXPECT_GT(gained, 0.0);
}

TEST(QuiltCli, WritesTheQuiltWithItsMetadata)
{
    const auto dir = fresh_dir();
    const auto file = many_lights_scene(dir);
    const std::string out = (dir / "quilt.exr").string(), stats = (dir / "quilt.json").string();
    std::string err;
    ASSERT_EQ(run_hbig("render " + file.string() + " -o " + out + " --res 16x12 --views 4x2 --view-offset 0.2 --spp 1 --max-depth 0 " +
                           "--shadows off --light-sampling all --shade-candidates --build cpu --quiet --stats " + stats,
                       &err),
              0)
        << err;
    const ExrImage img = read_exr(out);
    EXPECT_EQ(img.width, 64);
    EXPECT_EQ(img.height, 24);
    EXPECT_EQ(img.full_width, 64);
    std::string bad;
    EXPECT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "bad.exr").string() + " --views 0x2", &bad), 2);
    EXPECT_NE(bad.find("--views"), std::string::npos) << bad;
    EXPECT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "bad.exr").string() + " --res 4096x4096 --views 17x1", &bad), 2);
    EXPECT_NE(bad.find("quilt"), std::string::npos) << bad;
    EXPECT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "bad.exr").string() + " --view-offset nan", &bad), 2);
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.exr"));
}

}  // namespace
}  // namespace hbig::test
