// Directional lights and the environment light (DESIGN.md §6, §7) against
// closed forms: a sun over a plane, a constant environment over a plane, a
// white furnace, an importance-sampled image against quadrature; the
// lat-long mapping; MIS against environment sampling alone; no lookup
// structure for infinite lights; bad --env input.
#include "tracer_util.h"

#include "output/exr_output.h"
#include "render/environment.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <numbers>

namespace hbig::test {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

/// Appends a KHR_lights_punctual directional light shining along dir, of
/// irradiance `irradiance` W/m^2 (written as lux).
void add_sun(tinygltf::Model& model, glm::vec3 dir, glm::vec3 color, float irradiance)
{
    tinygltf::Light l;
    l.type = "directional";
    l.name = "sun";
    l.color = {color.r, color.g, color.b};
    l.intensity = photometric(irradiance);
    model.lights.push_back(l);
    // A rotation whose -Z axis is dir.
    const glm::vec3 z = -glm::normalize(dir);
    const glm::vec3 up = std::fabs(z.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    const glm::vec3 x = glm::normalize(glm::cross(up, z)), y = glm::cross(z, x);
    tinygltf::Node n;
    n.name = "sun";
    n.matrix = {x.x, x.y, x.z, 0, y.x, y.y, y.z, 0, z.x, z.y, z.z, 0, 0, 5, 0, 1};
    tinygltf::Value::Object ext;
    ext["light"] = tinygltf::Value(int(model.lights.size() - 1));
    n.extensions["KHR_lights_punctual"] = tinygltf::Value(ext);
    model.nodes.push_back(n);
    model.scenes[0].nodes.push_back(int(model.nodes.size() - 1));
    if (std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), "KHR_lights_punctual") == model.extensionsUsed.end())
        model.extensionsUsed.push_back("KHR_lights_punctual");
}

