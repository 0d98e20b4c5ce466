// The integrator against closed forms, and the image as a pure function of
// (scene, options, seed): the same for every exact lookup strategy, any
// thread count and any crop (DESIGN.md §7, §11).
#include "tracer_util.h"
#include "lookup/registry.h"

#include "output/exr_output.h"
#include "shading/bsdf.h"
#include "render/camera.h"
#include "lights/light_eval.h"
#include "render/integrator.h"
#include "lights/light_set.h"
#include "lights/light.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>
#include <random>

namespace hbig::test {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

/// A diffuse plane y = 0 (albedo rho, no specular), a point light of
/// intensity I at height h, a camera looking down at it.
std::filesystem::path plane_scene(const std::filesystem::path& dir, float rho, float intensity, float h, float range)
{
    GltfBuilder g;
    MeshBuilder plane;
    plane.add_quad({-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, {-20, 0, -20});
    MaterialDesc m{"diffuse", {rho, rho, rho, 1.0f}, 0.0f, 1.0f, {}};
    m.specular = 0.0f;
    g.add_mesh("plane", plane, g.add_material(m));
    g.add_camera("top", {0.0f, 6.0f, 3.0f}, {0.0f, 0.0f, 0.0f}, 1.2f, 1.0f);
    g.add_point_light("lamp", {0.0f, h, 0.0f}, {1, 1, 1}, intensity, range);
    write_gltf_model(g.model(), dir / "plane.glb");
    return dir / "plane.glb";
}

/// Radiance of the plane at p: rho / pi * I * cos / d^2 * window.
float plane_radiance(glm::vec3 p, float rho, float intensity, float h, float range)
{
    const glm::vec3 v = glm::vec3(0, h, 0) - p;
    const float d2 = glm::dot(v, v), q = d2 / (range * range);
    const float window = std::clamp(1.0f - q * q, 0.0f, 1.0f);
    return rho / kPi * intensity * (h / std::sqrt(d2)) / d2 * window;
}

TEST(ClosedForm, PointLightOverDiffusePlaneIsExact)
{
    const auto dir = fresh_dir();
    constexpr float rho = 0.5f, intensity = 3.0f, h = 1.5f, range = 8.0f;
    RenderRequest r;
    r.frame.width = r.frame.height = 48;
    r.frame.spp = 1;
    r.frame.jitter = false;  // every sample through the pixel centre: no noise at all
    r.integrator.max_depth = 0;
    const RenderImage img = render_file(plane_scene(dir, rho, intensity, h, range), r);
    const Scene scene = load_scene(dir / "plane.glb");
    const PerspectiveCamera cam(scene.cameras[0], 48, 48);
    int checked = 0, dark = 0;
    for_each_plane_pixel(cam, 48, 19.0f, [&](int x, int y, const Ray&, glm::vec3 p) {
        const float expected = plane_radiance(p, rho, intensity, h, range);
        const float got = img.rgba[(std::size_t(y) * 48 + std::size_t(x)) * 4];
        EXPECT_NEAR(got, expected, 2e-5f + 1e-4f * expected) << "pixel " << x << "," << y;
        ++checked;
        dark += expected == 0.0f ? 1 : 0;
        if (expected == 0.0f) {
            EXPECT_EQ(got, 0.0f) << "light beyond its range must contribute nothing";
        }
    });
    EXPECT_GT(checked, 1000);
    EXPECT_GT(dark, 10);  // the range window is exercised
}

TEST(ClosedForm, OneLightSamplingMatchesAllForOneLight)
{
    const auto dir = fresh_dir();
    RenderRequest r;
    r.frame.width = r.frame.height = 24;
    r.frame.spp = 2;
    r.integrator.max_depth = 0;
    const auto scene = plane_scene(dir, 0.5f, 3.0f, 1.5f, 8.0f);
    const RenderImage all = render_file(scene, r);
    r.sampling.sampler = "one";
    EXPECT_EQ(render_file(scene, r).rgba, all.rgba);
}

TEST(ClosedForm, DiffuseSphereFurnaceHasRadianceOne)
{
    // Inside a closed sphere of radius R, albedo rho, point light I at the
    // centre: L = rho E / (pi (1 - rho)) with E = I / R^2; rho = 0.5, I = pi
    // R^2 gives L = 1 (the flat facets make it ~0.1% brighter).
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder sphere;
    sphere.add_sphere({0, 0, 0}, 1.0f, 96, 48);
    MaterialDesc m{"diffuse", {0.5f, 0.5f, 0.5f, 1.0f}, 0.0f, 1.0f, {}};
    m.specular = 0.0f;
    g.add_mesh("sphere", sphere, g.add_material(m));
    g.add_camera("inside", {0.0f, 0.0f, 0.3f}, {0.0f, 0.1f, -1.0f}, 1.0f, 1.0f);
    g.add_point_light("centre", {0, 0, 0}, {1, 1, 1}, kPi, 1000.0f);
    write_gltf_model(g.model(), dir / "furnace.glb");
    RenderRequest r;
    r.frame.width = r.frame.height = 32;
    r.frame.spp = 16;
    r.integrator.max_depth = 200;
    const RenderImage img = render_file(dir / "furnace.glb", r);
    double sum = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4) sum += img.rgba[i];
    const double mean = sum / double(img.rgba.size() / 4);
    EXPECT_NEAR(mean, 1.0, 0.02);  // ~5 standard errors of 16k paths
    // Direct light only: rho / pi * E = 0.5.
    r.integrator.max_depth = 0;
    const RenderImage direct = render_file(dir / "furnace.glb", r);
    for (std::size_t i = 0; i < direct.rgba.size(); i += 4) EXPECT_NEAR(direct.rgba[i], 0.5f, 0.005f);
}

TEST(Determinism, EveryExactStrategyGivesTheSameImage)
{
    const auto dir = fresh_dir();
    const auto scene = many_lights_scene(dir);
    RenderRequest r;
    r.frame.width = r.frame.height = 32;
    r.frame.spp = 2;
    r.integrator.max_depth = 2;
    r.sort_on = r.hierarchy_on = true;
    r.strategy = "brute";
    const RenderImage reference = render_file(scene, r);
    double in_range = 0;
    for (float v : reference.in_range) in_range += v;
    EXPECT_GT(in_range / 1024.0, 3.0) << "lights must overlap for the test to mean something";
    for (const std::string& s : studied_strategies(EntryUse::Lights, /*exact_only=*/true)) {
        r.strategy = s;
        expect_same_image(render_file(scene, r), reference, s);
    }
    r.strategy = "hbig";
    r.resolution = 37;  // coarse slabs: many more candidates, same image
    expect_same_image(render_file(scene, r), reference, "hbig at R = 37");
    r.sort_on = r.hierarchy_on = false;
    expect_same_image(render_file(scene, r), reference, "hbig without sort and hierarchy");
    r.sampling.sampler = "one";
    r.strategy = "brute";
    const RenderImage one = render_file(scene, r);
    r.strategy = "hbig";
    expect_same_image(render_file(scene, r), one, "hbig, one light sampled");
}

/// The hbig render of many_lights_scene at 32x32, 2 spp, that the
/// determinism tests vary one setting of.
RenderRequest small_hbig_request()
{
    RenderRequest r;
    r.strategy = "hbig";
    r.frame.width = r.frame.height = 32;
    r.frame.spp = 2;
    return r;
}

TEST(Determinism, ThreadCountDoesNotChangeTheImage)
{
    const auto dir = fresh_dir();
    const auto scene = many_lights_scene(dir);
    RenderRequest r = small_hbig_request();
    r.sampling.sampler = "one";
    r.threads = 1;
    const RenderImage one = render_file(scene, r);
    r.threads = 2;
    expect_same_image(render_file(scene, r), one, "2 threads");
    r.frame.seed = 1;
    EXPECT_NE(render_file(scene, r).rgba, one.rgba) << "another seed must give another image";
}

TEST(Determinism, FourCropTilesPasteIntoTheFullFrame)
{
    const auto dir = fresh_dir();
    const auto scene = many_lights_scene(dir);
    const std::string common = scene.string() + " --res 40x30 --spp 2 --build cpu --quiet --seed 5 ";
    std::string err;
    ASSERT_EQ(run_hbig("render " + common + "-o " + (dir / "full.exr").string(), &err), 0) << err;
    const ExrImage full = read_exr((dir / "full.exr").string());
    ASSERT_EQ(full.width, 40);
    const char* windows[] = {"0,0.5,0,0.5", "0.5,1,0,0.5", "0,0.5,0.5,1", "0.5,1,0.5,1"};
    int pixels = 0;
    for (int t = 0; t < 4; ++t) {
        const std::string out = (dir / ("tile" + std::to_string(t) + ".exr")).string();
        ASSERT_EQ(run_hbig("render " + common + "--cropwindow " + windows[t] + " -o " + out, &err), 0) << err;
        const ExrImage tile = read_exr(out);
        EXPECT_EQ(tile.full_width, 40);
        EXPECT_EQ(tile.full_height, 30);
        ASSERT_EQ(tile.channels, full.channels);
        for (int j = 0; j < tile.height; ++j)
            for (int i = 0; i < tile.width; ++i, ++pixels)
                for (const std::string& c : full.channels)
                    ASSERT_EQ(tile.at(i, j, c), full.at(tile.x + i, tile.y + j, c)) << c << " at " << tile.x + i << "," << tile.y + j;
    }
    EXPECT_EQ(pixels, 40 * 30);
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

TEST(Materials, BaseColorTextureReachesTheAlbedo)
{
    // A 2x2 sRGB texture (nearest) on a quad that fills the frame: each
    // quadrant's albedo is the decoded texel times the base colour factor.
    const auto dir = fresh_dir();
    const unsigned char texels[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {188, 188, 188}};
    {
        std::string why;
        ASSERT_TRUE(write_test_image(dir / "tex.png", 2, 2, 3, PixelFormat::UInt8, texels, &why)) << why;
    }
    GltfBuilder g;
    MeshBuilder quad;
    quad.add_quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0});
    g.add_mesh("quad", quad, g.add_material({"textured", {1.0f, 1.0f, 0.5f, 1.0f}, 0.0f, 1.0f, {}}));
    g.add_camera("front", {0, 0, 1.5f}, {0, 0, 0}, 1.0f, 1.0f);
    tinygltf::Model& m = g.model();
    // TEXCOORD_0: (0,1) (1,1) (1,0) (0,0) for the corners (-1,-1) (1,-1) (1,1) (-1,1).
    const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    m.meshes[0].primitives[0].attributes["TEXCOORD_0"] = add_float_accessor(m, uv, sizeof(uv), TINYGLTF_TYPE_VEC2, 4);
    tinygltf::Image image;
    image.uri = "tex.png";
    m.images.push_back(image);
    tinygltf::Sampler sampler;
    sampler.magFilter = TINYGLTF_TEXTURE_FILTER_NEAREST;
    sampler.wrapS = sampler.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    m.samplers.push_back(sampler);
    tinygltf::Texture tex;
    tex.source = 0;
    tex.sampler = 0;
    m.textures.push_back(tex);
    m.materials[0].pbrMetallicRoughness.baseColorTexture.index = 0;
    write_gltf_model(m, dir / "textured.gltf");

