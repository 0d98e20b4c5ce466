// Golden images of a decal scene (DESIGN.md §11, both tiers of
// tests/tracer/golden_util.h): the Cornell box with 300 scattered decals,
// lights and decals through the HBIG. Regenerate the references with
//     HBIG_REGENERATE_GOLDEN=1 build/release/tests/decal/decal_golden_test
// which writes tests/decal/golden/*.exr.
#include "decal_util.h"
#include "golden_util.h"
#include "tracer_util.h"

#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

const std::filesystem::path kGoldenDir = std::filesystem::path(HBIG_SOURCE_DIR) / "tests" / "decal" / "golden";
const std::filesystem::path kCornell = std::filesystem::path(HBIG_SOURCE_DIR) / "scenes" / "cornell" / "cornell.glb";

/// The Cornell box with 300 decals (fixed seed), written once per test.
std::filesystem::path decal_scene()
{
    const std::filesystem::path file = fresh_dir() / "cornell_decals.glb";
    tinygltf::Model model = load_gltf_model(kCornell);
    scatter_decals(model, load_scene(kCornell), 300, 5);
    write_gltf_model(model, file);
    return file;
}

DecalRenderRequest request(int size, int spp, std::uint64_t seed)
{
    DecalRenderRequest r;
    r.lights = r.decals = "hbig";
    r.size = size;
    r.spp = spp;
    r.jitter = true;
    r.max_depth = 2;
    r.seed = seed;
    return r;
}

TEST(DecalGolden, SameBuild)
{
    const std::filesystem::path scene = decal_scene();
    const RenderImage img = render_decals(scene, request(48, 4, 0));
    ASSERT_FALSE(img.decals.empty());
    double applied = 0;
    for (float d : img.decals) applied += d;
    EXPECT_GT(applied, 0.0) << "no decal visible: the golden would not test decals";
    compare_same_build(img, kGoldenDir, "cornell_decals_48_4spp");
}

TEST(DecalGolden, StatisticalAgainstHighSppReference)
{
    const std::filesystem::path scene = decal_scene();
    compare_statistical([&](std::uint64_t seed) { return render_decals(scene, request(32, 16, seed)); },
                        [&] { return render_decals(scene, request(32, 1024, 1000)); }, kGoldenDir,
                        "cornell_decals_32_reference", 32);
}

}  // namespace
}  // namespace hbig::test
