#include "golden_util.h"

#include "tracer_util.h"

#include "util/atomic_file.h"
#include "output/exr_output.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

namespace hbig::test {
namespace {

void save(const RenderImage& img, const std::filesystem::path& file)
{
    AtomicOutput out(file);
    write_exr(out, img, ExrLayers{false, false, false, false}, {});
}

/// The beauty RGBA of an EXR, 4 floats per pixel.
std::vector<float> beauty(const ExrImage& e)
{
    std::vector<float> v(std::size_t(e.width) * std::size_t(e.height) * 4);
    for (int j = 0; j < e.height; ++j)
        for (int i = 0; i < e.width; ++i)
            for (int c = 0; c < 4; ++c)
                v[(std::size_t(j) * std::size_t(e.width) + std::size_t(i)) * 4 + std::size_t(c)] =
                    e.at(i, j, std::string(1, "RGBA"[c]));
    return v;
}

/// Writes render, reference and |difference| into a fresh folder.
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

}  // namespace

bool regenerate_golden() { return std::getenv("HBIG_REGENERATE_GOLDEN") != nullptr; }

void compare_same_build(const RenderImage& render, const std::filesystem::path& golden_dir, const std::string& name)
{
    const std::filesystem::path file = golden_dir / (name + ".exr");
    if (regenerate_golden()) {
        std::filesystem::create_directories(golden_dir);
        save(render, file);
        GTEST_SKIP() << "regenerated " << file;
    }
    ASSERT_TRUE(std::filesystem::exists(file)) << file << " missing; see the regeneration command in golden_util.h";
    const ExrImage golden = read_exr(file.string());
    ASSERT_EQ(golden.width, render.bounds.width());
    ASSERT_EQ(golden.height, render.bounds.height());
    const std::vector<float> ref = beauty(golden);
    std::size_t failed = 0;
    float worst = 0;
    for (std::size_t p = 0; p < ref.size() / 4; ++p) {
        float d = 0;
        for (std::size_t c = 0; c < 3; ++c)
            d = std::max(d, std::fabs(render.rgba[p * 4 + c] - ref[p * 4 + c]) / std::max(1.0f, ref[p * 4 + c]));
        failed += d > 0.004f ? 1 : 0;
        worst = std::max(worst, d);
    }
    const bool ok = failed <= ref.size() / 4 / 50 && worst <= 0.012f;
    EXPECT_TRUE(ok) << failed << " pixels above 0.004, worst " << worst;
    if (!ok) write_failure_images(render, ref, name);
}

void compare_statistical(const std::function<RenderImage(std::uint64_t seed)>& render_seed,
                         const std::function<RenderImage()>& reference_render, const std::filesystem::path& golden_dir,
                         const std::string& name, int size, int block, int seeds)
{
    const std::filesystem::path file = golden_dir / (name + ".exr");
    if (regenerate_golden()) {
        std::filesystem::create_directories(golden_dir);
        save(reference_render(), file);
        GTEST_SKIP() << "regenerated " << file;
    }
    ASSERT_TRUE(std::filesystem::exists(file)) << file << " missing; see the regeneration command in golden_util.h";
    const std::vector<float> ref = beauty(read_exr(file.string()));
    ASSERT_EQ(ref.size(), std::size_t(size) * std::size_t(size) * 4);
    const int per_row = size / block, blocks = per_row * per_row;
    // Block means of the luminance-like sum R + G + B, per seed.
    std::vector<double> means(std::size_t(blocks) * std::size_t(seeds), 0.0), reference(std::size_t(blocks), 0.0);
    RenderImage last;
    for (int s = 0; s < seeds; ++s) {
        last = render_seed(std::uint64_t(s) + 1);
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                const std::size_t p = std::size_t(y) * std::size_t(size) + std::size_t(x);
                const std::size_t b = std::size_t(y / block) * std::size_t(per_row) + std::size_t(x / block);
                for (std::size_t c = 0; c < 3; ++c) {
                    means[b * std::size_t(seeds) + std::size_t(s)] += last.rgba[p * 4 + c] / (block * block);
                    if (s == 0) reference[b] += ref[p * 4 + c] / (block * block);
                }
            }
    }
    int outliers = 0;
    double worst = 0;
    for (std::size_t b = 0; b < std::size_t(blocks); ++b) {
        double m = 0, v = 0;
        for (int s = 0; s < seeds; ++s) m += means[b * std::size_t(seeds) + std::size_t(s)] / seeds;
        for (int s = 0; s < seeds; ++s) v += std::pow(means[b * std::size_t(seeds) + std::size_t(s)] - m, 2) / (seeds - 1);
        const double se = std::sqrt(v / seeds + 1e-8 + std::pow(2e-3 * reference[b], 2));
        const double z = std::fabs(m - reference[b]) / se;
        outliers += z > 4.0 ? 1 : 0;
        worst = std::max(worst, z);
    }
    const bool ok = outliers <= blocks / 20 && worst < 8.0;
    EXPECT_TRUE(ok) << outliers << " of " << blocks << " blocks beyond 4 standard errors, worst " << worst;
    if (!ok) write_failure_images(last, ref, name + "_statistical");
}

}  // namespace hbig::test
