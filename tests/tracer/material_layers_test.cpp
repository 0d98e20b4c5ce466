// The lobes of glTF's material extensions (shading/bsdf.h BsdfLayers,
// docs/gltf.md "Materials"): KHR_materials_transmission (thin-walled and,
// with KHR_materials_volume, refracting with Beer-Lambert absorption),
// KHR_materials_clearcoat, KHR_materials_sheen and the specular-glossiness
// conversion. The BSDF is checked on its own (white furnaces by quadrature,
// its sampling against its density, reciprocity, the exact Fresnel's closed
// forms) and in renders against closed forms: a glass slab's series of
// reflections, a glass sphere in a white furnace, a thin pane's tint, and
// shadow rays that glass blocks.
#include "tracer_util.h"

#include "render/environment.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/mesh_builder.h"
#include "shading/bsdf.h"
#include "shading/rng.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>
#include <random>

namespace hbig::test {
namespace {

constexpr double kPi = std::numbers::pi;

struct Lobes {
    explicit Lobes(const char* n) : name(n) {}
    const char* name;
    glm::vec3 base{1.0f};
    float metallic = 0.0f, roughness = 0.5f;
    BsdfLayers layers;
};

MetallicRoughnessBsdf make(const Lobes& l, glm::vec3 n = {0, 0, 1})
{
    return MetallicRoughnessBsdf(n, l.base, l.metallic, l.roughness, DielectricFresnel::gltf(1.0f, glm::vec3(1.0f), 1.5f), &l.layers);
}

glm::vec3 direction(double cos_t, double phi)
{
    const double s = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
    return glm::vec3(float(s * std::cos(phi)), float(s * std::sin(phi)), float(cos_t));
}

/// Midpoint quadrature over the whole sphere of f |cos| (green channel) and
/// of the density; below: the transmitted part of the first.
struct Quadrature {
    double albedo = 0, below = 0, pdf = 0;
};
Quadrature quadrature(const MetallicRoughnessBsdf& b, glm::vec3 wo)
{
    constexpr int kT = 600, kP = 300;
    Quadrature q;
    const double cell = (2.0 / kT) * (2.0 * kPi / kP);
    for (int i = 0; i < kT; ++i) {
        const double c = -1.0 + (i + 0.5) * 2.0 / kT;
        for (int j = 0; j < kP; ++j) {
            const glm::vec3 wi = direction(c, (j + 0.5) * 2.0 * kPi / kP);
            const double f = double(b.f(wo, wi).g) * std::fabs(c) * cell;
            q.albedo += f;
            if (c < 0) q.below += f;
            q.pdf += double(b.pdf(wo, wi)) * cell;
        }
    }
    return q;
}

/// The importance-sampled estimate of the albedo (green), its standard
/// error, and the share of samples that gave a direction.
struct Sampled {
    double albedo = 0, error = 0, valid = 0;
};
Sampled sampled(const MetallicRoughnessBsdf& b, glm::vec3 wo, int n = 200000)
{
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    double sum = 0, sum2 = 0;
    int valid = 0;
    for (int k = 0; k < n; ++k) {
        const float u0 = u(rng), u1 = u(rng), u2 = u(rng);
        const std::optional<BsdfSample> s = b.sample(wo, u0, u1, u2);
        if (!s) continue;
        ++valid;
        // The sample's own f and pdf are what eval gives for its direction.
        EXPECT_EQ(s->f, b.f(wo, s->wi));
        EXPECT_EQ(s->pdf, b.pdf(wo, s->wi));
        const double x = double(s->f.g) * std::fabs(double(s->wi.z)) / double(s->pdf);
        sum += x;
        sum2 += x * x;
    }
    Sampled r;
    r.albedo = sum / n;
    r.error = std::sqrt(std::max(0.0, sum2 / n - r.albedo * r.albedo) / n);
    r.valid = double(valid) / n;
    return r;
}

std::vector<Lobes> configurations()
{
    std::vector<Lobes> c;
    Lobes thin{"thin rough glass"};
    thin.layers.transmission = 1.0f;
    c.push_back(thin);
    Lobes volume{"refracting rough glass, from outside"};
    volume.layers.transmission = 1.0f;
    volume.layers.thin = false;
    volume.layers.eta = 1.5f;
    volume.roughness = 0.4f;
    c.push_back(volume);
    Lobes half{"half transmitting, part metal"};
    half.base = {0.9f, 0.8f, 0.6f};
    half.metallic = 0.3f;
    half.roughness = 0.6f;
    half.layers.transmission = 0.5f;
    half.layers.thin = false;
    c.push_back(half);
    Lobes coat{"clearcoat over white diffuse"};
    coat.roughness = 1.0f;
    coat.layers.clearcoat = 1.0f;
    coat.layers.clearcoat_roughness = 0.3f;
    c.push_back(coat);
    Lobes tilted{"clearcoat with its own normal over glossy metal"};
    tilted.metallic = 1.0f;
    tilted.roughness = 0.4f;
    tilted.layers.clearcoat = 0.8f;
    tilted.layers.clearcoat_roughness = 0.35f;
    tilted.layers.clearcoat_normal = glm::normalize(glm::vec3(0.2f, -0.1f, 1.0f));
    c.push_back(tilted);
    for (const float r : {0.3f, 0.6f, 1.0f}) {
        Lobes sheen{"sheen over white diffuse"};
        sheen.roughness = 1.0f;
        sheen.layers.sheen_color = glm::vec3(1.0f);
        sheen.layers.sheen_roughness = r;
        c.push_back(sheen);
    }
    Lobes all{"every lobe"};
    all.base = {0.8f, 0.9f, 1.0f};
    all.metallic = 0.2f;
    all.roughness = 0.5f;
    all.layers.transmission = 0.6f;
    all.layers.thin = true;
    all.layers.clearcoat = 0.7f;
    all.layers.clearcoat_roughness = 0.4f;
    all.layers.sheen_color = {0.6f, 0.8f, 1.0f};
    all.layers.sheen_roughness = 0.5f;
    c.push_back(all);
    return c;
}

TEST(MaterialLayers, WhiteFurnaceOfEveryLobeStaysAtOrBelowOne)
{
    // Incoming radiance 1 from every direction: what leaves towards wo is
    // the albedo, at most 1 (single-scattering microfacets lose some). Wo
    // outside, so the refraction's 1 / eta^2 only lowers it.
    for (const Lobes& l : configurations()) {
        const MetallicRoughnessBsdf b = make(l);
        for (const double c : {0.95, 0.5, 0.15}) {
            const glm::vec3 wo = direction(c, 0.3);
            const Quadrature q = quadrature(b, wo);
            EXPECT_LE(q.albedo, 1.0 + 2e-3) << l.name << ", cos " << c;
            // Energy: a refracted ray's radiance is 1 / eta^2 of the power it carries.
            const double eta2 = l.layers.thin ? 1.0 : double(l.layers.eta) * double(l.layers.eta);
            const double energy = q.albedo + q.below * (eta2 - 1.0);
            EXPECT_LE(energy, 1.0 + 2e-3) << l.name << ", cos " << c;
            EXPECT_GT(energy, 0.5) << l.name << ", cos " << c;
            if (l.layers.transmission >= 1.0f) {
                EXPECT_GT(q.below, 0.3 * q.albedo) << l.name << ", cos " << c;
            }
        }
    }
}

TEST(MaterialLayers, SamplingDrawsTheDensityItReports)
{
    // The importance-sampled albedo equals the quadrature's, and the
    // density integrates to the share of samples that give a direction.
    for (const Lobes& l : configurations()) {
        const MetallicRoughnessBsdf b = make(l);
        for (const double c : {0.9, 0.4}) {
            const glm::vec3 wo = direction(c, -0.7);
            const Quadrature q = quadrature(b, wo);
            const Sampled s = sampled(b, wo);
            EXPECT_NEAR(s.albedo, q.albedo, 4.0 * s.error + 4e-3) << l.name << ", cos " << c;
            EXPECT_NEAR(q.pdf, s.valid, 6e-3) << l.name << ", cos " << c;
        }
    }
    // From inside a refracting volume (eta < 1: total internal reflection
    // past the critical angle) the estimates agree too.
    Lobes inside{"refracting glass, from inside"};
    inside.layers.transmission = 1.0f;
    inside.layers.thin = false;
    inside.layers.eta = 1.0f / 1.5f;
    inside.roughness = 0.4f;
    const MetallicRoughnessBsdf b = make(inside);
    for (const double c : {0.9, 0.5, 0.2}) {
        const glm::vec3 wo = direction(c, 1.1);
        const Quadrature q = quadrature(b, wo);
        const Sampled s = sampled(b, wo);
        EXPECT_NEAR(s.albedo, q.albedo, 4.0 * s.error + 6e-3) << "cos " << c;
        EXPECT_NEAR(q.pdf, s.valid, 6e-3) << "cos " << c;
        // Radiance leaving the glass grows by eta^2 = 2.25 (the rest is at most 1).
        EXPECT_LE(q.albedo - q.below + q.below / 2.25, 1.0 + 2e-3) << "cos " << c;
    }
    // Past the critical angle (cos < sqrt(1 - 1/1.5^2) = 0.745) a smooth
    // interface reflects everything: nothing is transmitted.
    inside.roughness = 0.0f;
    const MetallicRoughnessBsdf smooth = make(inside);
    const glm::vec3 grazing = direction(0.5, 0.0);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int k = 0; k < 2000; ++k) {
        const float u0 = u(rng), u1 = u(rng), u2 = u(rng);
        if (const auto s = smooth.sample(grazing, u0, u1, u2)) {
            ASSERT_GT(s->wi.z, 0.0f);
        }
    }
}

TEST(MaterialLayers, ReflectionAndTransmissionAreReciprocal)
{
    // f(wo, wi) = f(wi, wo) for the base, sheen and a thin wall (the coat's
    // fresnel_coat weighs by N.V alone, as the extension specifies, so it is
    // left out); across a refracting interface f(wo, wi) eta^2 = f'(wi, wo)
    // where f' sees the other side (normal -n, 1 / eta).
    Lobes thin{"thin glass, sheen"};
    thin.base = {0.7f, 0.8f, 0.9f};
    thin.metallic = 0.25f;
    thin.layers.transmission = 0.7f;
    thin.layers.sheen_color = {0.5f, 0.6f, 0.7f};
    thin.layers.sheen_roughness = 0.4f;
    Lobes glass{"refracting glass"};
    glass.base = {0.9f, 0.95f, 1.0f};
    glass.roughness = 0.45f;
    glass.layers.transmission = 1.0f;
    glass.layers.thin = false;
    glass.layers.eta = 1.5f;
    Lobes other = glass;
    other.layers.eta = 1.0f / 1.5f;
    const MetallicRoughnessBsdf a = make(thin), a_back = make(thin, {0, 0, -1}), g = make(glass), g_back = make(other, {0, 0, -1});
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int compared = 0;
    for (int k = 0; k < 4000; ++k) {
        const glm::vec3 wo = direction(0.05 + 0.95 * u(rng), 2.0 * kPi * u(rng));
        const glm::vec3 wi = direction(-1.0 + 2.0 * u(rng), 2.0 * kPi * u(rng));
        const bool below = wi.z < 0.0f;
        const glm::vec3 f = a.f(wo, wi), back = below ? a_back.f(wi, wo) : a.f(wi, wo);
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(f[c], back[c], 2e-4f * std::max(1.0f, f[c])) << "thin, k " << k;
        if (!below) continue;
        const glm::vec3 t = g.f(wo, wi) * 2.25f, t_back = g_back.f(wi, wo);
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(t[c], t_back[c], 2e-4f * std::max(1.0f, t[c])) << "glass, k " << k;
        if (t.g > 0.0f) ++compared;
    }
    EXPECT_GT(compared, 300);
}

TEST(MaterialLayers, ExactFresnelClosedForms)
{
    EXPECT_NEAR(fresnel_dielectric(1.0f, 1.5f), 0.04f, 1e-6f);
    EXPECT_NEAR(fresnel_dielectric(1.0f, 1.0f / 1.5f), 0.04f, 1e-6f);
    // Brewster's angle: the parallel polarisation is not reflected at all.
    const float brewster = std::atan(1.5f), ci = std::cos(brewster), ct = std::cos(std::asin(std::sin(brewster) / 1.5f));
    const float perp = (ci - 1.5f * ct) / (ci + 1.5f * ct);
    EXPECT_NEAR(fresnel_dielectric(ci, 1.5f), 0.5f * perp * perp, 1e-6f);
    // Past the critical angle from inside: total internal reflection.
    EXPECT_EQ(fresnel_dielectric(0.7f, 1.0f / 1.5f), 1.0f);
    EXPECT_LT(fresnel_dielectric(0.76f, 1.0f / 1.5f), 1.0f);
    EXPECT_EQ(fresnel_dielectric(0.0f, 1.5f), 1.0f);
}

TEST(MaterialLayers, SheenAlbedoTableIsTheLobesIntegral)
{
    // The table the albedo scaling reads is the sheen lobe's own directional
    // albedo, at most 1; a sheen over a black, non-reflecting base is that lobe.
    for (const float r : {0.0f, 0.25f, 0.5f, 0.8f, 1.0f}) {
        Lobes l{"sheen alone"};
        l.base = glm::vec3(0.0f);
        l.roughness = 1.0f;
        l.layers.sheen_color = glm::vec3(1.0f);
        l.layers.sheen_roughness = r;
        const MetallicRoughnessBsdf b(glm::vec3(0, 0, 1), l.base, 0.0f, 1.0f, DielectricFresnel::gltf(0.0f), &l.layers);
        for (const double c : {0.98, 0.6, 0.3, 0.1}) {
            const float e = sheen_albedo(float(c), r);
            EXPECT_LE(e, 1.0f) << "roughness " << r << ", cos " << c;
            EXPECT_NEAR(quadrature(b, direction(c, 0.0)).albedo, e, 0.01 + 0.03 * e) << "roughness " << r << ", cos " << c;
        }
    }
}

// --- renders ------------------------------------------------------------------

/// A tinygltf value of a JSON one (for extension objects).
tinygltf::Value value(const nlohmann::json& j)
{
    if (j.is_object()) {
        tinygltf::Value::Object o;
        for (auto it = j.begin(); it != j.end(); ++it) o[it.key()] = value(it.value());
        return tinygltf::Value(std::move(o));
    }
    if (j.is_array()) {
        tinygltf::Value::Array a;
        for (const nlohmann::json& e : j) a.push_back(value(e));
        return tinygltf::Value(std::move(a));
    }
    if (j.is_boolean()) return tinygltf::Value(j.get<bool>());
    if (j.is_number_integer()) return tinygltf::Value(j.get<int>());
    if (j.is_number()) return tinygltf::Value(j.get<double>());
    return tinygltf::Value(j.get<std::string>());
}

void add_extension(GltfBuilder& g, int material, const std::string& name, const nlohmann::json& body)
{
    g.model().materials[std::size_t(material)].extensions[name] = value(body);
    std::vector<std::string>& used = g.model().extensionsUsed;
    if (std::find(used.begin(), used.end(), name) == used.end()) used.push_back(name);
}

/// Glass: transmission 1, roughness r, base colour base; a volume of
/// attenuation (colour, distance) when volume.
int add_glass(GltfBuilder& g, float roughness, glm::vec3 base, bool volume, glm::vec3 color = glm::vec3(1.0f), float distance = 0.0f)
{
    const int m = g.add_material({"glass", glm::vec4(base, 1.0f), 0.0f, roughness, {}});
    add_extension(g, m, "KHR_materials_transmission", {{"transmissionFactor", 1.0}});
    if (volume) {
        nlohmann::json v = {{"thicknessFactor", 1.0}};
        if (distance > 0.0f) {
            v["attenuationColor"] = {color.r, color.g, color.b};
            v["attenuationDistance"] = distance;
        }
        add_extension(g, m, "KHR_materials_volume", v);
    }
    return m;
}

RenderRequest furnace_request(int size, int spp, int depth)
{
    RenderRequest r;
    r.frame.width = r.frame.height = size;
    r.frame.spp = spp;
    r.frame.jitter = true;
    r.integrator.max_depth = depth;
    return r;
}

RenderImage render_in(const std::filesystem::path& file, const RenderRequest& r, float env)
{
    RenderJob job = render_job(file, r);
    job.environment.color = glm::vec3(env);
    return render(job).image;
}

TEST(Glass, AbsorbingSlabAtNormalIncidenceIsItsSeriesOfReflections)
{
    // A slab of glass (ior 1.5, smooth) d thick, absorbing with coefficient
    // sigma, in front of a camera looking along its normal, under a uniform
    // environment of radiance 1. Each surface reflects F = 0.04; with
    // tau = exp(-sigma d), what reaches the camera is
    //   R = F + (1 - F)^2 F tau^2 / (1 - F^2 tau^2) (reflected)
    //   T = (1 - F)^2 tau / (1 - F^2 tau^2)          (transmitted),
    // the radiance's 1 / eta^2 going in undone coming out.
    // Under a mirroring node (scale -1 in x: glTF winds its front faces
    // clockwise) the slab's inside is still its inside.
    const auto dir = fresh_dir();
    constexpr float d = 0.5f, distance = 1.0f;
    const glm::vec3 color(0.8f, 0.5f, 0.2f);  // per attenuationDistance: tau = color^(d / distance)
    for (const bool mirrored : {false, true}) {
    GltfBuilder g;
    MeshBuilder slab;
    slab.add_box({-50.0f, -50.0f, -d}, {50.0f, 50.0f, 0.0f});
    g.add_mesh("slab", slab, add_glass(g, 0.0f, glm::vec3(1.0f), true, color, distance));
    if (mirrored) g.model().nodes[0].scale = {-1.0, 1.0, 1.0};
    g.add_camera("cam", {0, 0, 5.0f}, {0, 0, 0}, 0.02f, 1.0f);
    write_gltf_model(g.model(), dir / "slab.glb");
    ASSERT_EQ(load_scene(dir / "slab.glb").meshes[0].mirrored, mirrored);
    const RenderImage img = render_in(dir / "slab.glb", furnace_request(8, 256, 24), 1.0f);
    const double f = 0.04;
    for (int c = 0; c < 3; ++c) {
        const double tau = std::pow(double(color[c]), double(d / distance));
        const double denom = 1.0 - f * f * tau * tau;
        const double expected = f + (1 - f) * (1 - f) * f * tau * tau / denom + (1 - f) * (1 - f) * tau / denom;
        double sum = 0;
        for (std::size_t p = 0; p < img.rgba.size() / 4; ++p) sum += img.rgba[p * 4 + std::size_t(c)];
        EXPECT_NEAR(sum / double(img.rgba.size() / 4), expected, 0.01 * expected) << "channel " << c << (mirrored ? ", mirrored" : "");
    }
    }
}

TEST(Glass, ClearGlassSphereInAWhiteFurnaceDisappears)
{
    // A smooth or slightly rough clear glass sphere under a constant
    // environment of radiance 1 conserves it: every pixel is 1 (the rough
    // one's single-scattering microfacets lose a little, never gain; at
    // roughness 0.5 a ray loses 4-20% at each interface, about 20% in all).
    const auto dir = fresh_dir();
    for (const float roughness : {0.0f, 0.2f}) {
        GltfBuilder g;
        MeshBuilder sphere;
        sphere.add_sphere({0, 0, 0}, 1.0f, 96, 48);
        g.add_mesh("sphere", sphere, add_glass(g, roughness, glm::vec3(1.0f), true));
        g.add_camera("cam", {0, 0, 3.0f}, {0, 0, 0}, 0.8f, 1.0f);
        write_gltf_model(g.model(), dir / "furnace.glb");
        const RenderImage img = render_in(dir / "furnace.glb", furnace_request(16, 128, 64), 1.0f);
        double sum = 0, hits = 0, hit_sum = 0;
        for (std::size_t p = 0; p < img.rgba.size() / 4; ++p) {
            sum += img.rgba[p * 4 + 1];
            if (img.rgba[p * 4 + 3] > 0.99f) {
                hits += 1;
                hit_sum += img.rgba[p * 4 + 1];
            }
        }
        ASSERT_GT(hits, 60) << roughness;
        const double mean = hit_sum / hits;
        EXPECT_LE(mean, 1.01) << "roughness " << roughness;
        EXPECT_GT(mean, roughness > 0.0f ? 0.93 : 0.985) << "roughness " << roughness;
        EXPECT_LE(sum / double(img.rgba.size() / 4), 1.01) << "roughness " << roughness;
    }
}

TEST(Glass, AThinPaneTintsWhatLiesBehindItByItsBaseColour)
{
    // A smooth thin-walled pane (no volume: light goes straight through)
    // before an emissive wall: the camera sees the wall's emission times the
    // base colour times 1 - F (F = 0.04 at normal incidence), plus nothing
    // reflected (the environment is black).
    const auto dir = fresh_dir();
    const glm::vec3 tint(0.5f, 0.8f, 1.0f), emission(1.0f, 0.6f, 0.3f);
    GltfBuilder g;
    MeshBuilder pane, wall;
    pane.add_quad({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0});
    wall.add_quad({-40, -40, -2}, {40, -40, -2}, {40, 40, -2}, {-40, 40, -2});
    g.add_mesh("pane", pane, add_glass(g, 0.0f, tint, false));
    MaterialDesc black{"wall", {0, 0, 0, 1}, 0.0f, 1.0f, emission};
    black.specular = 0.0f;
    g.add_mesh("wall", wall, g.add_material(black));
    g.add_camera("cam", {0, 0, 4.0f}, {0, 0, 0}, 0.05f, 1.0f);
    write_gltf_model(g.model(), dir / "pane.glb");
    // A sample goes through with probability 1 - F and then carries the
    // tinted emission whole: every pixel is that times its share, the mean 0.96 of it.
    const RenderImage img = render_in(dir / "pane.glb", furnace_request(8, 64, 4), 0.0f);
    const std::size_t pixels = img.rgba.size() / 4;
    for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (std::size_t p = 0; p < pixels; ++p) {
            const float v = img.rgba[p * 4 + std::size_t(c)];
            const float share = v / (emission[c] * tint[c]) * 64.0f;
            ASSERT_NEAR(share, std::round(share), 0.01f) << "pixel " << p << ", channel " << c;
            sum += v;
        }
        const double expected = emission[c] * tint[c] * 0.96;
        EXPECT_NEAR(sum / double(pixels), expected, 0.01 * expected) << "channel " << c;
    }
}