    RenderRequest r;
    r.frame.width = r.frame.height = 16;
    r.frame.spp = 1;
    r.frame.jitter = false;
    r.integrator.max_depth = 0;
    const RenderImage img = render_file(dir / "textured.gltf", r);
    const auto albedo = [&](int x, int y) {
        const std::size_t i = (std::size_t(y) * 16 + std::size_t(x)) * 3;
        return glm::vec3(img.albedo[i], img.albedo[i + 1], img.albedo[i + 2]);
    };
    const float grey = std::pow((188.0f / 255.0f + 0.055f) / 1.055f, 2.4f);  // sRGB decode
    const glm::vec3 expected[4] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 0.5f}, {grey, grey, 0.5f * grey}};
    const int corner[4][2] = {{4, 4}, {11, 4}, {4, 11}, {11, 11}};  // image top-left, top-right, ...
    for (int k = 0; k < 4; ++k) {
        const glm::vec3 a = albedo(corner[k][0], corner[k][1]);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], expected[k][c], 1e-4f) << "quadrant " << k << " channel " << c;
    }
}

TEST(ClosedForm, SpotLightFalloffAndCone)
{
    // A spot pointing straight down over the diffuse plane: inside the inner
    // cone the plane's radiance is the point light's, outside the outer cone 0.
    const auto dir = fresh_dir();
    constexpr float rho = 0.5f, intensity = 3.0f, h = 1.5f, range = 8.0f, inner = 0.3f, outer = 0.6f;
    plane_scene(dir, rho, intensity, h, range);
    tinygltf::Model m = load_gltf_model(dir / "plane.glb");
    m.lights[0].type = "spot";
    m.lights[0].spot.innerConeAngle = inner;
    m.lights[0].spot.outerConeAngle = outer;
    m.nodes.back().rotation = {-std::sqrt(0.5), 0.0, 0.0, std::sqrt(0.5)};  // -Z to -Y
    write_gltf_model(m, dir / "spot.glb");
    RenderRequest r;
    r.frame.width = r.frame.height = 48;
    r.frame.spp = 1;
    r.frame.jitter = false;
    r.integrator.max_depth = 0;
    const RenderImage img = render_file(dir / "spot.glb", r);
    const Scene scene = load_scene(dir / "spot.glb");
    ASSERT_EQ(scene.lights[0].type, LightType::Spot);
    EXPECT_NEAR(scene.lights[0].direction.y, -1.0f, 1e-6f);
    const PerspectiveCamera cam(scene.cameras[0], 48, 48);
    int lit = 0, dark = 0;
    for_each_plane_pixel(cam, 48, INFINITY, [&](int x, int y, const Ray&, glm::vec3 p) {
        const float angle = std::atan2(std::hypot(p.x, p.z), h);
        const float got = img.rgba[(std::size_t(y) * 48 + std::size_t(x)) * 4];
        if (angle < inner - 0.01f) {
            EXPECT_NEAR(got, plane_radiance(p, rho, intensity, h, range), 1e-4f);
            ++lit;
        } else if (angle > outer + 0.01f) {
            EXPECT_EQ(got, 0.0f);
            ++dark;
        }
    });
    EXPECT_GT(lit, 10);
    EXPECT_GT(dark, 200);
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

Scene two_quads_with_lights()
{
    Scene s;
    TriangleMesh m;
    m.positions = {{0, 0, 0}, {10, 0, 0}, {10, 0, 10}, {0, 0, 10}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    s.meshes.push_back(m);
    s.materials.push_back(Material{});
    s.bounds = {{0, 0, 0}, {10, 0, 10}};
    const auto light = [&](glm::vec3 p, float range) {
        PunctualLight l;
        l.position = p;
        l.range = range;
        s.lights.push_back(l);
    };
    light({5, 1, 5}, 2.0f);     // reaches the floor
    light({5, 50, 5}, 2.0f);    // far above: culled
    light({-30, 0, 5}, 1.0f);   // beside the scene: culled
    light({9, -0.5f, 9}, 3.0f); // below, but its box reaches the floor
    return s;
}

TEST(LightSet, CullsLightsThatMissTheGeometryAndCutsTheBounds)
{
    const Scene s = two_quads_with_lights();
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    const LightSet set(s, 5.0f / 256.0f, "hbig", lo);
    EXPECT_EQ(set.entries().size(), 2u);
    EXPECT_EQ(set.entries().culled(), 2u);
    ASSERT_NE(set.entries().lookup(), nullptr);
    // Union of the two boxes, x in [3, 12], cut to the padded floor [0, 10].
    EXPECT_NEAR(set.entries().bounds().lo.x, 3.0f, 1e-4f);
    EXPECT_NEAR(set.entries().bounds().hi.x, 10.01f, 1e-4f);
    EXPECT_LE(set.entries().bounds().hi.y, 0.011f);
    std::vector<std::uint32_t> scratch, in;
    set.in_range({9, 0, 9}, scratch, in);
    EXPECT_EQ(in, (std::vector<std::uint32_t>{3}));  // original light index
    set.in_range({5, 0, 5}, scratch, in);
    EXPECT_EQ(in, (std::vector<std::uint32_t>{0}));
    set.in_range({8, 0, 8}, scratch, in);
    EXPECT_EQ(in, (std::vector<std::uint32_t>{3}));  // light 0's box contains it, its sphere does not
}

TEST(LightSet, TheCandidateCacheGivesWhatAFreshLookupGives)
{
    // Runs of points in one cell, cell changes, points outside the bounds
    // and a second light set on the same cache: the cached in_range equals
    // the uncached one at every point, for every strategy (cell keys:
    // hbig and grid:N; embree and brute ask every time).
    const auto dir = fresh_dir();
    const Scene scene = load_scene(many_lights_scene(dir));
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<glm::vec3> points;
    const Box b = scene.bounds;
    for (int run = 0; run < 400; ++run) {
        const glm::vec3 p(b.lo.x + (b.hi.x - b.lo.x) * (1.3f * u(rng) - 0.15f), b.lo.y + (b.hi.y - b.lo.y) * u(rng),
                          b.lo.z + (b.hi.z - b.lo.z) * u(rng));
        for (int k = 0; k < 4; ++k) points.push_back(p + glm::vec3(1e-3f * float(k), 0.0f, -1e-3f * float(k)));  // mostly one cell
    }
    for (const char* spec : {"hbig", "grid:8", "grid:64", "embree", "brute"}) {
        const LightSet set(scene, 5.0f / 256.0f, spec, lo), other(scene, 1.0f / 256.0f, spec, lo);
        CandidateCache cache;
        std::vector<std::uint32_t> scratch, fresh, cached;
        for (std::size_t i = 0; i < points.size(); ++i) {
            const LightSet& s = i % 97 == 0 ? other : set;  // now and then another set on the same cache
            const std::size_t n_fresh = s.in_range(points[i], scratch, fresh);
            const std::size_t n_cached = s.in_range(points[i], cache, cached);
            ASSERT_EQ(cached, fresh) << spec << " at point " << i;
            ASSERT_EQ(n_cached, n_fresh) << spec << " at point " << i;
        }
        const bool keyed = std::string(spec) == "hbig" || std::string(spec).rfind("grid:", 0) == 0;
        EXPECT_EQ(cache.hits > 0, keyed) << spec << ": " << cache.hits << " hits";
        EXPECT_EQ(cache.hits + cache.misses, points.size()) << spec;
    }
}

/// The definition of "in range" the light set must meet: box holds p,
/// p nearer than the radius, and for a spot inside its outer cone.
bool in_range_by_definition(const PunctualLight& l, const Box& box, float radius, glm::vec3 p)
{
    const glm::vec3 v = p - l.position;
    const float d2 = glm::dot(v, v);
    if (!box.contains(Vec3{p.x, p.y, p.z}) || !(d2 < radius * radius)) return false;
    return l.type != LightType::Spot || !(glm::dot(l.direction, v) < l.cos_outer * std::sqrt(d2));
}

/// A light at position with the given range; every spot_every-th one
/// (counting from 0) a spot with its axis from axis() and a half-angle in
/// [min_angle, min_angle + 1.2).
template <class Rng, class Axis>
PunctualLight test_light(int i, int spot_every, glm::vec3 position, float range, float min_angle, Rng& rng, Axis axis)
{
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    PunctualLight l;
    l.position = position;
    l.range = range;
    if (i % spot_every == 0) {
        l.type = LightType::Spot;
        l.direction = glm::normalize(axis());
        l.cos_outer = std::cos(min_angle + 1.2f * u(rng));
        l.cos_inner = std::min(1.0f, l.cos_outer + 0.05f);
    }
    return l;
}

TEST(LightSet, InRangeIsEveryLightWhoseBoxSphereAndConeHoldThePointInLightOrder)
{
    // 400 point and spot lights crowded over one corner of the floor, so a
    // point has from none to over a hundred lights in range (the short
    // rank sort and std::sort both run): every strategy's in_range is,
    // list for list, the lights whose box holds the point, that it is nearer
    // than their radius to and inside their outer cone, ascending.
    Scene s = two_quads_with_lights();
    s.lights.clear();
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < 400; ++i) {
        const glm::vec3 position(3.0f * u(rng), 0.2f + 1.5f * u(rng), 3.0f * u(rng));
        const float range = 0.3f + 3.0f * u(rng);
        s.lights.push_back(test_light(i, 3, position, range, 0.2f, rng, [&] { return glm::vec3(u(rng) - 0.5f, -1.0f, u(rng) - 0.5f); }));
    }
    constexpr float kCutoff = 5.0f / 256.0f;
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    std::size_t most = 0, some = 0;
    for (const char* spec : {"hbig", "grid:16", "embree", "brute"}) {
        const LightSet set(s, kCutoff, spec, lo);
        std::vector<std::uint32_t> scratch, in, want;
        std::mt19937 prng(3);
        for (int k = 0; k < 3000; ++k) {
            const glm::vec3 p(5.0f * u(prng), 0.0f, 5.0f * u(prng));
            want.clear();
            for (std::uint32_t i = 0; i < s.lights.size(); ++i) {
                const PunctualLight& l = s.lights[i];
                const float r = light_radius(l, kCutoff);
                if (in_range_by_definition(l, light_box(l, r), r, p)) want.push_back(i);
            }
            set.in_range(p, scratch, in);
            ASSERT_EQ(in, want) << spec << " at (" << p.x << ", " << p.z << ")";
            most = std::max(most, in.size());
            some += in.empty() ? 0 : 1;
        }
    }
    EXPECT_GT(most, 64u);     // past the short sort
    EXPECT_GT(some, 1000u);   // and most points have some
}

TEST(LightSet, APointNearerThanAPointLightsRadiusIsInsideItsBoxInFloatArithmetic)
{
    // LightSet::test skips a point light's own box (it tests the cut box
    // instead): exact only if, in float arithmetic, d^2 < r^2 never holds
    // outside light_box. Lights from 1e-3 to 1e6 from the origin, radii from
    // 1e-4 to 1e4, points on and a few ulps either side of each box face and
    // of the sphere's extreme along each axis, plus random points near the box.
    std::mt19937 rng(29);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const auto log_uniform = [&](float lo, float hi) { return lo * std::pow(hi / lo, u(rng)); };
    const auto sign = [&] { return u(rng) < 0.5f ? -1.0f : 1.0f; };
    std::size_t near_face = 0;
    for (int k = 0; k < 20000; ++k) {
        PunctualLight l;
        const float far = log_uniform(1e-3f, 1e6f);
        l.position = {sign() * far * u(rng), sign() * far * u(rng), sign() * far * u(rng)};
        const float r = log_uniform(1e-4f, 1e4f);
        const Box box = light_box(l, r);
        const auto check = [&](glm::vec3 p) {
            const glm::vec3 v = p - l.position;
            const float d2 = glm::dot(v, v);
            if (d2 < r * r) {
                ASSERT_TRUE(box.contains(Vec3{p.x, p.y, p.z}))
                    << "light (" << l.position.x << ", " << l.position.y << ", " << l.position.z << ") r " << r << " point (" << p.x
                    << ", " << p.y << ", " << p.z << ")";
                ++near_face;
            }
        };
        for (int a = 0; a < 3; ++a) {
            for (float end : {box.lo[a], box.hi[a], l.position[a] - r, l.position[a] + r}) {
                glm::vec3 p = l.position;
                p[a] = end;
                for (int step = 0; step < 6; ++step) {
                    check(p);
                    p[a] = std::nextafter(p[a], l.position[a]);  // inwards, ulp by ulp
                }
                p[a] = end;
                for (int step = 0; step < 6; ++step) {
                    p[a] = std::nextafter(p[a], end < l.position[a] ? -INFINITY : INFINITY);  // outwards
                    check(p);
                }
            }
        }
        for (int j = 0; j < 8; ++j)
            check(l.position + r * glm::vec3(2.0f * u(rng) - 1.0f, 2.0f * u(rng) - 1.0f, 2.0f * u(rng) - 1.0f) * 1.0001f);
    }
    EXPECT_GT(near_face, 100000u);  // the claim was put to the test
}

TEST(LightSet, InRangeHoldsOnlyInsideTheCutBoxForPointAndSpotLights)
{
    // Lights whose spheres reach past the floor's padded box: points inside
    // a sphere but outside the cut box (above the floor, beside it, on its
    // faces and an ulp either side) are in range exactly when the entry box
    // holds them, as the definition has it, for every strategy.
    Scene s = two_quads_with_lights();
    s.lights.clear();
    std::mt19937 rng(31);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < 60; ++i) {
        const glm::vec3 position(12.0f * u(rng) - 1.0f, 0.5f * u(rng) - 0.25f, 12.0f * u(rng) - 1.0f);
        const float range = 0.5f + 4.0f * u(rng);
        s.lights.push_back(
            test_light(i, 4, position, range, 0.3f, rng, [&] { return glm::vec3(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f); }));
    }
    constexpr float kCutoff = 5.0f / 256.0f;
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    const LightSet brute(s, kCutoff, "brute", lo);
    const EntrySet& entries = brute.entries();
    const Box cut = entries.cut_box();
    std::vector<glm::vec3> points;
    for (int k = 0; k < 4000; ++k) {
        glm::vec3 p(12.0f * u(rng) - 1.0f, 0.0f, 12.0f * u(rng) - 1.0f);
        const int a = k % 3;
        const float face = (k / 3) % 2 ? cut.hi[a] : cut.lo[a];
        switch ((k / 6) % 4) {
        case 0: p[a] = face; break;                                 // on a face of the cut box
        case 1: p[a] = std::nextafter(face, -INFINITY); break;      // an ulp below it
        case 2: p[a] = std::nextafter(face, INFINITY); break;       // and above it
        default: p.y = 0.1f * u(rng) - 0.05f; break;                // just off the floor
        }
        points.push_back(p);
    }
    std::size_t outside_in_sphere = 0;
    for (const char* spec : {"hbig", "grid:16", "embree", "brute"}) {
        const LightSet set(s, kCutoff, spec, lo);
        std::vector<std::uint32_t> scratch, in, want;
        for (const glm::vec3 p : points) {
            want.clear();
            for (std::uint32_t e = 0; e < entries.size(); ++e) {
                const std::uint32_t i = entries.item(e);
                const PunctualLight& l = s.lights[i];
                const float r = light_radius(l, kCutoff);
                const glm::vec3 v = p - l.position;
                if (glm::dot(v, v) < r * r && !cut.contains(Vec3{p.x, p.y, p.z})) ++outside_in_sphere;
                if (in_range_by_definition(l, entries.box(e), r, p)) want.push_back(i);
            }
            std::sort(want.begin(), want.end());
            set.in_range(p, scratch, in);
            ASSERT_EQ(in, want) << spec << " at (" << p.x << ", " << p.y << ", " << p.z << ")";
        }
    }
    EXPECT_GT(outside_in_sphere, 1000u);  // the cut box decided some
}

