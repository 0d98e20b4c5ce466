// The identity test (issue 5): every exact strategy renders bit-identical
// images of a plane with >= 10,000 decals in stacks of up to 8; the lossy
// embree-anyhit:4 differs exactly where more than 4 decals apply, and its
// DecalsDropped layer says how many it dropped (DESIGN.md §5, §7).
#include "decal_util.h"
#include "lookup/registry.h"

#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"

#include <gtest/gtest.h>

#include <random>

namespace hbig::test {
namespace {

constexpr std::uint32_t kDecals = 10240;
constexpr std::uint32_t kStack = 8;
constexpr int kSize = 64;

/// Axis-aligned decals (their oriented box is their world box, so "applies"
/// and "a box contains the point" agree), half transparent and of distinct
/// colours, so that any dropped decal changes the colour.
std::filesystem::path stacked_scene(const std::filesystem::path& dir)
{
    tinygltf::Model m = plane_model();
    const int tex = add_quadrant_texture(m);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    glm::vec2 centre(0.0f);
    for (std::uint32_t i = 0; i < kDecals; ++i) {
        if (i % kStack == 0) centre = glm::vec2(u(rng), u(rng)) * 11.0f - 5.5f;
        const glm::vec2 c = centre + (glm::vec2(u(rng), u(rng)) - 0.5f) * 0.06f;
        DecalNode d;
        d.name = "d" + std::to_string(i);
        d.transform = plane_decal(c.x, c.y, 0.04f + 0.08f * u(rng), 0.5f);
        d.color = glm::vec4(u(rng), u(rng), u(rng), 0.5f);
        d.texture = i % 2 ? tex : -1;
        d.order = int(u(rng) * 4.0f);
        add_decal_node(m, d);
    }
    write_gltf_model(m, dir / "stacks.glb");
    return dir / "stacks.glb";
}

RenderImage render_with(const std::filesystem::path& file, const std::string& decals, bool gpu = false, Toggle sort = Toggle::Auto)
{
    DecalRenderRequest r;
    r.size = kSize;
    r.decals = decals;
    r.gpu = gpu;
    r.sort = r.hierarchy = sort;
    return render_decals(file, r);
}

TEST(DecalIdentity, ExactStrategiesAreBitIdenticalAndAnyhitDiffersWhereMoreThanFourApply)
{
    const auto dir = fresh_dir();
    const auto file = stacked_scene(dir);
    const RenderImage brute = render_with(file, "brute");
    // Stacks deeper than 4 exist, and pixels with a few decals too.
    int deep = 0, shallow = 0, max_stack = 0;
    for (float n : brute.decals) {
        deep += n > 4.0f ? 1 : 0;
        shallow += n > 0.0f && n <= 4.0f ? 1 : 0;
        max_stack = std::max(max_stack, int(n));
    }
    EXPECT_GT(deep, 50);
    EXPECT_GT(shallow, 500);
    EXPECT_GT(max_stack, 5);

    struct Variant {
        std::string name;
        bool gpu;
        Toggle sort;
    };
    // Every exact decal strategy of the registry; the HBIG also unsorted and built on the GPU.
    std::vector<Variant> variants{{"hbig", false, Toggle::Off}, {"hbig", true, Toggle::Auto}};
    for (const std::string& s : studied_strategies(EntryUse::Decals, /*exact_only=*/true))
        if (s != "brute") variants.push_back({s, false, Toggle::Auto});
    for (const Variant& v : variants) {
        const RenderImage img = render_with(file, v.name, v.gpu, v.sort);
        const std::string what = v.name + (v.gpu ? " gpu" : " cpu") + (v.sort == Toggle::Off ? " unsorted" : "");
        EXPECT_EQ(img.rgba, brute.rgba) << what;
        EXPECT_EQ(img.albedo, brute.albedo) << what;
        EXPECT_EQ(img.decals, brute.decals) << what;
        EXPECT_EQ(img.decals_dropped, std::vector<float>(img.decals.size(), 0.0f)) << what;
    }

    const RenderImage anyhit = render_with(file, "embree-anyhit:4");
    int differing = 0, wrongly_differing = 0, miscounted = 0;
    for (std::size_t p = 0; p < brute.decals.size(); ++p) {
        const bool differs = albedo(anyhit, int(p % kSize), int(p / kSize)) != albedo(brute, int(p % kSize), int(p / kSize));
        const float applied = brute.decals[p];
        if (applied <= 4.0f) {
            wrongly_differing += differs || anyhit.rgba[p * 4] != brute.rgba[p * 4] ? 1 : 0;
            miscounted += anyhit.decals_dropped[p] != 0.0f || anyhit.decals[p] != applied ? 1 : 0;
        } else {
            differing += differs ? 1 : 0;
            miscounted += anyhit.decals[p] != 4.0f || anyhit.decals_dropped[p] != applied - 4.0f ? 1 : 0;
        }
    }
    EXPECT_EQ(wrongly_differing, 0) << "anyhit:4 must agree where at most 4 decals apply";
    EXPECT_EQ(miscounted, 0) << "DecalsDropped must be (decals applying) - 4 where more than 4 apply, else 0";
    EXPECT_GE(differing, deep * 9 / 10) << "of " << deep << " pixels with more than 4 decals";
}

}  // namespace
}  // namespace hbig::test