TEST(Glass, ShadowRaysStopAtGlassAndARoughPaneIsLitFromBehind)
{
    // A point light above a smooth glass pane over a floor: shadow rays stop
    // at glass (docs/gltf.md), so with direct light only the floor under
    // the pane is black and the floor beside it lit. A rough thin pane with
    // the light behind it glows on the camera's side: next-event estimation
    // reaches lights beyond a transmitting surface.
    const auto dir = fresh_dir();
    for (const float roughness : {0.0f, 0.6f}) {
        GltfBuilder g;
        MeshBuilder pane, floor;
        pane.add_quad({-1, 1, 1}, {1, 1, 1}, {1, 1, -1}, {-1, 1, -1});
        floor.add_quad({-6, 0, 6}, {6, 0, 6}, {6, 0, -6}, {-6, 0, -6});
        g.add_mesh("pane", pane, add_glass(g, roughness, glm::vec3(1.0f), false));
        g.add_mesh("floor", floor, g.add_material({"floor", {0.8f, 0.8f, 0.8f, 1}, 0.0f, 1.0f, {}}));
        g.add_point_light("lamp", {0, 3, 0}, {1, 1, 1}, 20.0f);
        g.add_camera("below", {0.0f, 0.5f, 4.0f}, {0, 0.5f, 0}, 0.9f, 1.0f);
        write_gltf_model(g.model(), dir / "pane.glb");
        const Scene scene = load_scene(dir / "pane.glb");
        RenderRequest r = furnace_request(32, 4, 0);
        r.frame.jitter = false;
        r.sampling = {"all", std::nullopt, false};
        const RenderImage img = render_file(dir / "pane.glb", r);
        const PerspectiveCamera cam(scene.cameras[0], 32, 32);
        int shadowed = 0, lit = 0;
        for_each_plane_pixel(cam, 32, 6.0f, [&](int x, int y, const Ray&, glm::vec3 p) {
            const float red = img.rgba[(std::size_t(y) * 32 + std::size_t(x)) * 4];
            // Under the pane (seen past its edge: the camera is below it).
            const glm::vec3 to_light = glm::vec3(0, 3, 0) - p;
            const glm::vec3 at_pane = p + to_light * ((1.0f - p.y) / to_light.y);
            if (std::fabs(at_pane.x) < 0.95f && std::fabs(at_pane.z) < 0.95f) {
                EXPECT_EQ(red, 0.0f) << "floor point " << p.x << "," << p.z << " roughness " << roughness;
                ++shadowed;
            } else if (std::fabs(at_pane.x) > 1.05f || std::fabs(at_pane.z) > 1.05f) {
                EXPECT_GT(red, 0.0f);
                ++lit;
            }
        });
        EXPECT_GT(shadowed, 10);
        EXPECT_GT(lit, 10);
        // The pane's underside, seen from below: lit through it only when rough.
        double pane_light = 0;
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x) {
                const Ray ray = cam.generate(float(x) + 0.5f, float(y) + 0.5f);
                if (ray.direction.y <= 0) continue;
                const glm::vec3 p = ray.origin + ray.direction * ((1.0f - ray.origin.y) / ray.direction.y);
                if (std::fabs(p.x) < 0.9f && std::fabs(p.z) < 0.9f) pane_light += img.rgba[(std::size_t(y) * 32 + std::size_t(x)) * 4];
            }
        if (roughness > 0.0f) {
            EXPECT_GT(pane_light, 1.0) << "a rough pane lit from behind";
        } else {
            EXPECT_LT(pane_light, 1e-3) << "a smooth pane: a point light behind it is a delta path";
        }
    }
}