TEST(Shading, LightsFourAtATimeAreBitIdenticalToOneByOne)
{
    // unshadowed_batch (SSE2 lanes) against unshadowed, bit for bit: point
    // and spot lights in front of, behind and exactly at the hit, inside and
    // past their range, over BSDFs from rough dielectrics to mirror-like
    // metals, and lists of 0 to 13 lights (full lanes and the rest).
    std::mt19937 rng(41);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const auto unit = [&] {
        const glm::vec3 v(2.0f * u(rng) - 1.0f, 2.0f * u(rng) - 1.0f, 2.0f * u(rng) - 1.0f);
        return glm::length(v) > 1e-3f ? glm::normalize(v) : glm::vec3(0, 0, 1);
    };
    const auto bits = [](float x) { return std::bit_cast<std::uint32_t>(x); };
    std::size_t lit = 0, dark = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        SurfaceHit hit;
        hit.p = glm::vec3(20.0f * u(rng) - 10.0f, 20.0f * u(rng) - 10.0f, 20.0f * u(rng) - 10.0f);
        hit.ng = unit();
        hit.ns = glm::normalize(hit.ng + 0.3f * unit());
        if (glm::dot(hit.ns, hit.ng) < 0.0f) hit.ns = -hit.ns;
        glm::vec3 wo = unit();
        if (glm::dot(wo, hit.ng) < 0.0f && trial % 5 != 0) wo = -wo;  // now and then from below: f is zero
        const float metallic = trial % 3 == 0 ? 0.0f : trial % 3 == 1 ? 1.0f : u(rng);
        const float roughness = trial % 4 == 0 ? 0.0f : trial % 4 == 1 ? 0.02f : u(rng);
        // glTF's dielectric, one of a random specular factor, or a coloured
        // F0 from a random ior (KHR_materials_specular and _ior).
        const float specular = trial % 7 == 0 ? 0.0f : u(rng);
        const DielectricFresnel dielectric =
            trial % 2 ? DielectricFresnel::gltf(specular)
                      : DielectricFresnel::gltf(specular, glm::vec3(3.0f * u(rng), u(rng), 2.0f * u(rng)), 1.0f + 2.0f * u(rng));
        const MetallicRoughnessBsdf bsdf(hit.ns, glm::vec3(u(rng), u(rng), u(rng)), metallic, roughness, dielectric);
        std::vector<ShadingLight> lights(std::size_t(trial % 14));
        for (std::size_t k = 0; k < lights.size(); ++k) {
            ShadingLight& l = lights[k];
            l.position = k % 9 == 8 ? hit.p : hit.p + (0.05f + 5.0f * u(rng)) * unit();  // one at the hit: d = 0
            l.radius = 0.1f + 6.0f * u(rng);
            l.intensity = glm::vec3(10.0f * u(rng), 10.0f * u(rng), 10.0f * u(rng));
            l.spot = u(rng) < 0.4f;
            l.direction = unit();
            l.cos_outer = std::cos(0.1f + 1.4f * u(rng));
            l.cos_inner = std::min(1.0f, l.cos_outer + 0.3f * u(rng));
        }
        std::vector<const ShadingLight*> ptrs;
        for (const ShadingLight& l : lights) ptrs.push_back(&l);
        std::vector<glm::vec3> batch(lights.size());
        unshadowed_batch(ptrs, hit, wo, bsdf, batch.data());
        for (std::size_t k = 0; k < lights.size(); ++k) {
            const glm::vec3 one = unshadowed(lights[k], hit, wo, bsdf);
            for (int c = 0; c < 3; ++c)
                ASSERT_EQ(bits(batch[k][c]), bits(one[c])) << "trial " << trial << " light " << k << " channel " << c << ": "
                                                           << batch[k][c] << " against " << one[c];
            (one.r + one.g + one.b > 0.0f ? lit : dark) += 1;
        }
    }
    EXPECT_GT(lit, 2000u);   // contributions of every kind were compared,
    EXPECT_GT(dark, 2000u);  // and the zeros of every early return
}

