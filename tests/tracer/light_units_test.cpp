// Light units and the dielectric Fresnel (docs/gltf.md "Units"; issue 31):
// KHR_lights_punctual's candela and lux read as W/sr and W/m^2 at 683 lm/W
// (and --light-units radiometric's old reading), recorded in the EXR and
// --stats; KHR_materials_specular (factor, colour, their textures) and
// KHR_materials_ior against the specifications' formulas; and a scene made
// and exported by Blender 3.4.1's own glTF exporter (tools/cycles/
// units_scene.py) against the closed form and against Cycles' image of it.
#include "tracer_util.h"

#include "output/exr_output.h"
#include "output/render_stats.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "shading/bsdf.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>

namespace hbig::test {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
const std::filesystem::path kBlenderDir = std::filesystem::path(HBIG_SOURCE_DIR) / "tests" / "tracer" / "blender_export";

/// A grey Lambertian plane y = 0 (rho 0.5, specular 0) seen from above, a
/// point light `candela` cd at height 1.5 and a sun of `lux` lux shining
/// straight down, written with the numbers as given (no conversion).
std::filesystem::path photometric_plane(const std::filesystem::path& dir, double candela, double lux)
{
    GltfBuilder g;
    MaterialDesc m;
    m.base_color = glm::vec4(0.5f, 0.5f, 0.5f, 1.0f);
    m.metallic = 0.0f;
    m.roughness = 1.0f;
    m.specular = 0.0f;
    const int mat = g.add_material(m);
    MeshBuilder plane;
    plane.add_quad({-4, 0, 4}, {4, 0, 4}, {4, 0, -4}, {-4, 0, -4});
    g.add_mesh("plane", plane, mat);
    g.add_camera("top", {0.0f, 4.0f, 0.01f}, {0.0f, 0.0f, 0.0f}, 0.9f, 1.0f);
    tinygltf::Model& model = g.model();
    g.add_point_light("lamp", {0.0f, 1.5f, 0.0f}, {1, 1, 1}, 1.0f);
    model.lights.back().intensity = candela;  // as a file from elsewhere gives it
    tinygltf::Light sun;
    sun.type = "directional";
    sun.name = "sun";
    sun.color = {1.0, 1.0, 1.0};
    sun.intensity = lux;
    model.lights.push_back(sun);
    tinygltf::Node n;
    n.name = "sun";
    n.rotation = {-std::sqrt(0.5), 0.0, 0.0, std::sqrt(0.5)};  // -Z turned to -Y: shining down
    tinygltf::Value::Object ext;
    ext["light"] = tinygltf::Value(int(model.lights.size() - 1));
    n.extensions["KHR_lights_punctual"] = tinygltf::Value(std::move(ext));
    model.nodes.push_back(n);
    model.scenes[0].nodes.push_back(int(model.nodes.size() - 1));
    const auto file = dir / "plane.glb";
    write_gltf_model(model, file);
    return file;
}

TEST(LightUnits, CandelaAndLuxAreReadAsWattsAt683LumensPerWatt)
{
    const auto dir = fresh_dir();
    const auto file = photometric_plane(dir, 5435.141306588225, 2049.0);  // Blender's 100 W point light and 3 W/m^2 sun
    const Scene s = load_scene(file);
    EXPECT_EQ(s.light_units, LightUnits::Photometric);
    ASSERT_EQ(s.lights.size(), 1u);
    ASSERT_EQ(s.directional_lights.size(), 1u);
    EXPECT_NEAR(s.lights[0].intensity.r, 100.0 / (4.0 * std::numbers::pi), 1e-5);
    EXPECT_EQ(s.directional_lights[0].irradiance.g, 3.0f);
    const Scene old = load_scene(file, {LightUnits::Radiometric});
    EXPECT_EQ(old.light_units, LightUnits::Radiometric);
    EXPECT_EQ(old.lights[0].intensity.r, float(5435.141306588225));
    EXPECT_EQ(old.directional_lights[0].irradiance.b, 2049.0f);
}

TEST(LightUnits, TheBuilderWritesCandelaThatReadBackExactly)
{
    // hbig scene's lights (and the tests') are given in W/sr and written as
    // candela; the default reading must give the same float back, so that
    // every image made before the units stays bit for bit.
    const auto dir = fresh_dir();
    GltfBuilder g;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-30.0f, 30.0f);
    std::vector<float> given;
    for (int i = 0; i < 500; ++i) {
        given.push_back(std::exp2(u(rng)));
        g.add_point_light("l" + std::to_string(i), {0, 0, float(i)}, {1, 1, 1}, given.back());
    }
    write_gltf_model(g.model(), dir / "lights.gltf");
    const Scene s = load_scene(dir / "lights.gltf");
    ASSERT_EQ(s.lights.size(), given.size());
    for (std::size_t i = 0; i < given.size(); ++i) EXPECT_EQ(s.lights[i].intensity.r, given[i]) << i;
    EXPECT_EQ(photometric(1.0f), kLumensPerWatt);
}