TEST(Layers, AnOpenPlaneUnderAConstantEnvironmentShowsItsAlbedo)
{
    // A large plane seen head-on under a constant environment of radiance 1
    // (nothing else to bounce off): each pixel is the BSDF's albedo at the
    // normal, here by the BSDF's own quadrature. The render reaches it only
    // if the integrator's sampling, MIS weights and two-sided transmission
    // agree with the lobes (a thin wall sees the environment behind it).
    struct Case {
        const char* name;
        nlohmann::json extensions;
        Lobes lobes;
    };
    std::vector<Case> cases;
    {
        Lobes l{"clearcoat over black"};
        l.base = glm::vec3(0.0f);
        l.roughness = 0.7f;
        l.layers.clearcoat = 1.0f;
        l.layers.clearcoat_roughness = 0.3f;
        cases.push_back({l.name, {{"KHR_materials_clearcoat", {{"clearcoatFactor", 1.0}, {"clearcoatRoughnessFactor", 0.3}}}}, l});
    }
    {
        Lobes l{"sheen over grey"};
        l.base = glm::vec3(0.4f);
        l.roughness = 0.8f;
        l.layers.sheen_color = {0.9f, 0.6f, 0.3f};
        l.layers.sheen_roughness = 0.5f;
        cases.push_back(
            {l.name, {{"KHR_materials_sheen", {{"sheenColorFactor", {0.9, 0.6, 0.3}}, {"sheenRoughnessFactor", 0.5}}}}, l});
    }
    {
        Lobes l{"rough thin glass"};
        l.base = {0.9f, 0.8f, 0.7f};
        l.roughness = 0.5f;
        l.layers.transmission = 1.0f;
        cases.push_back({l.name, {{"KHR_materials_transmission", {{"transmissionFactor", 1.0}}}}, l});
    }
    const auto dir = fresh_dir();
    for (const Case& c : cases) {
        GltfBuilder g;
        MeshBuilder plane;
        plane.add_quad({-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0});
        const int m = g.add_material({c.name, glm::vec4(c.lobes.base, 1.0f), 0.0f, c.lobes.roughness, {}});
        for (auto it = c.extensions.begin(); it != c.extensions.end(); ++it) add_extension(g, m, it.key(), it.value());
        g.add_mesh("plane", plane, m);
        g.add_camera("cam", {0, 0, 3.0f}, {0, 0, 0}, 0.01f, 1.0f);
        write_gltf_model(g.model(), dir / "plane.glb");
        const RenderImage img = render_in(dir / "plane.glb", furnace_request(8, 512, 3), 1.0f);
        const MetallicRoughnessBsdf b = make(c.lobes);
        const glm::vec3 wo(0.0f, 0.0f, 1.0f);
        for (int ch = 0; ch < 3; ++ch) {
            double expected = 0;
            constexpr int kT = 600, kP = 300;
            const double cell = (2.0 / kT) * (2.0 * kPi / kP);
            for (int i = 0; i < kT; ++i) {
                const double cz = -1.0 + (i + 0.5) * 2.0 / kT;
                for (int j = 0; j < kP; ++j) expected += double(b.f(wo, direction(cz, (j + 0.5) * 2.0 * kPi / kP))[ch]) * std::fabs(cz) * cell;
            }
            double sum = 0;
            for (std::size_t p = 0; p < img.rgba.size() / 4; ++p) sum += img.rgba[p * 4 + std::size_t(ch)];
            EXPECT_NEAR(sum / double(img.rgba.size() / 4), expected, 0.015 * expected + 1e-3) << c.name << ", channel " << ch;
        }
    }
}