/// A diffuse plane y = 0 of albedo rho (no specular) seen from above, and nothing else.
GltfBuilder plane_model(float rho)
{
    GltfBuilder g;
    MeshBuilder plane;
    plane.add_quad({-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, {-20, 0, -20});
    MaterialDesc m{"diffuse", {rho, rho, rho, 1.0f}, 0.0f, 1.0f, {}};
    m.specular = 0.0f;
    g.add_mesh("plane", plane, g.add_material(m));
    g.add_camera("top", {0.0f, 6.0f, 3.0f}, {0.0f, 0.0f, 0.0f}, 1.0f, 1.0f);
    return g;
}

RenderRequest exact_request(int size, int depth)
{
    RenderRequest r;
    r.frame.width = r.frame.height = size;
    r.frame.spp = 1;
    r.frame.jitter = false;
    r.integrator.max_depth = depth;
    return r;
}

/// Mean red value over the pixels whose centre ray meets the plane within 15 units.
double plane_mean(const RenderImage& img, const Scene& scene, int size)
{
    const PerspectiveCamera cam(scene.cameras[0], size, size);
    double sum = 0;
    int n = 0;
    for_each_plane_pixel(cam, size, 15.0f, [&](int x, int y, const Ray&, glm::vec3) {
        sum += img.rgba[(std::size_t(y) * std::size_t(size) + std::size_t(x)) * 4];
        ++n;
    });
    EXPECT_GT(n, size * size / 4);
    return sum / n;
}

void write_env_exr(const std::filesystem::path& file, int w, int h, const std::vector<glm::vec3>& texels)
{
    std::string why;
    ASSERT_TRUE(write_test_image(file, w, h, 3, PixelFormat::Float, texels.data(), &why)) << why;
}

TEST(DirectionalLight, SunOverDiffusePlaneIsExactAndBuildsNoLightStructure)
{
    // L = rho / pi * E * cos(theta), no shadow (nothing above the plane).
    const auto dir = fresh_dir();
    constexpr float rho = 0.6f, E = 3.0f;
    const glm::vec3 sun_dir = glm::normalize(glm::vec3(0.3f, -1.0f, 0.5f));
    GltfBuilder g = plane_model(rho);
    add_sun(g.model(), sun_dir, {1.0f, 0.5f, 0.25f}, E);
    write_gltf_model(g.model(), dir / "sun.glb");
    const Scene scene = load_scene(dir / "sun.glb");
    ASSERT_EQ(scene.directional_lights.size(), 1u);
    EXPECT_TRUE(scene.lights.empty());
    EXPECT_NEAR(glm::dot(scene.directional_lights[0].direction, sun_dir), 1.0f, 1e-5f);

    for (int depth : {0, 3}) {
        const RenderResult r = render(render_job(dir / "sun.glb", exact_request(32, depth)));
        EXPECT_EQ(r.lights.entries, 0u);
        EXPECT_FALSE(r.lights.stats.has_value()) << "a scene with only a sun builds no light structure";
        EXPECT_EQ(r.directional_lights, 1u);
        const float cos_theta = -sun_dir.y;
        const PerspectiveCamera cam(scene.cameras[0], 32, 32);
        int n = 0;
        for_each_plane_pixel(cam, 32, 19.0f, [&](int x, int y, const Ray&, glm::vec3) {
            const std::size_t i = std::size_t(y) * 32 + std::size_t(x);
            for (int c = 0; c < 3; ++c) {
                const float expected = rho / kPi * E * cos_theta * (c == 0 ? 1.0f : c == 1 ? 0.5f : 0.25f);
                EXPECT_NEAR(r.image.rgba[i * 4 + std::size_t(c)], expected, 1e-5f) << x << "," << y << " depth " << depth;
                EXPECT_NEAR(r.image.sun[i * 3 + std::size_t(c)], expected, 1e-5f);
            }
            ++n;
        });
        EXPECT_GT(n, 200);
        EXPECT_EQ(r.counters.paths.shadow_rays, r.counters.paths.shading_points) << "one shadow ray per shading point";
        for (const std::string& w : r.warnings) EXPECT_EQ(w.find("nothing emits light"), std::string::npos) << w;
    }
}

TEST(DirectionalLight, OccluderCastsAShadowAndASunBelowTheHorizonIsDark)
{
    const auto dir = fresh_dir();
    GltfBuilder g = plane_model(0.5f);
    MeshBuilder roof;  // a square 1 unit above the origin, facing up
    roof.add_quad({-1, 1, 1}, {1, 1, 1}, {1, 1, -1}, {-1, 1, -1});
    g.add_mesh("roof", roof, 0);
    add_sun(g.model(), {0, -1, 0}, {1, 1, 1}, 2.0f);
    write_gltf_model(g.model(), dir / "shadow.glb");
    const RenderImage img = render(render_job(dir / "shadow.glb", exact_request(48, 0))).image;
    const Scene scene = load_scene(dir / "shadow.glb");
    const PerspectiveCamera cam(scene.cameras[0], 48, 48);
    int shadowed = 0, lit = 0;
    for_each_plane_pixel(cam, 48, 10.0f, [&](int x, int y, const Ray& ray, glm::vec3 p) {
        // Pixels that see the plane past the roof's edge (the roof hides |x|,|z| < 1 near the centre).
        const float t_roof = (1.0f - ray.origin.y) / ray.direction.y;
        const glm::vec3 q = ray.origin + t_roof * ray.direction;
        if (std::fabs(q.x) <= 1.05f && std::fabs(q.z) <= 1.05f) return;  // sees the roof
        const float v = img.rgba[(std::size_t(y) * 48 + std::size_t(x)) * 4];
        if (std::fabs(p.x) < 0.95f && std::fabs(p.z) < 0.95f) {
            EXPECT_EQ(v, 0.0f) << "under the roof at " << p.x << "," << p.z;
            ++shadowed;
        } else if (std::fabs(p.x) > 1.05f || std::fabs(p.z) > 1.05f) {
            EXPECT_NEAR(v, 0.5f / kPi * 2.0f, 1e-5f);
            ++lit;
        }
    });
    EXPECT_GT(lit, 100);
    EXPECT_GT(shadowed, 0);

    GltfBuilder below = plane_model(0.5f);
    add_sun(below.model(), {0, 1, 0}, {1, 1, 1}, 2.0f);  // shining up from under the plane: lights its underside only
    write_gltf_model(below.model(), dir / "below.glb");
    const RenderResult r = render(render_job(dir / "below.glb", exact_request(16, 0)));
    for (std::size_t i = 0; i < r.image.rgba.size(); i += 4) EXPECT_EQ(r.image.rgba[i], 0.0f);
    EXPECT_EQ(r.counters.paths.shadow_rays, 0u) << "no shadow ray for a light that cannot contribute";
}

TEST(Environment, LatLongMappingFollowsTheDesign)
{
    // Centre column looks down -Z, its right half towards +X, the top row is +Y.
    EXPECT_NEAR(Environment::direction_to_uv({0, 0, -1}).x, 0.5f, 1e-6f);
    EXPECT_NEAR(Environment::direction_to_uv({0, 0, -1}).y, 0.5f, 1e-6f);
    EXPECT_NEAR(Environment::direction_to_uv({1, 0, 0}).x, 0.75f, 1e-6f);
    EXPECT_NEAR(Environment::direction_to_uv({-1, 0, 0}).x, 0.25f, 1e-6f);
    EXPECT_NEAR(Environment::direction_to_uv({0, 1, 0}).y, 0.0f, 1e-6f);
    EXPECT_NEAR(Environment::direction_to_uv({0, -1, 0}).y, 1.0f, 1e-6f);
    for (float u = 0.01f; u < 1.0f; u += 0.07f)
        for (float v = 0.02f; v < 1.0f; v += 0.09f) {
            const glm::vec2 back = Environment::direction_to_uv(Environment::uv_to_direction({u, v}));
            EXPECT_NEAR(back.x, u, 1e-5f);
            EXPECT_NEAR(back.y, v, 1e-5f);
        }
}

TEST(Environment, SampleDensityIsNormalizedAndMatchesPdf)
{
    std::vector<glm::vec3> texels(32 * 16, glm::vec3(0.1f));
    for (int y = 3; y < 6; ++y)
        for (int x = 20; x < 24; ++x) texels[std::size_t(y) * 32 + std::size_t(x)] = glm::vec3(50.0f, 20.0f, 5.0f);
    texels[15 * 32 + 31] = glm::vec3(0.0f);  // a black texel next to non-black ones
    const auto env = Environment::image(32, 16, texels);
    Rng rng(1, 2, 3, 4);
    double integral = 0;
    int disagree = 0;
    constexpr int n = 200000;
    for (int k = 0; k < n; ++k) {
        const EnvironmentSample s = env->sample(rng.uniform(), rng.uniform());
        ASSERT_GT(s.pdf, 0.0f);
        EXPECT_NEAR(glm::length(s.wi), 1.0f, 1e-5f);
        // pdf() agrees with sample() but where float rounding of the
        // direction moves it across a texel edge.
        disagree += std::fabs(env->pdf(s.wi) / s.pdf - 1.0f) > 2e-3f;
        // Uniform sphere directions: E[pdf * 4 pi] = 1.
        const float z = 1.0f - 2.0f * rng.uniform(), r = std::sqrt(std::max(0.0f, 1.0f - z * z)), phi = 2.0f * kPi * rng.uniform();
        integral += double(env->pdf({r * std::cos(phi), z, r * std::sin(phi)})) * 4.0 * kPi;
    }
    EXPECT_NEAR(integral / n, 1.0, 0.02);
    EXPECT_LT(disagree, n / 5000);
    const auto flat = Environment::constant({0.5f, 0.5f, 0.5f});
    EXPECT_FLOAT_EQ(flat->pdf({0, 1, 0}), 1.0f / (4.0f * kPi));
    EXPECT_TRUE(Environment::constant(glm::vec3(0.0f))->black());
}

TEST(Environment, ConstantEnvironmentOverDiffusePlaneGivesAlbedoTimesRadiance)
{
    // A plane alone under L_env sees the whole upper hemisphere: L = rho * L_env.
    const auto dir = fresh_dir();
    constexpr float rho = 0.7f, Le = 2.0f;
    write_gltf_model(plane_model(rho).model(), dir / "plane.glb");
    const Scene scene = load_scene(dir / "plane.glb");
    for (int depth : {0, 1, 4}) {
        RenderRequest r = exact_request(32, depth);
        r.frame.spp = 64;
        r.frame.jitter = true;
        RenderJob job = render_job(dir / "plane.glb", r);
        job.environment.color = glm::vec3(Le);
        const RenderResult res = render(job);
        EXPECT_NEAR(plane_mean(res.image, scene, 32), rho * Le, 0.01 * rho * Le) << "depth " << depth;
        EXPECT_EQ(res.environment, "color 2,2,2");
        for (const std::string& w : res.warnings) EXPECT_EQ(w.find("nothing emits light"), std::string::npos) << w;
    }
}

TEST(Environment, WhiteFurnaceGivesTheEnvironment)
{
    // A white Lambertian sphere under a constant environment: every pixel,
    // on the sphere or past it, is the environment's radiance.
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder sphere;
    sphere.add_sphere({0, 0, 0}, 1.0f, 64, 32);
    MaterialDesc m{"white", {1, 1, 1, 1}, 0.0f, 1.0f, {}};
    m.specular = 0.0f;
    g.add_mesh("sphere", sphere, g.add_material(m));
    g.add_camera("cam", {0, 0, 3.0f}, {0, 0, 0}, 0.9f, 1.0f);
    write_gltf_model(g.model(), dir / "furnace.glb");
    RenderRequest r = exact_request(24, 50);
    r.frame.spp = 64;
    r.frame.jitter = true;
    RenderJob job = render_job(dir / "furnace.glb", r);
    job.environment.color = glm::vec3(0.5f);
    job.environment.intensity = 2.0f;  // radiance 1
    const RenderImage img = render(job).image;
    double sum = 0;
    int hits = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
        sum += img.rgba[i];
        if (img.rgba[i + 3] > 0) ++hits;
        if (img.rgba[i + 3] == 0) {
            EXPECT_FLOAT_EQ(img.rgba[i], 1.0f) << "a miss sees the environment";
        }
    }
    EXPECT_GT(hits, 100);
    EXPECT_NEAR(sum / double(img.rgba.size() / 4), 1.0, 0.01);
}