TEST(LightUnits, ThePlaneMatchesTheClosedFormAndTheOldReadingIs683TimesBrighter)
{
    const auto dir = fresh_dir();
    constexpr double kCandela = 2.0 * kLumensPerWatt, kLux = 0.25 * kLumensPerWatt;  // 2 W/sr, 0.25 W/m^2
    const auto file = photometric_plane(dir, kCandela, kLux);
    const RenderRequest r = plane_request();  // 32 x 32 pixel centres, direct light, no cutoff
    const RenderImage img = render_file(file, r);
    RenderJob job = render_job(file, r);
    job.reading.light_units = LightUnits::Radiometric;
    const RenderImage old = render(job).image;
    const Scene scene = load_scene(file);
    const PerspectiveCamera cam(scene.cameras[0], 32, 32);
    int checked = 0;
    for_each_plane_pixel(cam, 32, 3.9f, [&](int x, int y, const Ray&, glm::vec3 p) {
        const float d2 = p.x * p.x + p.z * p.z + 1.5f * 1.5f;
        const float expected = 0.5f / kPi * (2.0f * 1.5f / std::sqrt(d2) / d2 + 0.25f);
        const std::size_t i = (std::size_t(y) * 32 + std::size_t(x)) * 4;
        EXPECT_NEAR(img.rgba[i], expected, 1e-4f * expected) << x << "," << y;
        EXPECT_NEAR(old.rgba[i], 683.0f * expected, 1e-4f * 683.0f * expected) << x << "," << y;
        ++checked;
    });
    EXPECT_GT(checked, 500);
}