TEST(MaterialLoading, ACoatNormalMapAloneGivesTheMeshTangents)
{
    // clearcoatNormalTexture needs a tangent frame even where the base has
    // no normal map (the loader generates one from its UV set).
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder quad;
    quad.add_quad({-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1});
    const int m = g.add_material({"coated", {1, 1, 1, 1}, 0.0f, 1.0f, {}});
    g.add_mesh("q", quad, m);
    tinygltf::Model& model = g.model();
    const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};  // the builder writes no TEXCOORD_0
    model.meshes[0].primitives[0].attributes["TEXCOORD_0"] = add_float_accessor(model, uv, sizeof(uv), TINYGLTF_TYPE_VEC2, 4);
    tinygltf::Image image;
    image.width = image.height = 2;
    image.component = 4;
    image.bits = 8;
    image.pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    image.mimeType = "image/png";
    image.image = {200, 128, 255, 255, 128, 200, 255, 255, 56, 128, 255, 255, 128, 56, 255, 255};
    model.images.push_back(image);
    tinygltf::Texture texture;
    texture.source = 0;
    model.textures.push_back(texture);
    add_extension(g, m, "KHR_materials_clearcoat", {{"clearcoatFactor", 1.0}, {"clearcoatNormalTexture", {{"index", 0}, {"scale", 0.5}}}});
    write_gltf_model(model, dir / "coated.gltf");
    const Scene s = load_scene(dir / "coated.gltf");
    EXPECT_TRUE(s.materials[0].clearcoat_normal_texture.valid());
    EXPECT_FLOAT_EQ(s.materials[0].clearcoat_normal_scale, 0.5f);
    ASSERT_EQ(s.meshes.size(), 1u);
    EXPECT_EQ(s.meshes[0].tangents.size(), s.meshes[0].positions.size());
}

