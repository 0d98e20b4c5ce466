// The light BVH sampler (render/light_bvh.h, DESIGN.md §7 --light-sampling
// bvh): its probabilities against a brute walk of the whole tree, the
// sampler's frequencies against them, unbiasedness on closed-form
// configurations, its bounds, degenerate inputs, and images that converge
// to the no-cutoff reference.
#include "tracer_util.h"

#include "render/light_bvh.h"
#include "scene/light.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/mesh_builder.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <random>

namespace hbig::test {
namespace {

const std::filesystem::path kCornell = std::filesystem::path(HBIG_SOURCE_DIR) / "scenes" / "cornell" / "cornell.glb";

/// A scene holding only lights, with a token mesh so nothing is culled for
/// want of geometry, bounds lo..hi.
Scene light_scene(glm::vec3 lo, glm::vec3 hi)
{
    Scene s;
    s.meshes.emplace_back();
    s.bounds = {{lo.x, lo.y, lo.z}, {hi.x, hi.y, hi.z}};
    return s;
}

PunctualLight point(glm::vec3 p, float intensity, float range = 0.0f)
{
    PunctualLight l;
    l.position = p;
    l.intensity = glm::vec3(intensity);
    l.range = range;
    return l;
}

PunctualLight spot(glm::vec3 p, glm::vec3 dir, float cos_outer, float intensity)
{
    PunctualLight l = point(p, intensity);
    l.type = LightType::Spot;
    l.direction = glm::normalize(dir);
    l.cos_outer = cos_outer;
    l.cos_inner = std::min(1.0f, cos_outer + 0.05f);
    return l;
}

/// n random lights in [-10, 10]^3: points and spots, some with a range,
/// random colours and intensities over three decades.
Scene random_scene(std::uint32_t n, std::uint64_t seed, bool ranges)
{
    Scene s = light_scene(glm::vec3(-12.0f), glm::vec3(12.0f));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (std::uint32_t i = 0; i < n; ++i) {
        const glm::vec3 p(20.0f * u(rng) - 10.0f, 20.0f * u(rng) - 10.0f, 20.0f * u(rng) - 10.0f);
        const float intensity = std::pow(10.0f, 3.0f * u(rng) - 1.0f);
        PunctualLight l = u(rng) < 0.4f ? spot(p, glm::vec3(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f) + glm::vec3(0, -0.3f, 0),
                                               std::cos(0.2f + 1.2f * u(rng)), intensity)
                                        : point(p, intensity);
        l.intensity *= glm::vec3(0.2f + u(rng), 0.2f + u(rng), 0.2f + u(rng));
        if (ranges && u(rng) < 0.7f) l.range = 1.0f + 8.0f * u(rng);
        s.lights.push_back(l);
    }
    return s;
}

/// Every light's probability by a walk of the whole tree (each node's
/// share of its parent's by the two children's importances), not along
/// one trail as LightBvh::pmf does; *dead: the mass that reaches a node
/// whose children are both ruled out (sample() then gives no light).
std::vector<double> brute_pmfs(const LightBvh& bvh, std::size_t lights, glm::vec3 p, glm::vec3 n, double* dead = nullptr)
{
    std::vector<double> out(lights, 0.0);
    double lost = 0;
    const std::span<const LightBounds> nodes = bvh.node_array();
    if (dead) *dead = nodes.empty() ? 1.0 : 0.0;
    if (nodes.empty()) return out;
    struct Item {
        std::uint32_t node;
        double prob;
    };
    std::vector<Item> stack{{0, nodes[0].leaf ? (nodes[0].importance(p, n) > 0.0f ? 1.0 : 0.0) : 1.0}};
    while (!stack.empty()) {
        const Item it = stack.back();
        stack.pop_back();
        const LightBounds& b = nodes[it.node];
        if (b.leaf) {
            out[b.index] = it.prob;
            continue;
        }
        const double ia = nodes[it.node + 1].importance(p, n), ib = nodes[b.index].importance(p, n);
        const double sum = ia + ib;
        if (!(sum > 0)) lost += it.prob;
        stack.push_back({it.node + 1, sum > 0 ? it.prob * ia / sum : 0.0});
        stack.push_back({b.index, sum > 0 ? it.prob * ib / sum : 0.0});
    }
    if (dead) *dead = nodes[0].leaf ? 1.0 - out[nodes[0].index] : lost;
    return out;
}

glm::vec3 random_unit(std::mt19937_64& rng)
{
    std::normal_distribution<float> g;
    return glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
}

/// What a light gives at p with normal n, unshadowed, for a white
/// Lambertian surface: I * window * spot / d^2 * cos (the integrator's terms).
double lambert_contribution(const ShadingLight& l, glm::vec3 p, glm::vec3 n)
{
    const glm::vec3 v = l.position - p;
    const float d2 = glm::dot(v, v);
    const glm::vec3 wi = v / std::sqrt(d2);
    const float cos_s = glm::dot(n, wi);
    if (!(cos_s > 0.0f)) return 0.0;
    const float s = l.spot ? spot_attenuation(l.cos_inner, l.cos_outer, -glm::dot(l.direction, wi)) : 1.0f;
    return double(l.intensity.r + l.intensity.g + l.intensity.b) * range_attenuation(d2, l.radius) * s * cos_s;
}

TEST(LightBvh, ProbabilitiesSumToOneAndMatchTheBranchProducts)
{
    for (bool ranges : {false, true}) {
        const Scene s = random_scene(3000, 7, ranges);
        const LightBvh bvh(s, 2);
        ASSERT_EQ(bvh.lights(), s.lights.size());
        EXPECT_EQ(bvh.nodes(), 2 * s.lights.size() - 1);
        EXPECT_LE(bvh.depth(), 64);
        std::mt19937_64 rng(3);
        std::uniform_real_distribution<float> u(-11.0f, 11.0f);
        int lit = 0;
        double dead_sum = 0;
        for (int k = 0; k < 40; ++k) {
            const glm::vec3 p(u(rng), u(rng), u(rng));
            const glm::vec3 n = k % 4 == 0 ? glm::vec3(0.0f) : random_unit(rng);
            double dead = 0;
            const std::vector<double> brute = brute_pmfs(bvh, s.lights.size(), p, n, &dead);
            dead_sum += dead;
            double sum = 0;
            bool any = false;
            for (std::uint32_t i = 0; i < s.lights.size(); ++i) {
                const float pmf = bvh.pmf(p, n, i);
                EXPECT_NEAR(pmf, brute[i], 1e-5 * brute[i] + 1e-12) << "light " << i;
                sum += pmf;
                // Unbiased: a light that lights p can be drawn.
                if (glm::length(n) > 0.0f && lambert_contribution(bvh.shading(i), p, n) > 0.0) {
                    any = true;
                    EXPECT_GT(pmf, 0.0f) << "light " << i << " lights the point but cannot be drawn";
                }
            }
            // The lights' probabilities and the dead ends' make the whole.
            EXPECT_NEAR(sum + dead, 1.0, 1e-4) << "at point " << k;
            lit += any;
        }
        EXPECT_GE(lit, 25);
        std::cout << (ranges ? "ranged" : "unranged") << ": mean dead-end mass " << dead_sum / 40.0 << "\n";
    }
    {
        // Point lights without range, no normal: nothing rules a node out,
        // so there are no dead ends and the probabilities sum to 1.
        Scene s = random_scene(3000, 29, false);
        for (PunctualLight& l : s.lights) l.type = LightType::Point;
        const LightBvh bvh(s, 2);
        std::mt19937_64 rng(31);
        std::uniform_real_distribution<float> u(-11.0f, 11.0f);
        for (int k = 0; k < 10; ++k) {
            const glm::vec3 p(u(rng), u(rng), u(rng));
            double sum = 0;
            for (std::uint32_t i = 0; i < s.lights.size(); ++i) sum += bvh.pmf(p, glm::vec3(0.0f), i);
            EXPECT_NEAR(sum, 1.0, 1e-4) << "at point " << k;
        }
    }
}

TEST(LightBvh, SampleFrequenciesFollowThePmf)
{
    const Scene s = random_scene(64, 11, true);
    const LightBvh bvh(s, 1);
    const glm::vec3 p(0.5f, -1.0f, 2.0f), n(0.0f, 1.0f, 0.0f);
    constexpr int kDraws = 200000;
    std::map<std::uint32_t, int> counts;
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int none = 0;
    for (int k = 0; k < kDraws; ++k) {
        const std::optional<LightChoice> c = bvh.sample(p, n, u(rng));
        if (!c) {
            ++none;
            continue;
        }
        EXPECT_EQ(c->pmf, bvh.pmf(p, n, c->light));  // the same arithmetic, bit for bit
        ++counts[c->light];
    }
    for (std::uint32_t i = 0; i < s.lights.size(); ++i) {
        const double expected = double(bvh.pmf(p, n, i)) * kDraws;
        const double sigma = std::sqrt(expected + 1.0);
        EXPECT_NEAR(counts[i], expected, 5.0 * sigma + 1.0) << "light " << i;
    }
    double dead = 0;
    brute_pmfs(bvh, s.lights.size(), p, n, &dead);
    EXPECT_NEAR(none, dead * kDraws, 5.0 * std::sqrt(dead * kDraws + 1.0) + 1.0);
}

TEST(LightBvh, EstimatorMeanIsTheSumOverLights)
{
    // E[f(L) / pmf(L)] = sum f: checked over many draws at points with a
    // normal (the integrator's unshadowed terms for a white Lambertian).
    const Scene s = random_scene(500, 13, true);
    const LightBvh bvh(s, 2);
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<float> u(0.0f, 1.0f), c(-9.0f, 9.0f);
    for (int k = 0; k < 6; ++k) {
        const glm::vec3 p(c(rng), c(rng), c(rng)), n = random_unit(rng);
        double exact = 0;
        for (std::uint32_t i = 0; i < s.lights.size(); ++i) exact += lambert_contribution(bvh.shading(i), p, n);
        constexpr int kDraws = 400000;
        double sum = 0, sum2 = 0;
        for (int j = 0; j < kDraws; ++j) {
            const std::optional<LightChoice> ch = bvh.sample(p, n, u(rng));
            const double x = ch ? lambert_contribution(bvh.shading(ch->light), p, n) / ch->pmf : 0.0;
            sum += x;
            sum2 += x * x;
        }
        const double mean = sum / kDraws, se = std::sqrt(std::max(0.0, sum2 / kDraws - mean * mean) / kDraws);
        EXPECT_NEAR(mean, exact, 5.0 * se + 1e-9 * exact) << "point " << k << " (standard error " << se << ")";
    }
}

TEST(LightBvh, ClosedFormConfigurations)
{
    const glm::vec3 p(0.0f), up(0.0f, 1.0f, 0.0f);
    {
        // One light: drawn with probability 1 where it reaches, 0 behind the surface.
        Scene s = light_scene(glm::vec3(-5.0f), glm::vec3(5.0f));
        s.lights = {point({0.0f, 2.0f, 0.0f}, 4.0f)};
        const LightBvh bvh(s, 1);
        EXPECT_EQ(bvh.pmf(p, up, 0), 1.0f);
        EXPECT_EQ(bvh.pmf(p, -up, 0), 0.0f);
        EXPECT_FALSE(bvh.sample(p, -up, 0.5f));
    }
    {
        // Two equal lights straight above at distances 1 and 2: the leaves'
        // importances are I / d^2, so the probabilities are 4/5 and 1/5.
        Scene s = light_scene(glm::vec3(-5.0f), glm::vec3(5.0f));
        s.lights = {point({0.0f, 1.0f, 0.0f}, 3.0f), point({0.0f, 2.0f, 0.0f}, 3.0f)};
        const LightBvh bvh(s, 1);
        EXPECT_NEAR(bvh.pmf(p, up, 0), 0.8f, 1e-6f);
        EXPECT_NEAR(bvh.pmf(p, up, 1), 0.2f, 1e-6f);
        EXPECT_EQ(bvh.sample(p, up, 0.79f)->light, 0u);
        EXPECT_EQ(bvh.sample(p, up, 0.81f)->light, 1u);
    }
    {
        // A spot facing away from p and a point light: the spot gets 0.
        Scene s = light_scene(glm::vec3(-5.0f), glm::vec3(5.0f));
        s.lights = {spot({0.0f, 1.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, std::cos(0.5f), 10.0f), point({1.0f, 1.0f, 0.0f}, 1.0f)};
        const LightBvh bvh(s, 1);
        EXPECT_EQ(bvh.pmf(p, up, 0), 0.0f);
        EXPECT_EQ(bvh.pmf(p, up, 1), 1.0f);
        // Facing p, it is drawn (it is ten times brighter and nearer).
        s.lights[0].direction = -up;
        const LightBvh facing(s, 1);
        EXPECT_GT(facing.pmf(p, up, 0), 0.8f);
    }
    {
        // A ranged light beyond its range gets 0; within it, its window counts.
        Scene s = light_scene(glm::vec3(-5.0f), glm::vec3(5.0f));
        s.lights = {point({0.0f, 3.0f, 0.0f}, 100.0f, 2.5f), point({4.0f, 4.0f, 0.0f}, 1.0f)};
        const LightBvh bvh(s, 1);
        EXPECT_EQ(bvh.pmf(p, up, 0), 0.0f);
        EXPECT_EQ(bvh.pmf(p, up, 1), 1.0f);
        EXPECT_GT(bvh.pmf({0.0f, 1.0f, 0.0f}, up, 0), 0.9f);
    }
}

TEST(LightBvh, NodesBoundTheirLights)
{
    const Scene s = random_scene(2000, 19, true);
    const LightBvh bvh(s, 2);
    const std::span<const LightBounds> nodes = bvh.node_array();
    // Subtree sizes in the depth-first layout: node k's subtree ends where its sibling's begins.
    std::vector<std::uint32_t> end(nodes.size());
    std::vector<std::pair<std::uint32_t, std::uint32_t>> stack{{0, std::uint32_t(nodes.size())}};
    while (!stack.empty()) {
        const auto [k, e] = stack.back();
        stack.pop_back();
        end[k] = e;
        if (!nodes[k].leaf) {
            stack.push_back({k + 1, nodes[k].index});
            stack.push_back({nodes[k].index, e});
        }
    }
    for (std::uint32_t k = 0; k < nodes.size(); ++k) {
        const LightBounds& b = nodes[k];
        float phi = 0;
        for (std::uint32_t j = k; j < end[k]; ++j) {
            if (!nodes[j].leaf) continue;
            const PunctualLight& l = s.lights[nodes[j].index];
            for (int a = 0; a < 3; ++a) {
                ASSERT_LE(b.lo[a], l.position[a]);
                ASSERT_GE(b.hi[a], l.position[a]);
            }
            ASSERT_GE(b.max_range, l.range > 0.0f ? l.range : INFINITY);
            ASSERT_LE(b.cos_theta_e, l.type == LightType::Spot ? l.cos_outer : 0.0f);
            if (b.cos_theta_o > -1.0f) {
                ASSERT_EQ(l.type, LightType::Spot) << "a cone that is not the sphere holds only spots";
                ASSERT_GE(glm::dot(b.w, l.direction), b.cos_theta_o - 1e-5f);
            }
            phi += nodes[j].phi;
        }
        ASSERT_NEAR(b.phi, phi, 1e-4f * phi);
    }
    EXPECT_NEAR(nodes[0].phi, 1.0f, 1e-4f);  // powers are fractions of the whole
}

TEST(LightBvh, DegenerateInputs)
{
    // Identical positions, a line, far from the origin, one light, none.
    Scene same = light_scene(glm::vec3(-1.0f), glm::vec3(1.0f));
    for (int i = 0; i < 5000; ++i) same.lights.push_back(point(glm::vec3(0.25f), 1.0f + float(i % 7)));
    const LightBvh a(same, 2);
    EXPECT_LE(a.depth(), 64);
    double sum = 0;
    for (std::uint32_t i = 0; i < same.lights.size(); ++i) sum += a.pmf(glm::vec3(0.0f), glm::vec3(0.0f), i);
    EXPECT_NEAR(sum, 1.0, 1e-4);

    Scene far = light_scene(glm::vec3(1e6f - 20.0f), glm::vec3(1e6f + 20.0f));
    for (int i = 0; i < 1000; ++i) far.lights.push_back(point(glm::vec3(1e6f + float(i) * 0.01f, 1e6f, 1e6f), 1.0f));
    const LightBvh b(far, 2);
    sum = 0;
    const glm::vec3 q(1e6f, 1e6f - 3.0f, 1e6f);
    for (std::uint32_t i = 0; i < far.lights.size(); ++i) sum += b.pmf(q, {0.0f, 1.0f, 0.0f}, i);
    EXPECT_NEAR(sum, 1.0, 1e-4);

    Scene none = light_scene(glm::vec3(-1.0f), glm::vec3(1.0f));
    none.lights = {point(glm::vec3(0.0f), 0.0f)};  // black: left out
    const LightBvh c(none, 1);
    EXPECT_EQ(c.lights(), 0u);
    EXPECT_EQ(c.culled(), 1u);
    EXPECT_FALSE(c.sample(glm::vec3(0.5f), glm::vec3(0.0f), 0.3f));
    EXPECT_EQ(c.pmf(glm::vec3(0.5f), glm::vec3(0.0f), 0), 0.0f);

    // A ranged light whose sphere misses the scene is left out; one without range never is.
    Scene outside = light_scene(glm::vec3(-1.0f), glm::vec3(1.0f));
    outside.lights = {point(glm::vec3(10.0f), 1.0f, 2.0f), point(glm::vec3(10.0f), 1.0f)};
    const LightBvh d(outside, 1);
    EXPECT_EQ(d.lights(), 1u);
    EXPECT_EQ(d.pmf(glm::vec3(0.0f), glm::vec3(0.0f), 1), 1.0f);
}

TEST(LightBvh, BuildIsTheSameForAnyThreadCount)
{
    const Scene s = random_scene(20000, 23, true);
    const LightBvh one(s, 1), two(s, 2);
    ASSERT_EQ(one.nodes(), two.nodes());
    for (std::size_t k = 0; k < one.nodes(); ++k) {
        const LightBounds &a = one.node_array()[k], &b = two.node_array()[k];
        ASSERT_EQ(a.index, b.index);
        ASSERT_EQ(a.phi, b.phi);
        ASSERT_EQ(a.cos_theta_o, b.cos_theta_o);
    }
}

/// Mean of the red channel over the image.
double mean_red(const RenderImage& img)
{
    double sum = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4) sum += img.rgba[i];
    return sum / double(img.rgba.size() / 4);
}

double rmse(const RenderImage& a, const RenderImage& b)
{
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) {
        if (i % 4 == 3) continue;
        const double d = double(a.rgba[i]) - b.rgba[i];
        sum += d * d;
        ++n;
    }
    return std::sqrt(sum / double(n));
}

/// A grey diffuse plane y = 0 of 40 x 40 under n lights (points and spots
/// facing down, no range) at heights 0.5 to 4, a camera looking down at it.
std::filesystem::path lit_plane(const std::filesystem::path& dir, int n)
{
    GltfBuilder g;
    MeshBuilder plane;
    plane.add_quad({-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, {-20, 0, -20});
    MaterialDesc m{"diffuse", {0.5f, 0.5f, 0.5f, 1.0f}, 0.0f, 1.0f, {}};
    m.specular = 0.0f;
    g.add_mesh("plane", plane, g.add_material(m));
    g.add_camera("top", {0.0f, 14.0f, 6.0f}, {0.0f, 0.0f, 0.0f}, 1.2f, 1.0f);
    std::mt19937_64 rng(41);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < n; ++i) {
        const glm::vec3 p(30.0f * u(rng) - 15.0f, 0.5f + 3.5f * u(rng), 30.0f * u(rng) - 15.0f);
        const glm::vec3 color(0.3f + 0.7f * u(rng), 0.3f + 0.7f * u(rng), 0.3f + 0.7f * u(rng));
        const float intensity = 0.05f + 0.5f * u(rng);
        if (i % 3 == 0)
            g.add_spot_light("spot" + std::to_string(i), p, {u(rng) - 0.5f, -1.0f, u(rng) - 0.5f}, color, intensity, 0.3f, 0.9f);
        else
            g.add_point_light("point" + std::to_string(i), p, color, intensity);
    }
    write_gltf_model(g.model(), dir / "lit_plane.glb");
    return dir / "lit_plane.glb";
}

TEST(LightBvhRender, ConvergesToTheNoCutoffReference)
{
    // The reference is every light at every point with no cutoff
    // (--light-cutoff 0), at one sample per pixel through the pixel centre;
    // bvh renders at the same centres, so only its light choice is noise:
    // its mean matches, its error falls like 1/sqrt(light samples), and it
    // is far below the default cutoff's bias.
    const auto dir = fresh_dir();
    const auto scene = lit_plane(dir, 600);
    RenderRequest r;
    r.settings.width = r.settings.height = 32;
    r.settings.spp = 1;
    r.settings.jitter = false;
    r.settings.integrator.max_depth = 0;
    r.cutoff = 0.0f;
    r.strategy = "hbig";
    const RenderImage reference = render_file(scene, r);
    r.cutoff = 5.0f / 256.0f;
    const RenderImage cut = render_file(scene, r);
    r.settings.integrator.light_sampling = LightSampling::Bvh;
    std::vector<double> errors;
    for (int n : {4, 16, 64}) {
        r.settings.integrator.light_samples = n;
        const RenderImage img = render_file(scene, r);
        errors.push_back(rmse(img, reference));
        std::cout << n << " light samples: RMSE " << errors.back() << ", mean " << mean_red(img) << " against " << mean_red(reference)
                  << "\n";
        // The image mean's noise is about RMSE / sqrt(pixels): 4 of those.
        EXPECT_NEAR(mean_red(img), mean_red(reference), 4.0 * errors.back() / std::sqrt(double(32 * 32))) << n << " light samples";
    }
    // Four times the samples: half the error, within noise.
    for (int k = 0; k < 2; ++k) {
        EXPECT_LT(errors[k + 1], 0.65 * errors[k]);
        EXPECT_GT(errors[k + 1], 0.35 * errors[k]);
    }
    // The cutoff darkens the image: a bias bvh has not.
    const double bias = mean_red(reference) - mean_red(cut);
    std::cout << "default cutoff: mean " << mean_red(cut) << ", RMSE " << rmse(cut, reference) << "\n";
    EXPECT_GT(bias, 0.01 * mean_red(reference));
}

TEST(LightBvhRender, RangedLightsMatchAllLightsInRange)
{
    // With every light ranged, --light-sampling all (exact strategies) is
    // the exact answer; bvh converges to it.
    const auto dir = fresh_dir();
    tinygltf::Model model = load_gltf_model(kCornell);
    scatter_lights(model, load_scene(kCornell), 512, 3, 24.0f, 5.0f / 256.0f, /*ranged=*/true);
    write_gltf_model(model, dir / "ranged.glb");
    RenderRequest r;
    r.settings.width = r.settings.height = 24;
    r.settings.spp = 1;
    r.settings.jitter = false;
    r.settings.integrator.max_depth = 0;
    r.strategy = "hbig";
    const RenderImage reference = render_file(dir / "ranged.glb", r);
    r.settings.integrator.light_sampling = LightSampling::Bvh;
    r.settings.integrator.light_samples = 256;
    const RenderImage img = render_file(dir / "ranged.glb", r);
    EXPECT_NEAR(mean_red(img), mean_red(reference), 0.02 * mean_red(reference));
    EXPECT_LT(rmse(img, reference), 0.1 * mean_red(reference));
}

TEST(LightBvhRender, OptionsAreChecked)
{
    const auto dir = fresh_dir();
    std::string err;
    EXPECT_EQ(run_hbig("render " + kCornell.string() + " -o " +
                           (dir / "a.exr").string() + " --light-samples 4",
                       &err),
              2);
    EXPECT_NE(err.find("--light-samples 4"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "a.exr"));
    EXPECT_EQ(run_hbig("render " + kCornell.string() + " -o " + (dir / "a.exr").string() + " --light-sampling bvh --shade-candidates", &err), 2);
    EXPECT_NE(err.find("--shade-candidates"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "a.exr"));
    EXPECT_EQ(run_hbig("render " + kCornell.string() + " -o " +
                           (dir / "b.exr").string() + " --res 16x16 --spp 2 --light-sampling bvh --light-samples 3 --quiet",
                       &err),
              0)
        << err;
    EXPECT_TRUE(std::filesystem::exists(dir / "b.exr"));
}

}  // namespace
}  // namespace hbig::test
