// Scene loading: node hierarchies, cameras, lights and their boxes, the
// built-in scenes.
#include "tracer_util.h"

#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "lights/light.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <random>

namespace hbig::test {
namespace {

TEST(LightRadius, RangeWinsElseCutoffRule)
{
    PunctualLight l;
    l.intensity = {2.0f, 8.0f, 1.0f};
    EXPECT_FLOAT_EQ(light_radius(l, 0.5f), 4.0f);  // sqrt(8 / 0.5)
    l.range = 3.0f;
    EXPECT_FLOAT_EQ(light_radius(l, 0.5f), 3.0f);
    EXPECT_FLOAT_EQ(range_attenuation(9.0f, 3.0f), 0.0f);  // nothing at the range
}

/// Every point of the sphere (point light) or spherical sector (spot) lies in the box.
void expect_box_contains_reach(const PunctualLight& l, float r)
{
    const Box b = light_box(l, r);
    std::mt19937 rng(7);
    std::normal_distribution<float> n;
    std::uniform_real_distribution<float> u;
    int inside = 0;
    for (int k = 0; k < 20000; ++k) {
        const glm::vec3 d = glm::normalize(glm::vec3(n(rng), n(rng), n(rng)));
        if (l.type == LightType::Spot && glm::dot(d, l.direction) < l.cos_outer) continue;
        const glm::vec3 p = l.position + d * (r * (k % 2 ? 1.0f : u(rng)));
        ++inside;
        ASSERT_TRUE(b.contains({p.x, p.y, p.z})) << p.x << " " << p.y << " " << p.z;
    }
    EXPECT_GT(inside, 100);
}

TEST(LightBox, PointLightIsTheSpheresBox)
{
    PunctualLight l;
    l.position = {1, 2, 3};
    expect_box_contains_reach(l, 2.0f);
    const Box b = light_box(l, 2.0f);
    EXPECT_NEAR(b.lo.x, -1.0f, 1e-5f);
    EXPECT_NEAR(b.hi.z, 5.0f, 1e-5f);
}

TEST(LightBox, SpotConeIsTighter)
{
    PunctualLight l;
    l.type = LightType::Spot;
    l.position = {0, 5, 0};
    l.direction = glm::normalize(glm::vec3(0.3f, -1.0f, 0.2f));
    l.cos_inner = std::cos(0.2f);
    l.cos_outer = std::cos(0.5f);
    expect_box_contains_reach(l, 4.0f);
    const Box b = light_box(l, 4.0f);
    EXPECT_LT(b.hi.y, 5.0f + 1e-4f);  // nothing above a downward spot
    EXPECT_LT((b.hi.x - b.lo.x) * (b.hi.z - b.lo.z), 0.5f * 64.0f);
    // A hemisphere spot along +x.
    l.direction = {1, 0, 0};
    l.cos_outer = 0.0f;
    expect_box_contains_reach(l, 4.0f);
    EXPECT_NEAR(light_box(l, 4.0f).lo.x, 0.0f, 1e-4f);
}

TEST(GltfLoader, NodeHierarchyCameraAndLights)
{
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder quad;
    quad.add_quad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0});
    g.add_mesh("quad", quad, g.add_material({"m", {0.5f, 0.5f, 0.5f, 1.0f}, 0.0f, 1.0f, {}}));
    // Parent translates by (10, 0, 0) and scales by 2; the quad is its child.
    tinygltf::Model& m = g.model();
    tinygltf::Node parent;
    parent.translation = {10, 0, 0};
    parent.scale = {2, 2, 2};
    parent.children = {0};
    m.nodes.push_back(parent);
    m.scenes[0].nodes = {int(m.nodes.size() - 1)};
    g.add_camera("cam", {0, 0, 5}, {0, 0, 0}, 0.8f, 1.0f);
    g.add_point_light("lamp", {1, 2, 3}, {1, 0.5f, 0.25f}, 4.0f, 6.0f);
    write_gltf_model(m, dir / "h.glb");
    const Scene s = load_scene(dir / "h.glb");
    ASSERT_EQ(s.meshes.size(), 1u);
    EXPECT_FLOAT_EQ(s.meshes[0].positions[2].x, 12.0f);
    EXPECT_FLOAT_EQ(s.meshes[0].positions[2].y, 2.0f);
    EXPECT_FLOAT_EQ(s.bounds.hi.x, 12.0f);
    ASSERT_EQ(s.cameras.size(), 1u);
    EXPECT_EQ(s.cameras[0].name, "cam");
    EXPECT_NEAR(s.cameras[0].camera_to_world[3].z, 5.0f, 1e-6f);
    EXPECT_NEAR(s.cameras[0].camera_to_world[2].z, 1.0f, 1e-6f);  // looks down -Z
    ASSERT_EQ(s.lights.size(), 1u);
    EXPECT_FLOAT_EQ(s.lights[0].intensity.g, 2.0f);
    EXPECT_FLOAT_EQ(s.lights[0].range, 6.0f);
    EXPECT_FLOAT_EQ(s.lights[0].position.z, 3.0f);
    // The same model as .gltf (buffers as data URIs) loads the same.
    write_gltf_model(m, dir / "h.gltf");
    EXPECT_EQ(load_scene(dir / "h.gltf").meshes[0].positions, s.meshes[0].positions);
}