TEST(MaterialLoading, ExtensionsAreReadWithTheirTextures)
{
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder quad;
    quad.add_quad({-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1});
    const int m = g.add_material({"layered", {0.9f, 0.8f, 0.7f, 1}, 0.1f, 0.4f, {}});
    add_extension(g, m, "KHR_materials_transmission", {{"transmissionFactor", 0.75}});
    add_extension(g, m, "KHR_materials_volume", {{"thicknessFactor", 0.2}, {"attenuationColor", {0.5, 1.0, 0.25}}, {"attenuationDistance", 2.0}});
    add_extension(g, m, "KHR_materials_ior", {{"ior", 1.33}});
    add_extension(g, m, "KHR_materials_clearcoat", {{"clearcoatFactor", 0.6}, {"clearcoatRoughnessFactor", 0.2}});
    add_extension(g, m, "KHR_materials_sheen", {{"sheenColorFactor", {0.3, 0.2, 0.1}}, {"sheenRoughnessFactor", 0.7}});
    g.add_mesh("q", quad, m);
    write_gltf_model(g.model(), dir / "layered.gltf");
    const Scene s = load_scene(dir / "layered.gltf");
    const Material& mat = s.materials[0];
    EXPECT_FLOAT_EQ(mat.transmission, 0.75f);
    EXPECT_TRUE(mat.volume);
    EXPECT_NEAR(mat.attenuation.r, -std::log(0.5) / 2.0, 1e-6);
    EXPECT_EQ(mat.attenuation.g, 0.0f);
    EXPECT_NEAR(mat.attenuation.b, -std::log(0.25) / 2.0, 1e-6);
    EXPECT_FLOAT_EQ(mat.ior, 1.33f);
    EXPECT_FLOAT_EQ(mat.clearcoat, 0.6f);
    EXPECT_FLOAT_EQ(mat.clearcoat_roughness, 0.2f);
    EXPECT_EQ(mat.sheen_color, glm::vec3(0.3f, 0.2f, 0.1f));
    EXPECT_FLOAT_EQ(mat.sheen_roughness, 0.7f);
    EXPECT_TRUE(mat.layered());
    for (const std::string& w : s.warnings) EXPECT_EQ(w.find("not implemented"), std::string::npos) << w;
    // No volume (or thickness 0): a thin wall.
    g.model().materials[0].extensions.erase("KHR_materials_volume");
    write_gltf_model(g.model(), dir / "thin.gltf");
    EXPECT_FALSE(load_scene(dir / "thin.gltf").materials[0].volume);
}