TEST(Environment, ImportanceSampledImageMatchesQuadratureWithAndWithoutMis)
{
    // A plane facing up under a lat-long image with a bright patch: L =
    // rho / pi * E, E = integral of L_env(w) cos over the upper hemisphere,
    // here by a fine midpoint rule over (u, v) independent of the sampler.
    const auto dir = fresh_dir();
    constexpr int W = 64, H = 32;
    std::vector<glm::vec3> texels(W * H, glm::vec3(0.05f, 0.1f, 0.2f));
    for (int y = 6; y < 10; ++y)
        for (int x = 40; x < 44; ++x) texels[std::size_t(y) * W + std::size_t(x)] = glm::vec3(400.0f, 300.0f, 200.0f);
    write_env_exr(dir / "sky.exr", W, H, texels);
    const auto env = Environment::load(dir / "sky.exr", 1.0f);
    double E = 0;
    constexpr int qu = 2048, qv = 1024;
    for (int j = 0; j < qv / 2; ++j)  // the upper hemisphere: v < 0.5
        for (int i = 0; i < qu; ++i) {
            const glm::vec2 uv((float(i) + 0.5f) / qu, (float(j) + 0.5f) / qv);
            const glm::vec3 d = Environment::uv_to_direction(uv);
            const double dw = (2.0 * kPi / qu) * (kPi / qv) * std::sin(double(uv.y) * kPi);
            E += double(env->radiance(d).r) * double(d.y) * dw;
        }
    constexpr float rho = 0.5f;
    write_gltf_model(plane_model(rho).model(), dir / "plane.glb");
    const Scene scene = load_scene(dir / "plane.glb");
    for (int depth : {0, 2}) {  // 0: environment sampling alone (weight 1); 2: MIS with BSDF sampling
        RenderRequest r = exact_request(32, depth);
        r.frame.spp = 64;
        r.frame.jitter = true;
        RenderJob job = render_job(dir / "plane.glb", r);
        job.environment.file = dir / "sky.exr";
        const RenderResult res = render(job);
        EXPECT_NEAR(plane_mean(res.image, scene, 32) / (rho / kPi * E), 1.0, 0.02) << "depth " << depth;
        EXPECT_EQ(res.environment, (dir / "sky.exr").string());
    }
}