TEST(LightUnits, TheExrAndStatsRecordTheReadingAndABadOneIsRefused)
{
    const auto dir = fresh_dir();
    const auto file = photometric_plane(dir, 683.0, 0.0);
    for (const std::string units : {"photometric", "radiometric"}) {
        const auto out = dir / (units + ".exr"), stats = dir / (units + ".json");
        std::string err;
        const std::string flag = units == "photometric" ? "" : " --light-units radiometric";
        ASSERT_EQ(run_hbig("render " + file.string() + " -o " + out.string() + " --res 8x8 --spp 1 --quiet --stats " +
                               stats.string() + flag,
                           &err),
                  0)
            << err;
        const ExrImage img = read_exr(out.string());
        std::string recorded = "(missing)";
        for (const auto& [k, v] : img.attributes.strings)
            if (k == "hbig:lightUnits") recorded = v;
        EXPECT_EQ(recorded, units);
        std::ifstream in(stats);
        EXPECT_EQ(nlohmann::json::parse(in)["light_units"], units);
    }
    std::string err;
    EXPECT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "bad.exr").string() + " --light-units lumens", &err), 2);
    EXPECT_NE(err.find("--light-units"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.exr"));
}

// --- KHR_materials_specular and KHR_materials_ior -------------------------

TEST(DielectricFresnel, F0FollowsTheIorAndTheSpecularColourAndF90TheSpecularFactor)
{
    EXPECT_EQ(DielectricFresnel::f0_of_ior(1.5f), 0.04f);  // glTF's constant, exactly
    EXPECT_NEAR(DielectricFresnel::f0_of_ior(1.45f), (0.45 / 2.45) * (0.45 / 2.45), 1e-8);
    EXPECT_EQ(DielectricFresnel::f0_of_ior(1.0f), 0.0f);
    EXPECT_EQ(DielectricFresnel::f0_of_ior(0.0f), 1.0f);  // the specular-glossiness conversion
    const DielectricFresnel plain = DielectricFresnel::gltf(1.0f);
    EXPECT_EQ(plain.f0, glm::vec3(0.04f));
    EXPECT_EQ(plain.f90, 1.0f);
    const DielectricFresnel blender = DielectricFresnel::gltf(1.0f, glm::vec3(0.0f), 1.45f);  // Specular 0
    EXPECT_EQ(blender.f0, glm::vec3(0.0f));
    EXPECT_EQ(blender.f90, 1.0f);
    const DielectricFresnel c = DielectricFresnel::gltf(0.5f, {1.0f, 0.5f, 40.0f}, 1.5f);
    EXPECT_FLOAT_EQ(c.f0.r, 0.04f * 0.5f);
    EXPECT_FLOAT_EQ(c.f0.g, 0.02f * 0.5f);
    EXPECT_FLOAT_EQ(c.f0.b, 1.0f * 0.5f);  // min(0.04 x 40, 1), then the factor
    EXPECT_EQ(c.f90, 0.5f);
}

/// f(wo, wi) of a dielectric with base colour base for directions at polar
/// angle theta on either side of the normal (+z), in the xz plane.
glm::vec3 f_at(glm::vec3 base, float roughness, const DielectricFresnel& d, float theta_o, float theta_i)
{
    const MetallicRoughnessBsdf bsdf({0, 0, 1}, base, 0.0f, roughness, d);
    return bsdf.f({std::sin(theta_o), 0.0f, std::cos(theta_o)}, {-std::sin(theta_i), 0.0f, std::cos(theta_i)});
}

TEST(DielectricFresnel, TheBsdfIsSchlicksMixOfF0AndF90WithDiffuseWeightedByOneMinusMaxF)
{
    // A black base leaves the microfacet lobe alone, F(w) times what a
    // material of F = 1 everywhere (f0 = f90 = 1) reflects; a white one adds
    // the diffuse (1 - max F) / pi.
    for (const float roughness : {0.3f, 0.7f, 1.0f})
        for (const float theta : {0.0f, 0.6f, 1.2f, 1.55f}) {  // up to almost grazing: F near f90
            const glm::vec3 lobe = f_at(glm::vec3(0.0f), roughness, {glm::vec3(1.0f), 1.0f}, theta, theta);
            const float cos_h = std::cos(theta);  // h = n: wo . h = cos(theta)
            const float m = 1.0f - cos_h, w = m * m * m * m * m;
            for (const DielectricFresnel& d : {DielectricFresnel::gltf(1.0f), DielectricFresnel::gltf(0.6f, {1.0f, 0.25f, 0.0f}, 1.45f),
                                               DielectricFresnel::gltf(1.0f, glm::vec3(0.0f), 1.45f), DielectricFresnel::gltf(0.3f, glm::vec3(1.0f), 0.0f)}) {
                const glm::vec3 F = d.f0 + (glm::vec3(d.f90) - d.f0) * w;
                const float f_max = std::max({F.r, F.g, F.b});
                const glm::vec3 black = f_at(glm::vec3(0.0f), roughness, d, theta, theta);
                const glm::vec3 white = f_at(glm::vec3(1.0f), roughness, d, theta, theta);
                for (int c = 0; c < 3; ++c) {
                    EXPECT_NEAR(black[c], F[c] * lobe[c], 1e-5f * lobe[c] + 1e-7f) << roughness << " " << theta << " " << c;
                    EXPECT_NEAR(white[c], F[c] * lobe[c] + (1.0f - f_max) / kPi, 1e-5f * (lobe[c] + 1.0f)) << roughness << " " << theta;
                }
            }
        }
    // Normal incidence on a black dielectric: F0 D(1) G / 4 = F0 / (4 pi alpha^2).
    for (const float ior : {1.45f, 1.5f}) {
        const float alpha = 0.5f * 0.5f, f0 = DielectricFresnel::f0_of_ior(ior);
        const glm::vec3 f = f_at(glm::vec3(0.0f), 0.5f, DielectricFresnel::gltf(1.0f, glm::vec3(1.0f), ior), 0.0f, 0.0f);
        EXPECT_NEAR(f.g, f0 / (4.0f * kPi * alpha * alpha), 1e-5f) << ior;
    }
    // specular 0 (F0 = F90 = 0): Lambert, exactly.
    const glm::vec3 lambert = f_at(glm::vec3(0.8f, 0.5f, 0.2f), 0.4f, DielectricFresnel::gltf(0.0f), 0.9f, 0.3f);
    EXPECT_EQ(lambert, glm::vec3(0.8f, 0.5f, 0.2f) / kPi);
}

TEST(DielectricFresnel, SamplingStaysUnbiasedWhateverF0)
{
    // The GGX share of the samples follows F0 (none for F0 = 0): the
    // estimate of the directional albedo by BSDF sampling equals the
    // cosine-weighted quadrature of f.
    for (const DielectricFresnel& d : {DielectricFresnel::gltf(1.0f, glm::vec3(0.0f), 1.45f), DielectricFresnel::gltf(1.0f, glm::vec3(1.0f), 0.0f),
                                       DielectricFresnel::gltf(0.5f, {2.0f, 1.0f, 0.5f}, 1.5f)}) {
        const MetallicRoughnessBsdf bsdf({0, 0, 1}, glm::vec3(0.5f), 0.0f, 0.5f, d);
        const glm::vec3 wo = glm::normalize(glm::vec3(0.6f, 0.0f, 0.8f));
        std::mt19937 rng(3);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        double sampled = 0, quadrature = 0;
        constexpr int kN = 200000, kGrid = 400;
        for (int i = 0; i < kN; ++i)
            if (const auto s = bsdf.sample(wo, u(rng), u(rng), u(rng))) sampled += double(s->f.g) * s->wi.z / s->pdf;
        sampled /= kN;
        for (int i = 0; i < kGrid; ++i)  // midpoint rule over (cos theta, phi)
            for (int j = 0; j < kGrid; ++j) {
                const float ct = (float(i) + 0.5f) / kGrid, phi = 2.0f * kPi * (float(j) + 0.5f) / kGrid;
                const float st = std::sqrt(1.0f - ct * ct);
                quadrature += double(bsdf.f(wo, {st * std::cos(phi), st * std::sin(phi), ct}).g) * ct;
            }
        quadrature *= 2.0 * std::numbers::pi / (double(kGrid) * kGrid);
        EXPECT_NEAR(sampled, quadrature, 0.01 * quadrature) << d.f0.g << " " << d.f90;
    }
}

TEST(GltfSpecular, EveryFieldOfBothExtensionsIsRead)
{
    const auto dir = fresh_dir();
    // Two 1x1 PNGs: the specular texture's alpha 128/255, the colour's sRGB (255, 128, 0).
    const unsigned char strength[4] = {9, 9, 9, 128}, colour[4] = {255, 128, 0, 255};
    ASSERT_TRUE(write_test_image(dir / "strength.png", 1, 1, 4, PixelFormat::UInt8, strength));
    ASSERT_TRUE(write_test_image(dir / "colour.png", 1, 1, 4, PixelFormat::UInt8, colour));
    const std::string gltf = R"({"asset": {"version": "2.0"},
      "extensionsUsed": ["KHR_materials_specular", "KHR_materials_ior"],
      "images": [{"uri": "strength.png"}, {"uri": "colour.png"}],
      "textures": [{"source": 0}, {"source": 1}],
      "materials": [{"extensions": {
          "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [2, 1, 0.25],
                                     "specularTexture": {"index": 0}, "specularColorTexture": {"index": 1, "texCoord": 1}},
          "KHR_materials_ior": {"ior": 1.45}}},
        {"extensions": {"KHR_materials_ior": {"ior": 0}}}]})";
    write_text(dir / "m.gltf", gltf);
    std::vector<std::string> warnings;
    const Scene s = load_scene(dir / "m.gltf");
    ASSERT_GE(s.materials.size(), 2u);
    const Material& m = s.materials[0];
    EXPECT_EQ(m.specular, 0.5f);
    EXPECT_EQ(m.specular_color, glm::vec3(2.0f, 1.0f, 0.25f));
    EXPECT_EQ(m.ior, 1.45f);
    ASSERT_TRUE(m.specular_texture.valid());
    ASSERT_TRUE(m.specular_color_texture.valid());
    EXPECT_EQ(m.specular_color_texture.tex_coord, 1);
    EXPECT_NEAR(s.textures[std::size_t(m.specular_texture.texture)].texels[0].a, 128.0f / 255.0f, 1e-6f);  // alpha: linear
    const glm::vec4 c = s.textures[std::size_t(m.specular_color_texture.texture)].texels[0];
    EXPECT_NEAR(c.g, std::pow((128.0f / 255.0f + 0.055f) / 1.055f, 2.4f), 1e-5f);  // colour: sRGB decoded
    EXPECT_EQ(c.b, 0.0f);
    EXPECT_EQ(s.materials[1].ior, 0.0f);
    for (const std::string& w : s.warnings) EXPECT_EQ(w.find("KHR_materials_ior"), std::string::npos) << w;  // read, not ignored
    // An ior between 0 and 1 is what the extension's schema forbids.
    std::string bad = gltf;
    bad.replace(bad.find("\"ior\": 0}"), 9, "\"ior\": 0.5}");
    write_text(dir / "bad.gltf", bad);
    std::string err;
    EXPECT_EQ(run_hbig("render " + (dir / "bad.gltf").string() + " -o " + (dir / "bad.exr").string(), &err), 2);
    EXPECT_NE(err.find("materials[1].extensions.KHR_materials_ior.ior: must be 0 or at least 1"), std::string::npos) << err;
}