TEST(MaterialLoading, ExtensionValuesOutOfRangeAreRefusedNamingThePath)
{
    const auto dir = fresh_dir();
    const std::vector<std::pair<std::string, nlohmann::json>> bad = {
        {"KHR_materials_transmission", {{"transmissionFactor", 1.5}}},
        {"KHR_materials_volume", {{"attenuationDistance", 0.0}}},
        {"KHR_materials_volume", {{"attenuationColor", {1.0, 2.0, 1.0}}}},
        {"KHR_materials_clearcoat", {{"clearcoatFactor", -1.0}}},
        {"KHR_materials_sheen", {{"sheenColorFactor", {0.5, 0.5}}}},
        {"KHR_materials_pbrSpecularGlossiness", {{"glossinessFactor", "high"}}},
        {"KHR_materials_clearcoat", {{"clearcoatTexture", {{"index", 9}}}}},
    };
    for (const auto& [name, body] : bad) {
        GltfBuilder g;
        MeshBuilder quad;
        quad.add_quad({-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1});
        const int m = g.add_material({"bad", {1, 1, 1, 1}, 0.0f, 1.0f, {}});
        add_extension(g, m, name, body);
        g.add_mesh("q", quad, m);
        write_gltf_model(g.model(), dir / "bad.gltf");
        try {
            (void)load_scene(dir / "bad.gltf");
            ADD_FAILURE() << name << " " << body.dump() << " was accepted";
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("materials[0].extensions." + name), std::string::npos) << e.what();
        }
    }
}

