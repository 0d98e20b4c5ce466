// The light BVH sampler (lights/light_bvh.h, DESIGN.md §7 --light-sampling
// bvh): its probabilities against a brute walk of the whole tree, the
// sampler's frequencies against them, unbiasedness on closed-form
// configurations, its bounds, degenerate inputs, and images that converge
// to the no-cutoff reference.
#include "tracer_util.h"

#include "render/integrator.h"
#include "lights/light_bvh.h"
#include "lights/light.h"
#include "lights/sampler_registry.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/mesh_builder.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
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

/// The probabilities of a node's lanes from their scalar importances
/// (infinite ones share outright), in double; false when none lights p.
bool lane_probabilities(const LightNode& nd, glm::vec3 p, glm::vec3 n, std::array<double, LightNode::kLanes>& prob)
{
    std::array<double, LightNode::kLanes> imp{};
    bool inf = false;
    for (int k = 0; k < LightNode::kLanes; ++k) {
        imp[std::size_t(k)] = nd.empty(k) ? 0.0 : double(nd.bounds(k).importance(p, n));
        inf |= std::isinf(imp[std::size_t(k)]);
    }
    double sum = 0;
    for (double& x : imp) {
        if (inf) x = std::isinf(x) ? 1.0 : 0.0;
        sum += x;
    }
    if (!(sum > 0)) return false;
    for (int k = 0; k < LightNode::kLanes; ++k) prob[std::size_t(k)] = imp[std::size_t(k)] / sum;
    return true;
}

/// Every light's probability by a walk of the whole tree (each lane's
/// share of its node's by the lanes' scalar importances), not along one
/// path as LightBvh::pmf does; *dead: the mass that reaches a node whose
/// lanes are all ruled out (sample() then gives no light).
std::vector<double> brute_pmfs(const LightBvh& bvh, std::size_t lights, glm::vec3 p, glm::vec3 n, double* dead = nullptr)
{
    std::vector<double> out(lights, 0.0);
    double lost = 0;
    const std::span<const LightNode> nodes = bvh.node_array();
    if (dead) *dead = nodes.empty() ? 1.0 : 0.0;
    if (nodes.empty()) return out;
    struct Item {
        std::uint32_t node;
        double prob;
    };
    std::vector<Item> stack{{0, 1.0}};
    while (!stack.empty()) {
        const Item it = stack.back();
        stack.pop_back();
        const LightNode& nd = nodes[it.node];
        std::array<double, LightNode::kLanes> prob{};
        if (!lane_probabilities(nd, p, n, prob)) {
            lost += it.prob;
            continue;
        }
        for (int k = 0; k < LightNode::kLanes; ++k) {
            if (nd.empty(k)) continue;
            const double q = it.prob * prob[std::size_t(k)];
            if (nd.leaf(k))
                out[nd.target(k)] = q;
            else
                stack.push_back({nd.target(k), q});
        }
    }
    if (dead) *dead = lost;
    return out;
}

