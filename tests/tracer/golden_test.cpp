// Golden images (DESIGN.md §11), two tiers:
//  1. same build and seed against a committed EXR, OIIO-style thresholds:
//     fail when more than 2% of the pixels differ by more than 0.004, or any
//     by more than 0.012 (relative to max(1, reference));
//  2. statistical: six independent low-spp renders against a committed
//     high-spp reference, per 4x4 block: honest noise passes, bias fails.
// A failure writes the render, the reference and a diff image next to the
// test's temporary folder. Regenerate the references (after an intended
// change of the images) with
//     HBIG_REGENERATE_GOLDEN=1 build/tracer/tests/tracer/tracer_golden_test
// which writes tests/tracer/golden/*.exr.
#include "tracer_test_util.h"

#include "output/exr_output.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

namespace hbig::test {
namespace {

const std::filesystem::path kGoldenDir = std::filesystem::path(HBIG_SOURCE_DIR) / "tests" / "tracer" / "golden";
const std::filesystem::path kCornell = std::filesystem::path(HBIG_SOURCE_DIR) / "scenes" / "cornell" / "cornell.glb";

bool regenerate() { return std::getenv("HBIG_REGENERATE_GOLDEN") != nullptr; }

void save(const RenderImage& img, const std::filesystem::path& file)
{
    AtomicOutput out(file);
    write_exr(out, img, ExrLayers{false, false, false, false}, {});
}

/// The beauty RGB of an EXR as a RenderImage-shaped array (4 per pixel).
std::vector<float> beauty(const ExrImage& e)
{
    std::vector<float> v(std::size_t(e.width) * std::size_t(e.height) * 4);
    for (int j = 0; j < e.height; ++j)
        for (int i = 0; i < e.width; ++i)
            for (int c = 0; c < 4; ++c) v[(std::size_t(j) * std::size_t(e.width) + std::size_t(i)) * 4 + std::size_t(c)] = e.at(i, j, std::string(1, "RGBA"[c]));
    return v;
}

/// Writes render, reference and |difference| beside the test's folder.
void write_failure_images(const RenderImage& render, const std::vector<float>& reference, const std::string& name)
{
    const std::filesystem::path dir = fresh_dir();
    save(render, dir / (name + "_render.exr"));
    RenderImage ref = render, diff = render;
    ref.rgba = reference;
    for (std::size_t i = 0; i < diff.rgba.size(); ++i) diff.rgba[i] = std::fabs(render.rgba[i] - reference[i]);
    save(ref, dir / (name + "_reference.exr"));
    save(diff, dir / (name + "_diff.exr"));
    ADD_FAILURE() << "images written to " << dir;
}

/// Tier 1: thresholds as OIIO's idiff -fail 0.004 -failpercent 2 -hardfail 0.012.
void compare_same_build(const RenderImage& render, const std::string& name)
{
    const std::filesystem::path file = kGoldenDir / (name + ".exr");
    if (regenerate()) {
        std::filesystem::create_directories(kGoldenDir);
        save(render, file);
        GTEST_SKIP() << "regenerated " << file;
    }
    ASSERT_TRUE(std::filesystem::exists(file)) << file << " missing; see the regeneration command in golden_test.cpp";
    const ExrImage golden = read_exr(file.string());
    ASSERT_EQ(golden.width, render.bounds.width());
    ASSERT_EQ(golden.height, render.bounds.height());
    const std::vector<float> ref = beauty(golden);
    std::size_t failed = 0;
    float worst = 0;
    for (std::size_t p = 0; p < ref.size() / 4; ++p) {
        float d = 0;
        for (std::size_t c = 0; c < 3; ++c) d = std::max(d, std::fabs(render.rgba[p * 4 + c] - ref[p * 4 + c]) / std::max(1.0f, ref[p * 4 + c]));
        failed += d > 0.004f ? 1 : 0;
        worst = std::max(worst, d);
    }
    const bool ok = failed <= ref.size() / 4 / 50 && worst <= 0.012f;
    EXPECT_TRUE(ok) << failed << " pixels above 0.004, worst " << worst;
    if (!ok) write_failure_images(render, ref, name);
}

RenderRequest cornell_request(int size, int spp, std::uint64_t seed)
{
    RenderRequest r;
    r.strategy = "hbig";
    r.settings.width = r.settings.height = size;
    r.settings.spp = spp;
    r.settings.seed = seed;
    r.settings.integrator.max_depth = 5;
    return r;
}

TEST(GoldenSameBuild, Cornell)
{
    compare_same_build(render_file(kCornell, cornell_request(64, 16, 0)), "cornell_64_16spp");
}

TEST(GoldenSameBuild, CornellWith2048Lights)
{
    const std::filesystem::path dir = fresh_dir();
    tinygltf::Model model = load_gltf_model(kCornell);
    scatter_lights(model, load_scene(kCornell), 2048, 11, 24.0f, 5.0f / 256.0f);
    write_gltf_model(model, dir / "many.glb");
    RenderRequest r = cornell_request(48, 8, 3);
    r.settings.integrator.max_depth = 1;
    r.sort_on = r.hierarchy_on = true;
    compare_same_build(render_file(dir / "many.glb", r), "cornell_2048_lights_48_8spp");
}

TEST(GoldenStatistical, CornellAgainstHighSppReference)
{
    constexpr int kSize = 32, kBlock = 4, kSeeds = 6, kSpp = 16, kReferenceSpp = 4096;
    const std::filesystem::path file = kGoldenDir / "cornell_32_reference.exr";
    if (regenerate()) {
        std::filesystem::create_directories(kGoldenDir);
        save(render_file(kCornell, cornell_request(kSize, kReferenceSpp, 1000)), file);
        GTEST_SKIP() << "regenerated " << file;
    }
    ASSERT_TRUE(std::filesystem::exists(file)) << file << " missing; see the regeneration command in golden_test.cpp";
    const std::vector<float> ref = beauty(read_exr(file.string()));
    constexpr int kBlocks = (kSize / kBlock) * (kSize / kBlock);
    // Block means of the luminance-like sum R + G + B, per seed.
    std::vector<double> means(std::size_t(kBlocks) * kSeeds, 0.0), reference(kBlocks, 0.0);
    RenderImage last;
    for (int s = 0; s < kSeeds; ++s) {
        last = render_file(kCornell, cornell_request(kSize, kSpp, std::uint64_t(s) + 1));
        for (int y = 0; y < kSize; ++y)
            for (int x = 0; x < kSize; ++x) {
                const std::size_t p = std::size_t(y) * kSize + std::size_t(x), b = std::size_t(y / kBlock) * (kSize / kBlock) + std::size_t(x / kBlock);
                for (std::size_t c = 0; c < 3; ++c) {
                    means[b * kSeeds + std::size_t(s)] += last.rgba[p * 4 + c] / (kBlock * kBlock);
                    if (s == 0) reference[b] += ref[p * 4 + c] / (kBlock * kBlock);
                }
            }
    }
    int outliers = 0;
    double worst = 0;
    for (int b = 0; b < kBlocks; ++b) {
        double m = 0, v = 0;
        for (int s = 0; s < kSeeds; ++s) m += means[std::size_t(b) * kSeeds + std::size_t(s)] / kSeeds;
        for (int s = 0; s < kSeeds; ++s) v += std::pow(means[std::size_t(b) * kSeeds + std::size_t(s)] - m, 2) / (kSeeds - 1);
        const double se = std::sqrt(v / kSeeds + 1e-8 + std::pow(2e-3 * reference[std::size_t(b)], 2));
        const double z = std::fabs(m - reference[std::size_t(b)]) / se;
        outliers += z > 4.0 ? 1 : 0;
        worst = std::max(worst, z);
    }
    const bool ok = outliers <= kBlocks / 20 && worst < 8.0;
    EXPECT_TRUE(ok) << outliers << " of " << kBlocks << " blocks beyond 4 standard errors, worst " << worst;
    if (!ok) write_failure_images(last, ref, "cornell_statistical");
}

}  // namespace
}  // namespace hbig::test