TEST(Environment, CameraLookingDownMinusZSeesTheImageCentre)
{
    // No geometry: the default camera frames the unit cube from +Z looking
    // down -Z, so the centre pixel sees texel (W/2, H/2) of the image.
    const auto dir = fresh_dir();
    constexpr int W = 8, H = 4;
    std::vector<glm::vec3> texels(W * H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) texels[std::size_t(y) * W + std::size_t(x)] = glm::vec3(float(x), float(y), 1.0f);
    write_env_exr(dir / "grid.exr", W, H, texels);
    write_text(dir / "empty.gltf", R"({"asset":{"version":"2.0"},"scenes":[{}],"scene":0})");
    RenderRequest r = exact_request(1, 0);
    RenderJob job = render_job(dir / "empty.gltf", r);
    job.environment.file = dir / "grid.exr";
    const RenderResult res = render(job);
    // Bilinear between texel centres at (u, v) = (0.5, 0.5): x = 3.5, y = 1.5.
    EXPECT_NEAR(res.image.rgba[0], 3.5f, 1e-3f);
    EXPECT_NEAR(res.image.rgba[1], 1.5f, 1e-3f);
    EXPECT_EQ(res.image.rgba[3], 0.0f) << "alpha is coverage; the environment is background";
}

TEST(Environment, ExactStrategiesStayIdenticalWithSunAndSky)
{
    const auto dir = fresh_dir();
    const auto file = many_lights_scene(dir);
    tinygltf::Model model = load_gltf_model(file);
    add_sun(model, {0.2f, -1.0f, 0.1f}, {1, 1, 1}, 1.0f);
    write_gltf_model(model, dir / "sunny.glb");
    RenderRequest r;
    r.frame.width = r.frame.height = 16;
    r.frame.spp = 2;
    r.integrator.max_depth = 2;
    r.strategy = "brute";
    RenderJob job = render_job(dir / "sunny.glb", r);
    job.environment.color = glm::vec3(0.2f, 0.3f, 0.4f);
    const RenderImage brute = render(job).image;
    job.lookups.lights = "hbig";
    expect_same_image(brute, render(job).image, "hbig with a sun and an environment");
    job.threads = 1;
    expect_same_image(brute, render(job).image, "one thread");
}