TEST(BuiltinScenes, AtriumIsLargeAndDeterministic)
{
    const auto dir = fresh_dir();
    write_gltf_model(make_atrium(), dir / "a.glb");
    write_gltf_model(make_atrium(), dir / "b.glb");
    EXPECT_EQ(std::filesystem::file_size(dir / "a.glb"), std::filesystem::file_size(dir / "b.glb"));
    const Scene s = load_scene(dir / "a.glb");
    EXPECT_GE(s.triangle_count(), 100000u);
    EXPECT_NEAR(s.bounds.hi.x - s.bounds.lo.x, 30.8f, 0.5f);
    EXPECT_EQ(s.cameras.size(), 1u);
    EXPECT_TRUE(s.warnings.empty());
}

TEST(BuiltinScenes, ScatterPlacesLightsInOpenSpace)
{
    const auto dir = fresh_dir();
    write_gltf_model(make_cornell(), dir / "c.glb");
    ASSERT_EQ(run_hbig("scene scatter " + (dir / "c.glb").string() + " -o " + (dir / "s.glb").string() + " --lights 300 --seed 3"), 0);
    const Scene s = load_scene(dir / "s.glb");
    ASSERT_EQ(s.lights.size(), 301u);  // the box's own light stays
    for (const PunctualLight& l : s.lights) {
        EXPECT_GT(l.position.x, 0.0f);
        EXPECT_LT(l.position.x, 1.0f);
        EXPECT_GT(l.position.y, 0.0f);
        EXPECT_LT(l.position.y, 1.0f);
    }
    ASSERT_EQ(run_hbig("scene scatter " + (dir / "c.glb").string() + " -o " + (dir / "t.glb").string() + " --lights 300 --seed 3"), 0);
    EXPECT_EQ(std::filesystem::file_size(dir / "s.glb"), std::filesystem::file_size(dir / "t.glb"));
}

// A scene with no enclosed space (one triangle) is refused after one block
// of candidates, not after 200 tries a light (a million lights took minutes).
TEST(BuiltinScenes, ScatterRefusesASceneWithoutOpenSpaceAtOnce)
{
    const auto dir = fresh_dir();
    const std::filesystem::path flat = std::filesystem::path(HBIG_SOURCE_DIR) / "tests" / "tracer" / "gltf_schema" / "valid_triangle.gltf";
    std::string err;
    EXPECT_EQ(run_hbig("scene scatter " + flat.string() + " -o " + (dir / "s.glb").string() + " --lights 1048576 --seed 3", &err), 2);
    EXPECT_NE(err.find("valid_triangle.gltf: no open space to scatter lights in: none of 8192 random points"), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "s.glb"));
}

}  // namespace
}  // namespace hbig::test
