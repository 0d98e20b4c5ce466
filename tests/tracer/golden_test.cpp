// Golden images of the Cornell box (DESIGN.md §11), both tiers of
// golden_util.h. Regenerate the references (after an intended change of the
// images) with
//     HBIG_REGENERATE_GOLDEN=1 build/tracer/tests/tracer/tracer_golden_test
// which writes tests/tracer/golden/*.exr.
#include "golden_util.h"
#include "tracer_util.h"

#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

const std::filesystem::path kGoldenDir = std::filesystem::path(HBIG_SOURCE_DIR) / "tests" / "tracer" / "golden";
const std::filesystem::path kCornell = std::filesystem::path(HBIG_SOURCE_DIR) / "scenes" / "cornell" / "cornell.glb";

RenderRequest cornell_request(int size, int spp, std::uint64_t seed)
{
    RenderRequest r;
    r.strategy = "hbig";
    r.frame.width = r.frame.height = size;
    r.frame.spp = spp;
    r.frame.seed = seed;
    r.integrator.max_depth = 5;
    return r;
}

TEST(GoldenSameBuild, Cornell)
{
    compare_same_build(render_file(kCornell, cornell_request(64, 16, 0)), kGoldenDir, "cornell_64_16spp");
}

TEST(GoldenSameBuild, CornellWith2048Lights)
{
    const std::filesystem::path dir = fresh_dir();
    tinygltf::Model model = load_gltf_model(kCornell);
    scatter_lights(model, load_scene(kCornell), 2048, 11, 24.0f, 5.0f / 256.0f);
    write_gltf_model(model, dir / "many.glb");
    RenderRequest r = cornell_request(48, 8, 3);
    r.integrator.max_depth = 1;
    r.sort_on = r.hierarchy_on = true;
    compare_same_build(render_file(dir / "many.glb", r), kGoldenDir, "cornell_2048_lights_48_8spp");
}

TEST(GoldenStatistical, CornellAgainstHighSppReference)
{
    compare_statistical([](std::uint64_t seed) { return render_file(kCornell, cornell_request(32, 16, seed)); },
                        [] { return render_file(kCornell, cornell_request(32, 4096, 1000)); }, kGoldenDir,
                        "cornell_32_reference", 32);
}

}  // namespace
}  // namespace hbig::test
