// HBIG_decal loading (fields, world box, nested transforms) and DecalSet's
// blending at a point, without rendering (DESIGN.md §6).
#include "decal_util.h"
#include "lookup/registry.h"

#include "decal/decal_set.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>


namespace hbig::test {
namespace {

TEST(DecalLoad, FieldsAndDefaults)
{
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model();
    const int tex = add_quadrant_texture(m);
    DecalNode a{"first", plane_decal(1, 2, 0.5f), {0.2f, 0.4f, 0.6f, 0.8f}, tex, 0.25f, 0.75f, 3};
    add_decal_node(m, a);
    DecalNode b;  // every default
    b.name = "plain";
    b.transform = plane_decal(-1, 0, 1.0f);
    add_decal_node(m, b);
    write_gltf_model(m, dir / "s.glb");
    const Scene s = load_scene(dir / "s.glb");
    ASSERT_EQ(s.decals.size(), 2u) << (s.warnings.empty() ? "" : s.warnings[0]);
    const Decal& d = s.decals[0];
    EXPECT_EQ(d.name, "first");
    EXPECT_EQ(d.order, 3);
    EXPECT_FLOAT_EQ(d.base_color.g, 0.4f);
    EXPECT_FLOAT_EQ(d.base_color.a, 0.8f);
    ASSERT_TRUE(d.roughness && d.metallic);
    EXPECT_FLOAT_EQ(*d.roughness, 0.25f);
    EXPECT_FLOAT_EQ(*d.metallic, 0.75f);
    ASSERT_GE(d.base_color_texture, 0);
    EXPECT_EQ(s.textures[std::size_t(d.base_color_texture)].width, 2);
    EXPECT_NEAR(d.projector_axis.y, 1.0f, 1e-6f);
    EXPECT_FLOAT_EQ(d.bounds.lo.x, 0.5f);
    EXPECT_FLOAT_EQ(d.bounds.hi.z, 2.5f);
    EXPECT_FLOAT_EQ(d.bounds.hi.y, 0.5f);
    const Decal& e = s.decals[1];
    EXPECT_EQ(e.order, 0);
    EXPECT_EQ(e.base_color, glm::vec4(1.0f));
    EXPECT_FALSE(e.roughness || e.metallic);
    EXPECT_EQ(e.base_color_texture, -1);
}

TEST(DecalLoad, ManyDecalsKeepNodeOrderWithInvalidOnesSkippedAndWarnedInOrder)
{
    // 5000 decals (read in parallel blocks of 1024): every 7th has a
    // singular transform, every 5th a texture.
    // The loaded decals are the valid ones in node order, each with its own
    // fields; one warning per invalid decal, in node order.
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model();
    const int tex = add_quadrant_texture(m);
    std::vector<int> nodes, valid;
    for (int i = 0; i < 5000; ++i) {
        DecalNode d{"d" + std::to_string(i), plane_decal(float(i % 19) - 9.0f, float(i % 17) - 8.0f, 0.25f),
                    glm::vec4(float(i % 10) / 10.0f, 1, 1, 1), i % 5 == 0 ? tex : -1, {}, {}, i % 13};
        if (i % 7 == 3) d.transform = glm::scale(glm::mat4(1.0f), glm::vec3(1, 0, 1));
        const int node = add_decal_node(m, d);
        nodes.push_back(node);
        if (i % 7 != 3) valid.push_back(i);
    }
    write_gltf_model(m, dir / "many.glb");
    const Scene s = load_scene(dir / "many.glb");
    ASSERT_EQ(s.decals.size(), valid.size());
    for (std::size_t k = 0; k < valid.size(); ++k) {
        const int i = valid[k];
        const Decal& d = s.decals[k];
        ASSERT_EQ(d.name, "d" + std::to_string(i)) << k;
        EXPECT_EQ(d.node, std::uint32_t(nodes[std::size_t(i)]));
        EXPECT_EQ(d.order, i % 13);
        EXPECT_FLOAT_EQ(d.base_color.r, float(i % 10) / 10.0f);
        EXPECT_EQ(d.base_color_texture >= 0, i % 5 == 0) << i;
    }
    std::vector<std::string> skipped;
    for (const std::string& w : s.warnings)
        if (w.find("skipped") != std::string::npos) skipped.push_back(w);
    ASSERT_EQ(skipped.size(), nodes.size() - valid.size());
    for (std::size_t k = 0; k < skipped.size(); ++k) {
        const int i = int(7 * k + 3);
        EXPECT_NE(skipped[k].find("nodes[" + std::to_string(nodes[std::size_t(i)]) + "].extensions.HBIG_decal"),
                  std::string::npos)
            << skipped[k];
        EXPECT_NE(skipped[k].find("decal 'd" + std::to_string(i) + "' skipped"), std::string::npos) << skipped[k];
    }
}

TEST(DecalLoad, WorldBoxOfARotatedChildNode)
{
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model();
    // A parent scaling by 2 and a child decal rotated 45 degrees about y.
    const glm::mat4 child = glm::rotate(glm::mat4(1.0f), glm::radians(45.0f), glm::vec3(0, 1, 0));
    DecalNode d{"child", child, glm::vec4(1.0f), -1, {}, {}, 0};
    const int node = add_decal_node(m, d);
    auto& roots = m.scenes[0].nodes;
    roots.erase(std::find(roots.begin(), roots.end(), node));
    tinygltf::Node parent;
    parent.scale = {2.0, 2.0, 2.0};
    parent.children = {node};
    m.nodes.push_back(parent);
    roots.push_back(int(m.nodes.size() - 1));
    write_gltf_model(m, dir / "s.glb");
    const Scene s = load_scene(dir / "s.glb");
    ASSERT_EQ(s.decals.size(), 1u);
    const Box& b = s.decals[0].bounds;
    EXPECT_NEAR(b.hi.x, 2.0f * std::sqrt(2.0f), 1e-5f);
    EXPECT_NEAR(b.lo.z, -2.0f * std::sqrt(2.0f), 1e-5f);
    EXPECT_NEAR(b.hi.y, 2.0f, 1e-6f);
    // The box is rounded outwards: every corner of the oriented box is inside.
    EXPECT_GE(b.hi.x, 2.0f * float(std::sqrt(2.0)) - 1e-6f);
    EXPECT_EQ(s.decals[0].path, "nodes[" + std::to_string(node) + "]");
}

/// A scene with a plane and decals given in code (no file).
Scene point_scene(std::vector<Decal> decals)
{
    Scene s;
    s.source = "test";
    TriangleMesh mesh;
    mesh.positions = {{-10, 0, -10}, {10, 0, -10}, {10, 0, 10}};
    mesh.triangles = {{0, 1, 2}};
    s.meshes.push_back(mesh);
    s.materials.push_back(Material{});
    s.bounds = {{-10, 0, -10}, {10, 0, 10}};
    s.decals = std::move(decals);
    return s;
}

Decal decal_at(float x, float z, float s, glm::vec4 color, int order, std::uint32_t node)
{
    Decal d;
    d.node = node;
    d.order = order;
    d.base_color = color;
    EXPECT_FALSE(set_decal_transform(d, glm::dmat4(plane_decal(x, z, s))));
    return d;
}

TEST(DecalSetApply, AlphaLerpAndRoughnessMetallicReplace)
{
    Decal d = decal_at(0, 0, 1, {1.0f, 0.0f, 0.0f, 0.25f}, 0, 1);
    d.roughness = 0.0f;
    d.metallic = 1.0f;
    const Scene scene = point_scene({d});
    const DecalSet set(scene, "brute", {});
    std::vector<std::uint32_t> scratch;
    DecalSurface s{glm::vec3(0.0f, 0.0f, 1.0f), 1.0f, 0.0f};
    const DecalQuery q = set.apply({0.2f, 0.0f, 0.3f}, {0, 1, 0}, scratch, s);
    EXPECT_EQ(q.applied, 1u);
    EXPECT_EQ(q.dropped, 0u);
    EXPECT_FLOAT_EQ(s.base_color.r, 0.25f);
    EXPECT_FLOAT_EQ(s.base_color.b, 0.75f);
    EXPECT_FLOAT_EQ(s.roughness, 0.75f);
    EXPECT_FLOAT_EQ(s.metallic, 0.25f);
    // Outside the box, below the plane's side, or on a surface facing away: untouched.
    for (auto [p, n] : {std::pair{glm::vec3(1.5f, 0, 0), glm::vec3(0, 1, 0)}, std::pair{glm::vec3(0, 0, 0), glm::vec3(0, -1, 0)},
                        std::pair{glm::vec3(0, 0, 0), glm::vec3(1, 0, 0)}}) {
        DecalSurface t{glm::vec3(0.5f), 0.5f, 0.5f};
        EXPECT_EQ(set.apply(p, n, scratch, t).applied, 0u);
        EXPECT_EQ(t.base_color, glm::vec3(0.5f));
    }
}

TEST(DecalSetApply, OrderThenNodeWhateverTheDecalVectorOrder)
{
    // Scene::decals in visit order; blending by (order, node) regardless.
    const glm::vec4 red{1, 0, 0, 1}, green{0, 1, 0, 1}, blue{0, 0, 1, 1};
    const std::vector<Decal> decals{decal_at(0, 0, 1, red, 2, 5), decal_at(0, 0, 1, green, 2, 3), decal_at(0, 0, 1, blue, -1, 9)};
    for (const std::string& strategy : studied_strategies(EntryUse::Decals, /*exact_only=*/true)) {
        const Scene scene = point_scene(decals);
        LookupOptions lo;
        lo.backend = Backend::Cpu;
        const DecalSet set(scene, strategy, lo);
        std::vector<std::uint32_t> scratch;
        DecalSurface s{glm::vec3(0.5f), 1.0f, 0.0f};
        EXPECT_EQ(set.apply({0, 0, 0}, {0, 1, 0}, scratch, s).applied, 3u) << strategy;
        EXPECT_EQ(s.base_color, glm::vec3(red)) << strategy << ": order 2 node 5 blends last";
    }
}

TEST(DecalSetApply, NoDecalsBuildsNothing)
{
    const Scene scene = point_scene({});
    EXPECT_EQ(make_decal_set(scene, "hbig", {}), nullptr);
}

TEST(DecalSetApply, DecalsAwayFromTheGeometryAreCulled)
{
    const Scene scene = point_scene({decal_at(0, 0, 1, glm::vec4(1), 0, 0), decal_at(100, 100, 1, glm::vec4(1), 0, 1)});
    const DecalSet set(scene, "brute", {});
    EXPECT_EQ(set.entries().size(), 1u);
    EXPECT_EQ(set.entries().culled(), 1u);
    EXPECT_LE(set.entries().bounds().hi.x, 1.0f);
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

TEST(DecalScatter, StacksAlignedToTheSurfaceWithTextures)
{
    const auto dir = fresh_dir();
    write_gltf_model(plane_model(), dir / "plane.glb");
    std::string err;
    ASSERT_EQ(run_hbig("scene scatter " + (dir / "plane.glb").string() + " -o " + (dir / "a.glb").string() +
                           " --lights 0 --decals 120 --seed 7",
                       &err),
              0)
        << err;
    ASSERT_EQ(run_hbig("scene scatter " + (dir / "plane.glb").string() + " -o " + (dir / "b.glb").string() +
                           " --lights 0 --decals 120 --seed 7",
                       &err),
              0);
    EXPECT_EQ(read_file(dir / "a.glb"), read_file(dir / "b.glb")) << "the same seed gives the same bytes";
    const Scene s = load_scene(dir / "a.glb");
    ASSERT_EQ(s.decals.size(), 120u) << (s.warnings.empty() ? "" : s.warnings[0]);
    EXPECT_EQ(s.lights.size(), 1u) << "only the plane's own lamp";
    EXPECT_GE(s.textures.size(), 4u);
    int textured = 0, ordered = 0;
    for (const Decal& d : s.decals) {
        EXPECT_NEAR(std::fabs(d.projector_axis.y), 1.0f, 1e-5f) << d.name << ": aligned to the plane's normal";
        textured += d.base_color_texture >= 0 ? 1 : 0;
        ordered += d.order != 0 ? 1 : 0;
    }
    EXPECT_GT(textured, 60);
    EXPECT_GT(ordered, 40);
    // Every stack's centre is covered by its 6 decals.
    const DecalSet set(s, "brute", {});
    std::vector<std::uint32_t> scratch;
    int deepest = 0;
    for (const Decal& d : s.decals) {
        const glm::vec3 centre = glm::vec3(glm::inverse(d.world_to_local)[3]);
        DecalSurface surface{glm::vec3(0.5f), 1.0f, 0.0f};
        deepest = std::max(deepest, int(set.apply({centre.x, 0.0f, centre.z}, {0, 1, 0}, scratch, surface).applied));
    }
    EXPECT_GE(deepest, 5);
}

}  // namespace
}  // namespace hbig::test