TEST(LightSet, NothingIsBuiltWithoutLightsInTheScene)
{
    Scene s = two_quads_with_lights();
    s.lights.resize(3);
    s.lights.erase(s.lights.begin());  // only the two culled ones
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    const LightSet set(s, 5.0f / 256.0f, "hbig", lo);
    EXPECT_EQ(set.entries().size(), 0u);
    EXPECT_EQ(set.entries().lookup(), nullptr);
    std::vector<std::uint32_t> scratch, in{7};
    EXPECT_EQ(set.in_range({5, 0, 5}, scratch, in), 0u);
    EXPECT_TRUE(in.empty());
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

TEST(LightSampling, OneLightIsUnbiasedAgainstAll)
{
    const auto dir = fresh_dir();
    const auto scene = many_lights_scene(dir);
    RenderRequest r;
    r.strategy = "hbig";
    r.frame.width = r.frame.height = 24;
    r.frame.spp = 32;
    r.integrator.max_depth = 0;
    const RenderImage all = render_file(scene, r);
    r.sampling.sampler = "one";
    const RenderImage one = render_file(scene, r);
    double a = 0, o = 0;
    for (std::size_t i = 0; i < all.rgba.size(); ++i)
        if (i % 4 != 3) {
            a += all.rgba[i];
            o += one.rgba[i];
        }
    EXPECT_GT(a, 0.0);
    EXPECT_NEAR(o / a, 1.0, 0.03);
}

TEST(ExrOutput, MetadataAndLayersAreWritten)
{
    const auto dir = fresh_dir();
    const std::filesystem::path out = dir / "m.exr";
    std::string err;
    ASSERT_EQ(run_hbig("render " + (std::filesystem::path(HBIG_SOURCE_DIR) / "scenes/cornell/cornell.glb").string() + " -o " +
                           out.string() + " --res 16x12 --spp 2 --build cpu --quiet --seed 9 --stats " + (dir / "s.json").string(),
                       &err),
              0)
        << err;
    const ExrImage image = read_exr(out.string());
    const ExrMetadata& meta = image.attributes;
    for (const char* key : {"renderTimeSeconds", "samplesPerPixel", "worldToCamera", "worldToNDC", "hbig:version", "hbig:scene",
                            "hbig:lights", "hbig:build", "hbig:seed", "hbig:time:render_s", "hbig:time:lights_build_s"})
        EXPECT_TRUE(meta.has(key)) << key;
    ASSERT_NE(meta.integer("samplesPerPixel"), nullptr);
    EXPECT_EQ(*meta.integer("samplesPerPixel"), 2);
    ASSERT_NE(meta.string("hbig:seed"), nullptr);
    EXPECT_EQ(*meta.string("hbig:seed"), "9");
    ASSERT_NE(meta.string("hbig:lights"), nullptr);
    EXPECT_EQ(*meta.string("hbig:lights"), "hbig");
    ASSERT_NE(meta.matrix("worldToCamera"), nullptr);
    for (const char* ch : {"R", "G", "B", "A", "Albedo.R", "Albedo.G", "Albedo.B", "N.X", "N.Y", "N.Z", "Z", "LightCandidates", "LightsInRange"})
        EXPECT_NE(std::find(image.channels.begin(), image.channels.end(), ch), image.channels.end()) << ch;
    EXPECT_TRUE(std::filesystem::exists(dir / "s.json"));
}

}  // namespace
}  // namespace hbig::test