// --- a scene exported by Blender ------------------------------------------

/// Pixel boxes [x0, x1) x [y0, y1) of regions.json (units_scene.py).
std::array<int, 4> box(const nlohmann::json& j, const char* key)
{
    return {j[key][0].get<int>(), j[key][1].get<int>(), j[key][2].get<int>(), j[key][3].get<int>()};
}

TEST(BlenderExport, LightsEmissionAndSpecularZeroReadAsBlenderMeantThem)
{
    const Scene s = load_scene(kBlenderDir / "point" / "units.gltf");
    ASSERT_EQ(s.lights.size(), 1u);
    EXPECT_NEAR(s.lights[0].intensity.r, 100.0 / (4.0 * std::numbers::pi), 1e-5);  // 100 W
    const Scene spot = load_scene(kBlenderDir / "spot" / "units.gltf");
    ASSERT_EQ(spot.lights.size(), 1u);
    EXPECT_EQ(spot.lights[0].type, LightType::Spot);
    EXPECT_NEAR(spot.lights[0].intensity.r, 100.0 / (4.0 * std::numbers::pi), 1e-5);  // a spot is a masked point in Blender
    const Scene sun = load_scene(kBlenderDir / "sun" / "units.gltf");
    ASSERT_EQ(sun.directional_lights.size(), 1u);
    EXPECT_EQ(sun.directional_lights[0].irradiance.r, 3.0f);  // 3 W/m^2, written as 2,049 lux
    ASSERT_GE(s.materials.size(), 2u);
    EXPECT_EQ(s.materials[0].specular_color, glm::vec3(0.0f));  // Blender's Specular 0
    EXPECT_EQ(s.materials[0].ior, 1.45f);
    EXPECT_EQ(s.materials[1].emissive, glm::vec3(5.0f, 2.5f, 1.25f));  // strength 5, unconverted
}