/// The lights under lane k of node (every leaf below it).
std::vector<std::uint32_t> lights_under(std::span<const LightNode> nodes, std::uint32_t node, int k)
{
    std::vector<std::uint32_t> out;
    std::vector<std::pair<std::uint32_t, int>> stack{{node, k}};
    while (!stack.empty()) {
        const auto [m, j] = stack.back();
        stack.pop_back();
        const LightNode& nd = nodes[m];
        if (nd.leaf(j)) {
            out.push_back(nd.target(j));
            continue;
        }
        for (int i = 0; i < LightNode::kLanes; ++i)
            if (!nodes[nd.target(j)].empty(i)) stack.push_back({nd.target(j), i});
    }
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
        // Eight lanes a node: a tree far shallower and smaller than a binary one.
        EXPECT_LE(bvh.nodes(), s.lights.size() / 3);
        EXPECT_LE(bvh.depth(), 8);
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

TEST(LightBvh, StratifiedSamplesEqualOneDescentEach)
{
    // sample_stratified shares the nodes its samples pass through, yet each
    // sample's light and probability equal sample()'s at its number, bit
    // for bit (dead ends drop out in order).
    for (bool ranges : {false, true}) {
        const Scene s = random_scene(3000, 67, ranges);
        const LightBvh bvh(s, 2);
        std::mt19937_64 rng(71);
        std::uniform_real_distribution<float> c(-11.0f, 11.0f), v(0.0f, 1.0f);
        for (int k = 0; k < 60; ++k) {
            const glm::vec3 p(c(rng), c(rng), c(rng)), n = k % 5 == 0 ? glm::vec3(0.0f) : random_unit(rng);
            const std::size_t count = std::size_t(1 + k % 17) * (k % 3 == 0 ? 7 : 1);
            const float xi = k == 1 ? 0.0f : v(rng);
            std::vector<float> us(count);
            std::vector<LightChoice> out(count);
            const std::size_t found = bvh.sample_stratified(p, n, xi, count, us.data(), out.data());
            std::vector<LightChoice> expected;
            for (std::size_t j = 0; j < count; ++j)
                if (const std::optional<LightChoice> one = bvh.sample(p, n, (float(j) + xi) / float(count))) expected.push_back(*one);
            ASSERT_EQ(found, expected.size()) << "point " << k;
            for (std::size_t j = 0; j < found; ++j) {
                EXPECT_EQ(out[j].light, expected[j].light) << "point " << k << " sample " << j;
                EXPECT_EQ(out[j].pmf, expected[j].pmf) << "point " << k << " sample " << j;
            }
        }
    }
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

TEST(LightBvh, FarFieldEstimatorMeanIsTheSumOfEachLightsRest)
{
    // The far field of a partition of unity (`pou`): leaves weighted by
    // 1 - w(d) = min(1, (d^2 / r^2)^2), r^2 = I / cutoff. E[f (1 - w) / pmf]
    // = sum f (1 - w); a light nearer than its window's flat top cannot
    // be drawn (no draw wasted on what the near field counts whole), one
    // beyond r has its plain share; ranged lights are not in it; and the
    // lanes equal the scalar importance bit for bit.
    const Scene mixed = random_scene(600, 19, true);
    Scene s = random_scene(600, 19, false);
    const float cutoff = 0.05f;
    const LightBvh bvh(s, 2, cutoff);
    std::size_t unranged = 0;
    for (const PunctualLight& l : mixed.lights) unranged += !(l.range > 0.0f);
    EXPECT_EQ(LightBvh(mixed, 2, cutoff).lights(), unranged) << "ranged lights belong to the near field alone";
    EXPECT_LT(unranged, mixed.lights.size());
    ASSERT_EQ(bvh.lights(), s.lights.size());
    const auto rest = [&](std::uint32_t i, glm::vec3 p) {
        const PunctualLight& l = s.lights[i];
        const glm::vec3 v = l.position - p;
        const float q = glm::dot(v, v) * (cutoff / std::max({l.intensity.r, l.intensity.g, l.intensity.b}));
        return double(std::min(q * q, 1.0f));
    };
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<float> u(0.0f, 1.0f), c(-9.0f, 9.0f);
    for (int k = 0; k < 5; ++k) {
        const glm::vec3 p(c(rng), c(rng), c(rng)), n = random_unit(rng);
        double exact = 0;
        for (std::uint32_t i = 0; i < s.lights.size(); ++i) {
            exact += lambert_contribution(bvh.shading(i), p, n) * rest(i, p);
            if (rest(i, p) == 0.0) {
                EXPECT_EQ(bvh.pmf(p, n, i), 0.0f) << "light " << i;
            }
            if (lambert_contribution(bvh.shading(i), p, n) * rest(i, p) > 0.0) {
                EXPECT_GT(bvh.pmf(p, n, i), 0.0f) << "light " << i << " lights the far field but cannot be drawn";
            }
        }
        constexpr int kDraws = 300000;
        double sum = 0, sum2 = 0;
        for (int j = 0; j < kDraws; ++j) {
            const std::optional<LightChoice> ch = bvh.sample(p, n, u(rng));
            const double x = ch ? lambert_contribution(bvh.shading(ch->light), p, n) * rest(ch->light, p) / ch->pmf : 0.0;
            sum += x;
            sum2 += x * x;
        }
        const double mean = sum / kDraws, se = std::sqrt(std::max(0.0, sum2 / kDraws - mean * mean) / kDraws);
        EXPECT_NEAR(mean, exact, 5.0 * se + 1e-9 * exact) << "point " << k << " (standard error " << se << ")";
        for (std::uint32_t node = 0; node < bvh.nodes(); node += 7) {
            const std::array<float, LightNode::kLanes> lanes = bvh.importances(node, p, n);
            for (int lane = 0; lane < LightNode::kLanes; ++lane)
                EXPECT_EQ(lanes[std::size_t(lane)], bvh.node_array()[node].bounds(lane).importance(p, n)) << node << "/" << lane;
        }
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
    for (const Scene& s : {random_scene(2000, 19, true), random_scene(2000, 43, false)}) {
        const LightBvh bvh(s, 2);
        const std::span<const LightNode> nodes = bvh.node_array();
        double root_phi = 0;
        std::vector<int> seen(s.lights.size(), 0);
        for (std::uint32_t m = 0; m < nodes.size(); ++m)
            for (int k = 0; k < LightNode::kLanes; ++k) {
                const LightNode& nd = nodes[m];
                if (nd.empty(k)) {
                    ASSERT_EQ(nd.phi[k], 0.0f);
                    continue;
                }
                const LightBounds b = nd.bounds(k);
                if (m == 0) root_phi += b.phi;
                if (nd.leaf(k)) ++seen[nd.target(k)];
                float phi = 0;
                for (std::uint32_t i : lights_under(nodes, m, k)) {
                    const PunctualLight& l = s.lights[i];
                    const glm::vec3 v = l.position - b.centre;
                    for (int a = 0; a < 3; ++a) ASSERT_LE(std::fabs(v[a]), b.half[a]) << "node " << m << " lane " << k;
                    ASSERT_LE(glm::length(v), b.radius * (1.0f + 1e-6f));
                    if (l.range > 0.0f)
                        ASSERT_LE(b.inv_range2, 1.0f / (l.range * l.range));
                    else
                        ASSERT_EQ(b.inv_range2, 0.0f) << "a light without range: no window";
                    ASSERT_LE(b.cos_theta_e, l.type == LightType::Spot ? l.cos_outer : 0.0f);
                    if (b.cos_theta_o > -1.0f) {
                        ASSERT_EQ(l.type, LightType::Spot) << "a cone that is not the sphere holds only spots";
                        ASSERT_GE(glm::dot(b.w, l.direction), b.cos_theta_o - 1e-5f);
                    }
                    phi += bvh.light_bounds(i).phi;
                }
                ASSERT_NEAR(b.phi, phi, 1e-4f * phi);
            }
        EXPECT_NEAR(root_phi, 1.0, 1e-4);  // powers are fractions of the whole
        for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 1) << "light " << i << " is one leaf";
    }
}

TEST(LightBvh, LanesEqualTheScalarImportanceBitForBit)
{
    // The descent's SSE lanes and LightBounds::importance are one template:
    // equal bits at random points, with and without a normal, and on a
    // node's own box faces and centre.
    const Scene s = random_scene(3000, 47, true);
    const LightBvh bvh(s, 2);
    const std::span<const LightNode> nodes = bvh.node_array();
    std::mt19937_64 rng(53);
    std::uniform_real_distribution<float> u(-12.0f, 12.0f);
    for (int t = 0; t < 200; ++t) {
        const std::uint32_t m = std::uint32_t(rng() % nodes.size());
        std::vector<glm::vec3> points{{u(rng), u(rng), u(rng)}};
        const LightBounds b0 = nodes[m].bounds(0);
        points.push_back(b0.centre);
        points.push_back(b0.centre + b0.half);
        points.push_back(b0.centre - glm::vec3(b0.half.x, 0.0f, 0.0f));
        for (const glm::vec3& p : points)
            for (const glm::vec3 n : {glm::vec3(0.0f), random_unit(rng)}) {
                const std::array<float, LightNode::kLanes> lanes = bvh.importances(m, p, n);
                for (int k = 0; k < LightNode::kLanes; ++k) {
                    const float scalar = nodes[m].empty(k) ? 0.0f : nodes[m].bounds(k).importance(p, n);
                    ASSERT_EQ(std::bit_cast<std::uint32_t>(lanes[std::size_t(k)]), std::bit_cast<std::uint32_t>(scalar))
                        << "node " << m << " lane " << k;
                }
            }
    }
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

/// Whether the trees below node a of x and node b of y are the same:
/// lane for lane, equal bounds and equal leaves (where nodes lie may differ).
bool same_tree(const LightBvh& x, std::uint32_t a, const LightBvh& y, std::uint32_t b)
{
    const LightNode &p = x.node_array()[a], &q = y.node_array()[b];
    for (int k = 0; k < LightNode::kLanes; ++k) {
        if (p.empty(k) != q.empty(k) || p.leaf(k) != q.leaf(k)) return false;
        if (p.empty(k)) continue;
        const LightBounds u = p.bounds(k), v = q.bounds(k);
        if (std::memcmp(&u, &v, sizeof(u)) != 0) return false;
        if (p.leaf(k) ? p.target(k) != q.target(k) : !same_tree(x, p.target(k), y, q.target(k))) return false;
    }
    return true;
}

TEST(LightBvh, NodeCountStaysWithinTheBuildsBound)
{
    // The build writes into room for 4L/7 + 2 nodes (a node has eight lanes
    // or parts of at most eight lights); every light is one leaf. Sizes
    // around the lane and cluster counts, random and coincident positions.
    for (std::uint32_t n : {1u, 2u, 7u, 8u, 9u, 15u, 16u, 17u, 23u, 64u, 65u, 129u, 1000u, 4097u})
        for (int layout = 0; layout < 3; ++layout) {
            Scene s = random_scene(n, 61 + n, layout == 1);
            if (layout == 2)
                for (PunctualLight& l : s.lights) l.position = glm::vec3(1.5f);
            const LightBvh bvh(s, 2);
            ASSERT_EQ(bvh.lights(), n);
            EXPECT_LE(bvh.nodes(), 4 * n / 7 + 2) << n << " lights, layout " << layout;
            std::size_t leaves = 0;
            for (const LightNode& nd : bvh.node_array())
                for (int k = 0; k < LightNode::kLanes; ++k) leaves += nd.leaf(k);
            EXPECT_EQ(leaves, n);
        }
}

TEST(LightBvh, BuildIsTheSameForAnyThreadCount)
{
    const Scene s = random_scene(20000, 23, true);
    const LightBvh one(s, 1), two(s, 2);
    ASSERT_EQ(one.nodes(), two.nodes());
    EXPECT_EQ(one.depth(), two.depth());
    EXPECT_TRUE(same_tree(one, 0, two, 0));
    std::mt19937_64 rng(59);
    std::uniform_real_distribution<float> u(-11.0f, 11.0f), v(0.0f, 1.0f);
    for (int k = 0; k < 200; ++k) {
        const glm::vec3 p(u(rng), u(rng), u(rng)), n = random_unit(rng);
        const float w = v(rng);
        const std::optional<LightChoice> a = one.sample(p, n, w), b = two.sample(p, n, w);
        ASSERT_EQ(a.has_value(), b.has_value());
        if (a) {
            EXPECT_EQ(a->light, b->light);
            EXPECT_EQ(a->pmf, b->pmf);
        }
    }
}

TEST(LightBvhRender, ConvergesToTheNoCutoffReference)
{
    // The reference is every light at every point with no cutoff
    // (--light-cutoff 0), at one sample per pixel through the pixel centre;
    // bvh renders at the same centres, so only its light choice is noise:
    // its mean matches, its error falls with the light samples, and it is
    // far below the default cutoff's bias.
    const auto dir = fresh_dir();
    const auto scene = lit_plane(dir, 600);
    RenderRequest r = plane_request();
    const RenderImage reference = render_file(scene, r);
    r.cutoff = 5.0f / 256.0f;
    const RenderImage cut = render_file(scene, r);
    r.sampling.sampler = "bvh";
    std::vector<double> errors;
    for (int n : {4, 16, 64}) {
        r.sampling.samples = n;
        const RenderImage img = render_file(scene, r);
        errors.push_back(rmse(img, reference));
        std::cout << n << " light samples: RMSE " << errors.back() << ", mean " << mean_red(img) << " against " << mean_red(reference)
                  << "\n";
        // The image mean's noise is about RMSE / sqrt(pixels): 4 of those.
        EXPECT_NEAR(mean_red(img), mean_red(reference), 4.0 * errors.back() / std::sqrt(double(32 * 32))) << n << " light samples";
    }
    // Four times the samples: the samples stratify one number, so the
    // error falls at least like 1/sqrt(N) (half) and at most like 1/N (a
    // quarter), within noise.
    for (int k = 0; k < 2; ++k) {
        EXPECT_LT(errors[k + 1], 0.6 * errors[k]);
        EXPECT_GT(errors[k + 1], 0.18 * errors[k]);
    }
    // The cutoff darkens the image: a bias bvh has not.
    const double bias = mean_red(reference) - mean_red(cut);
    std::cout << "default cutoff: mean " << mean_red(cut) << ", RMSE " << rmse(cut, reference) << "\n";
    EXPECT_GT(bias, 0.01 * mean_red(reference));
}

/// A 24 x 24 direct-light request (hbig, `all`) for ranged_lights_scene.
RenderRequest ranged_request()
{
    RenderRequest q;
    q.frame.width = q.frame.height = 24;
    q.frame.spp = 1;
    q.integrator.max_depth = 0;
    q.strategy = "hbig";
    return q;
}

TEST(LightBvhRender, RangedLightsMatchAllLightsInRange)
{
    // With every light ranged, --light-sampling all (exact strategies) is
    // the exact answer; bvh converges to it.
    const auto dir = fresh_dir();
    ranged_lights_scene(dir);
    RenderRequest r = ranged_request();
    r.frame.jitter = false;
    r.strategy = "hbig";
    const RenderImage reference = render_file(dir / "ranged.glb", r);
    r.sampling.sampler = "bvh";
    r.sampling.samples = 256;
    const RenderImage img = render_file(dir / "ranged.glb", r);
    EXPECT_NEAR(mean_red(img), mean_red(reference), 0.02 * mean_red(reference));
    EXPECT_LT(rmse(img, reference), 0.1 * mean_red(reference));
}

/// sampler against rival on the lit plane of 600 unranged lights (default
/// cutoff): the no-cutoff reference's mean at 4 and 16 draws, a lower error
/// than rival's at each, an error that falls with the draws.
void expect_unbiased_and_below(const std::filesystem::path& dir, const std::string& sampler, const std::string& rival)
{
    const auto scene = lit_plane(dir, 600);
    RenderRequest r = plane_request();
    const RenderImage reference = render_file(scene, r);
    r.cutoff = 5.0f / 256.0f;
    std::vector<double> errors;
    for (int n : {4, 16}) {
        r.sampling = {sampler, n, false};
        const RenderImage img = render_file(scene, r);
        r.sampling = {rival, n, false};
        const RenderImage other = render_file(scene, r);
        errors.push_back(rmse(img, reference));
        std::cout << n << " draws: " << sampler << " RMSE " << errors.back() << ", " << rival << " " << rmse(other, reference) << "\n";
        EXPECT_NEAR(mean_red(img), mean_red(reference), 4.0 * errors.back() / std::sqrt(double(32 * 32))) << n << " draws";
        EXPECT_LT(errors.back(), rmse(other, reference)) << n << " draws";
    }
    EXPECT_LT(errors[1], 0.6 * errors[0]);
}

TEST(LightBvhRender, HybridIsUnbiasedAndBeatsTheBvhAlone)
{
    // hybrid: the lights in range exactly (no window), the BVH's draws for
    // the rest. Unranged lights: unbiased, below bvh's error at the same
    // draws (the near lights carry no noise). Ranged lights: every light
    // that reaches a point is in range, so hybrid is all (the draws add
    // nothing).
    const auto dir = fresh_dir();
    expect_unbiased_and_below(dir, "hybrid", "bvh");
    const auto ranged = ranged_lights_scene(dir);
    RenderRequest q = ranged_request();
    const RenderImage all = render_file(ranged, q);
    q.sampling = {"hybrid", 4, false};
    const RenderImage hybrid = render_file(ranged, q);
    ASSERT_EQ(hybrid.rgba.size(), all.rgba.size());
    for (std::size_t i = 0; i < all.rgba.size(); ++i)
        ASSERT_NEAR(hybrid.rgba[i], all.rgba[i], 1e-5f * (1.0f + std::fabs(all.rgba[i]))) << "value " << i;
}

TEST(LightBvhRender, PartitionOfUnityIsUnbiasedAndWastesNoDraw)
{
    // pou: the lights within the cutoff exactly with the window w(d), the
    // BVH's draws for the rest weighted 1 - w(d): unbiased, below hybrid's
    // error at the same draws (whose draws of lights in range are lost);
    // with every light ranged, all bit for bit (no far field).
    const auto dir = fresh_dir();
    expect_unbiased_and_below(dir, "pou", "hybrid");
    const auto ranged = ranged_lights_scene(dir);
    RenderRequest q = ranged_request();
    const RenderImage all = render_file(ranged, q);
    q.sampling = {"pou", 4, false};
    expect_same_image(render_file(ranged, q), all, "pou, every light ranged");
}

TEST(LightSamplerRegistry, EachSamplerBuildsWhatItsRowSays)
{
    // A sampler owns the structures it draws from: a light set exactly when
    // its row says it looks lights up, a light BVH for those drawing from one.
    const Scene scene = load_scene(kCornell);
    LookupOptions lo;
    lo.backend = Backend::Cpu;
    for (const LightSamplerRow& row : light_sampler_table()) {
        LightSamplerInputs in;
        in.choice.sampler = std::string(row.name);
        in.choice.samples = row.reads_samples ? 3 : 1;
        in.options = lo;
        in.cutoff = kDefaultLightCutoff;
        in.threads = 1;
        const std::unique_ptr<LightSampler> s = make_light_sampler(scene, in);
        ASSERT_TRUE(s) << row.name;
        EXPECT_EQ(s->name(), row.name);
        EXPECT_EQ(&s->row(), &row);
        EXPECT_EQ(s->light_set() != nullptr, row.needs_lookup) << row.name;
        EXPECT_TRUE(s->light_set() || s->light_bvh()) << row.name << " has nothing to draw lights from";
    }
    EXPECT_EQ(light_sampler_names(), "all, one, bvh, hybrid, pou, slc, slc-one");
    ASSERT_NE(find_light_sampler("bvh"), nullptr);
    EXPECT_TRUE(find_light_sampler("bvh")->unbiased_without_range);
    EXPECT_FALSE(find_light_sampler("all")->unbiased_without_range);
    // The default is unbiased, as DESIGN.md's "unbiased by default" asks.
    ASSERT_NE(find_light_sampler(kDefaultLightSampler), nullptr);
    EXPECT_TRUE(find_light_sampler(kDefaultLightSampler)->unbiased_without_range);
    EXPECT_EQ(LightSamplingChoice{}.sampler, kDefaultLightSampler);
    EXPECT_EQ(find_light_sampler("nope"), nullptr);
}

TEST(LightSamplerRegistry, ChoicesASamplerCannotHonourAreRefusedNamingTheOption)
{
    const auto message = [](const LightSamplingChoice& c) {
        try {
            check_light_sampling(c);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(message({"nope", 1, false}).find("--light-sampling nope: unknown sampler (known: all, one, bvh, hybrid, pou, slc, slc-one)"), std::string::npos);
    EXPECT_NE(message({"all", 2, false}).find("--light-samples 2"), std::string::npos);
    EXPECT_NE(message({"one", 0, false}).find("--light-samples: expected 1..65536"), std::string::npos);
    EXPECT_NE(message({"bvh", 65537, false}).find("--light-samples: expected 1..65536"), std::string::npos);
    EXPECT_NE(message({"bvh", 1, true}).find("--shade-candidates"), std::string::npos);
    EXPECT_NE(message({"hybrid", 1, true}).find("--shade-candidates"), std::string::npos);
    EXPECT_EQ(message({"one", 4, true}), "");
    EXPECT_EQ(message({"all", 1, true}), "");
    EXPECT_NE(message({"slc", 2, false}).find("--light-samples 2"), std::string::npos);
    EXPECT_NE(message({"slc-one", 1, true}).find("--shade-candidates"), std::string::npos);
    EXPECT_EQ(message({"slc-one", 16, false}), "");
    EXPECT_EQ(message({"slc-one", std::nullopt, false}), "");
}

TEST(LightBvhRender, OptionsAreChecked)
{
    const auto dir = fresh_dir();
    std::string err;
    EXPECT_EQ(run_hbig("render " + kCornell.string() + " -o " +
                           (dir / "a.exr").string() + " --light-sampling all --light-samples 4",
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
    EXPECT_EQ(run_hbig("render " + kCornell.string() + " -o " + (dir / "c.exr").string() + " --light-sampling hybrid --shade-candidates", &err), 2);
    EXPECT_NE(err.find("--shade-candidates"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "c.exr"));
    EXPECT_EQ(run_hbig("render " + kCornell.string() + " -o " +
                           (dir / "d.exr").string() + " --res 16x16 --spp 2 --light-sampling hybrid --light-samples 2 --quiet",
                       &err),
              0)
        << err;
    EXPECT_TRUE(std::filesystem::exists(dir / "d.exr"));
}

}  // namespace
}  // namespace hbig::test