TEST(MaterialLoading, SpecularGlossinessRendersAsItsMetallicRoughnessConversion)
{
    // KHR_materials_pbrSpecularGlossiness is the metallic-roughness material
    // with metallic 0, roughness 1 - glossiness, the diffuse as base colour
    // and the specular colour as F0 (KHR_materials_specular, ior 0): both
    // files render the same pixels.
    const auto dir = fresh_dir();
    const auto scene = [&](const std::filesystem::path& file, bool spec_gloss) {
        GltfBuilder g;
        MeshBuilder sphere, floor;
        sphere.add_sphere({0, 1, 0}, 1.0f, 48, 24);
        floor.add_quad({-6, 0, 6}, {6, 0, 6}, {6, 0, -6}, {-6, 0, -6});
        g.add_mesh("floor", floor, g.add_material({"floor", {0.6f, 0.6f, 0.6f, 1}, 0.0f, 1.0f, {}}));
        int m;
        if (spec_gloss) {
            m = g.add_material({"sg", {0.3f, 0.3f, 0.3f, 1}, 1.0f, 1.0f, {}});  // pbrMetallicRoughness: replaced
            add_extension(g, m, "KHR_materials_pbrSpecularGlossiness",
                          {{"diffuseFactor", {0.5, 0.2, 0.1, 1.0}}, {"specularFactor", {0.9, 0.6, 0.3}}, {"glossinessFactor", 0.75}});
        } else {
            m = g.add_material({"mr", {0.5f, 0.2f, 0.1f, 1}, 0.0f, 0.25f, {}});
            add_extension(g, m, "KHR_materials_specular", {{"specularColorFactor", {0.9, 0.6, 0.3}}});
            add_extension(g, m, "KHR_materials_ior", {{"ior", 0.0}});
        }
        g.add_mesh("ball", sphere, m);
        g.add_point_light("lamp", {2, 4, 3}, {1, 1, 1}, 30.0f);
        g.add_camera("cam", {0, 2, 5}, {0, 1, 0}, 0.8f, 1.0f);
        write_gltf_model(g.model(), file);
    };
    scene(dir / "sg.glb", true);
    scene(dir / "mr.glb", false);
    const Scene sg = load_scene(dir / "sg.glb");
    EXPECT_EQ(sg.materials[1].metallic, 0.0f);
    EXPECT_FLOAT_EQ(sg.materials[1].roughness, 0.25f);
    EXPECT_EQ(sg.materials[1].ior, 0.0f);
    RenderRequest r = furnace_request(24, 4, 2);
    expect_same_image(render_file(dir / "sg.glb", r), render_file(dir / "mr.glb", r), "specular-glossiness");
}

}  // namespace
}  // namespace hbig::test