TEST(BlenderExport, TheFloorAndPanelMatchTheClosedFormPixelByPixel)
{
    constexpr int kW = 160, kH = 120;
    RenderRequest r;
    r.frame.width = kW;
    r.frame.height = kH;
    r.frame.spp = 1;
    r.frame.jitter = false;
    r.integrator.max_depth = 0;
    r.sampling = LightSamplingChoice{};  // the default sampler and tau
    r.cutoff = std::nullopt;
    const RenderImage img = render_file(kBlenderDir / "point" / "units.gltf", r);
    const Scene scene = load_scene(kBlenderDir / "point" / "units.gltf");
    const PerspectiveCamera cam(scene.cameras[0], kW, kH);
    const double intensity = 5435.141306588225 / 683.0;  // the file's candela in W/sr
    int floor = 0, panel = 0;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            const Ray ray = cam.generate(float(x) + 0.5f, float(y) + 0.5f);
            const std::size_t i = (std::size_t(y) * kW + std::size_t(x)) * 4;
            // The panel: 0.4 m square at (1, 0.02, -0.55), facing up; its inner part.
            const glm::vec3 q = ray.origin + ray.direction * ((0.02f - ray.origin.y) / ray.direction.y);
            if (std::fabs(q.x - 1.0f) < 0.15f && std::fabs(q.z + 0.55f) < 0.15f) {
                EXPECT_NEAR(img.rgba[i], 5.0f, 5e-4f) << x << "," << y;
                EXPECT_NEAR(img.rgba[i + 1], 2.5f, 2.5e-4f);
                EXPECT_NEAR(img.rgba[i + 2], 1.25f, 1.25e-4f);
                ++panel;
                continue;
            }
            // The floor away from the panel and its shadow: Lambert (F0 = 0;
            // F90's Schlick term is below 1e-6 at these angles).
            const glm::vec3 p = ray.origin + ray.direction * (-ray.origin.y / ray.direction.y);
            if (std::fabs(p.x - 1.0f) < 0.3f && std::fabs(p.z + 0.55f) < 0.3f) continue;
            const double d2 = double(p.x) * p.x + double(p.z) * p.z + 4.0;
            const double expected = 0.5 / std::numbers::pi * intensity * (2.0 / std::sqrt(d2)) / d2;
            EXPECT_NEAR(img.rgba[i], expected, 2e-4 * expected) << x << "," << y;
            ++floor;
        }
    EXPECT_GT(floor, 15000);
    EXPECT_GT(panel, 20);
}