namespace hbig::test {
namespace {

TEST(Determinism, ProfilingChangesNoPixelAndItsSharesAddUp)
{
    // --profile times the parts of every path: the image is the same, and
    // the shares of the path tracing time are each in [0, 1] and sum to 1.
    const auto dir = fresh_dir();
    const auto scene = many_lights_scene(dir);
    RenderRequest r = small_hbig_request();
    const RenderImage plain = render_file(scene, r);
    r.integrator.profile = true;
    const RenderResult profiled = render(render_job(scene, r));
    expect_same_image(profiled.image, plain, "profiled");
    const FrameProfile& p = profiled.counters.paths.profile;
    ASSERT_GT(p.total, 0u);
    EXPECT_GT(p.rays, 0u);
    EXPECT_GT(p.lookup, 0u);
    EXPECT_GT(p.shadows, 0u);
    EXPECT_EQ(p.decals, 0u) << "the scene has no decals";
    EXPECT_LE(p.rays + p.lookup + p.shadows + p.decals, p.total);
    EXPECT_EQ(p.rays + p.lookup + p.shadows + p.decals + p.shading(), p.total);
    // Off, nothing is timed.
    r.integrator.profile = false;
    EXPECT_EQ(render(render_job(scene, r)).counters.paths.profile.total, 0u);
    // The command line prints the shares and writes them to --stats.
    std::string err;
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + (dir / "p.exr").string() + " --res 24x24 --spp 1 --build cpu --profile --stats " +
                           (dir / "s.json").string(),
                       &err),
              0)
        << err;
    EXPECT_NE(err.find("hbig render: profile (share of path tracing, every thread): rays "), std::string::npos) << err;
    std::ifstream in(dir / "s.json");
    const std::string stats((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (const char* key : {"\"profile_share\"", "\"light_lookup\"", "\"shadow_rays\"", "\"shading\""})
        EXPECT_NE(stats.find(key), std::string::npos) << key << " in " << stats;
}

TEST(RenderCli, PlainProgressLinesAndATimeSummaryOffATerminal)
{
    const auto dir = fresh_dir();
    std::string err;
    ASSERT_EQ(run_hbig("render " + (std::filesystem::path(HBIG_SOURCE_DIR) / "scenes/cornell/cornell.glb").string() + " -o " +
                           (dir / "p.exr").string() + " --res 64x64 --spp 1 --build cpu",
                       &err),
              0)
        << err;
    EXPECT_NE(err.find("hbig render: 100% elapsed"), std::string::npos) << err;
    EXPECT_EQ(err.find('\r'), std::string::npos) << "no progress bar off a terminal";
    EXPECT_NE(err.find("hbig render: time load"), std::string::npos) << err;
    EXPECT_NE(err.find("wrote"), std::string::npos) << err;
}

}  // namespace
}  // namespace hbig::test