TEST(Environment, BadEnvironmentInputIsRefusedWithNoOutput)
{
    const auto dir = fresh_dir();
    const std::string scene = (std::filesystem::path(HBIG_SOURCE_DIR) / "scenes/cornell/cornell.glb").string();
    std::vector<glm::vec3> nan_texels(4 * 2, glm::vec3(1.0f));
    nan_texels[5].g = std::nanf("");
    write_env_exr(dir / "nan.exr", 4, 2, nan_texels);
    write_text(dir / "junk.hdr", "not an image");
    const std::string out = (dir / "out.exr").string();
    struct Case {
        std::string args, message;
    };
    for (const Case& c : std::vector<Case>{{"--env " + (dir / "missing.exr").string(), "missing.exr"},
                                           {"--env " + (dir / "nan.exr").string(), "(1, 1) is not finite"},
                                           {"--env " + (dir / "junk.hdr").string(), "junk.hdr"},
                                           {"--env " + (dir / "nan.exr").string() + " --env-color 1,1,1", "give one environment"},
                                           {"--env-color 1,2", "--env-color"},
                                           {"--env-color 1,-2,3", "--env-color"},
                                           {"--env-color 1,nan,3", "--env-color"},
                                           {"--env-color 1,1,1 --env-intensity -1", "--env-intensity"}}) {
        std::string err;
        EXPECT_EQ(run_hbig("render " + scene + " -o " + out + " --res 8x8 --spp 1 --build cpu --quiet " + c.args, &err), 2) << c.args;
        EXPECT_NE(err.find(c.message), std::string::npos) << c.args << ": " << err;
        EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
    }
    EXPECT_EQ(file_count(dir), 2u) << "nothing but the two input files";
}

TEST(Environment, CliWritesLayersAndMetadata)
{
    const auto dir = fresh_dir();
    GltfBuilder g = plane_model(0.5f);
    add_sun(g.model(), {0, -1, 0}, {1, 1, 1}, 1.0f);
    write_gltf_model(g.model(), dir / "sun.glb");
    const std::filesystem::path out = dir / "o.exr";
    std::string err;
    ASSERT_EQ(run_hbig("render " + (dir / "sun.glb").string() + " -o " + out.string() +
                           " --res 8x8 --spp 1 --build cpu --quiet --env-color 0.1,0.2,0.3 --env-intensity 2 --stats " +
                           (dir / "s.json").string(),
                       &err),
              0)
        << err;
    const ExrImage image = read_exr(out.string());
    const ExrMetadata& meta = image.attributes;
    ASSERT_NE(meta.string("hbig:environment"), nullptr);
    EXPECT_EQ(*meta.string("hbig:environment"), "color 0.2,0.4,0.6");
    ASSERT_NE(meta.real("hbig:environmentIntensity"), nullptr);
    EXPECT_FLOAT_EQ(*meta.real("hbig:environmentIntensity"), 2.0f);
    ASSERT_NE(meta.integer("hbig:directionalLights"), nullptr);
    EXPECT_EQ(*meta.integer("hbig:directionalLights"), 1);
    for (const char* ch : {"Sun.R", "Sun.G", "Sun.B", "Environment.R", "Environment.G", "Environment.B"})
        EXPECT_NE(std::find(image.channels.begin(), image.channels.end(), ch), image.channels.end()) << ch;
}

}  // namespace
}  // namespace hbig::test