TEST(BlenderExport, TheImageMatchesCyclesWithinOnePercent)
{
    // cycles.exr: Cycles' render of the same scene in Blender 3.4.1 (CPU, 64
    // spp, direct light only, box filter; tools/cycles/units_scene.py), with
    // a point light, a spot or a sun. Cycles 3.4's spot also falls off as the
    // cosine from its axis inside the cone (its image is the point light's
    // times that cosine, measured); glTF's does not, so the spot's floor
    // reads 1.0067 here (0.3% to 1% over the box, 8.5 degrees off axis at most).
    for (const char* variant : {"point", "spot", "sun"}) {
        const auto dir = kBlenderDir / variant;
        RenderRequest r;
        r.frame.width = 160;
        r.frame.height = 120;
        r.frame.spp = 64;
        r.integrator.max_depth = 0;
        r.sampling = LightSamplingChoice{};
        r.cutoff = std::nullopt;
        const RenderImage img = render_file(dir / "units.gltf", r);
        const ExrImage cycles = read_exr((dir / "cycles.exr").string());
        ASSERT_EQ(cycles.width, 160);
        ASSERT_EQ(cycles.height, 120);
        std::ifstream in(dir / "regions.json");
        const nlohmann::json regions = nlohmann::json::parse(in);
        for (const char* key : {"floor", "panel"}) {
            const auto [x0, x1, y0, y1] = box(regions, key);
            ASSERT_LT(x0, x1);
            ASSERT_LT(y0, y1);
            double ours = 0, theirs = 0;
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x)
                    for (int c = 0; c < 3; ++c) {
                        ours += img.rgba[(std::size_t(y) * 160 + std::size_t(x)) * 4 + std::size_t(c)];
                        theirs += cycles.at(x, y, std::string(1, "RGB"[c]));
                    }
            EXPECT_NEAR(ours / theirs, 1.0, 0.01) << variant << " " << key << ": hbig " << ours << " against Cycles' " << theirs;
        }
    }
}

}  // namespace
}  // namespace hbig::test
