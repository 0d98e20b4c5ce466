// Decal scattering: area-weighted points of the scene's surfaces, each the
// centre of a stack of decals aligned to the surface normal, with random
// size, rotation about the normal, colour, texture and order.
#include "scenegen/decals.h"
#include "scenegen/scenes.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace hbig {
namespace {

constexpr std::uint32_t kStack = 6;          // decals sharing a centre: stacks of 5+ overlaps
constexpr float kStackJitter = 0.25f;        // of the smallest half-size: every decal of a stack covers its centre
constexpr float kMinHalfSize = 0.003f;       // of the scene's diagonal
constexpr float kMaxHalfSize = 0.012f;
constexpr float kDepth = 0.3f;               // projection half-depth, of the half-size
constexpr int kTextureSize = 64;
constexpr std::uint64_t kStream = 0x9E3779B97F4A7C15ull;  // decals draw from their own stream, apart from the lights'

struct SurfacePoint {
    glm::vec3 p, n;
};

/// The scene's triangles with their cumulative area.
class SurfaceSampler {
public:
    explicit SurfaceSampler(const Scene& scene) : scene_(scene)
    {
        double total = 0.0;
        for (std::uint32_t m = 0; m < scene.meshes.size(); ++m)
            for (std::uint32_t t = 0; t < scene.meshes[m].triangles.size(); ++t) {
                const double a = area(m, t);
                if (!(a > 0.0)) continue;
                total += a;
                cdf_.push_back(total);
                tris_.emplace_back(m, t);
            }
    }
    bool empty() const { return tris_.empty(); }
    SurfacePoint sample(std::mt19937_64& rng) const
    {
        std::uniform_real_distribution<double> u(0.0, cdf_.back());
        const std::size_t k = std::size_t(std::upper_bound(cdf_.begin(), cdf_.end(), u(rng)) - cdf_.begin());
        const auto [m, t] = tris_[std::min(k, tris_.size() - 1)];
        const TriangleMesh& mesh = scene_.meshes[m];
        const glm::uvec3 tri = mesh.triangles[t];
        const glm::vec3 p0 = mesh.positions[tri.x], p1 = mesh.positions[tri.y], p2 = mesh.positions[tri.z];
        std::uniform_real_distribution<float> u01(0.0f, 1.0f);
        float b1 = u01(rng), b2 = u01(rng);
        if (b1 + b2 > 1.0f) b1 = 1.0f - b1, b2 = 1.0f - b2;
        // The mesh's own normals say which side is the front (winding may not: cylinders).
        glm::vec3 n = glm::normalize(glm::cross(p1 - p0, p2 - p0));
        if (!mesh.normals.empty()) {
            const glm::vec3 s = (1.0f - b1 - b2) * mesh.normals[tri.x] + b1 * mesh.normals[tri.y] + b2 * mesh.normals[tri.z];
            if (glm::dot(s, n) < 0.0f) n = -n;
        }
        return {p0 + b1 * (p1 - p0) + b2 * (p2 - p0), n};
    }

private:
    double area(std::uint32_t m, std::uint32_t t) const
    {
        const TriangleMesh& mesh = scene_.meshes[m];
        const glm::uvec3 tri = mesh.triangles[t];
        const glm::dvec3 p0 = mesh.positions[tri.x], p1 = mesh.positions[tri.y], p2 = mesh.positions[tri.z];
        return 0.5 * glm::length(glm::cross(p1 - p0, p2 - p0));
    }
    const Scene& scene_;
    std::vector<double> cdf_;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> tris_;
};

/// Local +Z along n, local X at angle theta about it, scaled (sx, sy, sz), centred on p.
glm::mat4 decal_frame(glm::vec3 p, glm::vec3 n, float theta, glm::vec3 scale)
{
    const glm::vec3 helper = std::fabs(n.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    const glm::vec3 t = glm::normalize(glm::cross(helper, n)), b = glm::cross(n, t);
    const glm::vec3 x = std::cos(theta) * t + std::sin(theta) * b, y = glm::cross(n, x);
    return glm::mat4(glm::vec4(x * scale.x, 0), glm::vec4(y * scale.y, 0), glm::vec4(n * scale.z, 0), glm::vec4(p, 1));
}

}  // namespace

void scatter_decals(tinygltf::Model& model, const Scene& scene, std::uint32_t n, std::uint64_t seed)
{
    const SurfaceSampler surfaces(scene);
    if (surfaces.empty()) throw SceneError(scene.source + ": no surfaces to scatter decals on");
    std::vector<int> textures;
    for (DecalPattern p : kDecalPatterns)
        textures.push_back(add_decal_texture(model, make_decal_image(p, kTextureSize), std::string("decal_") + decal_pattern_name(p)));
    const Box& b = scene.bounds;
    const float diagonal = glm::length(glm::vec3(b.hi.x - b.lo.x, b.hi.y - b.lo.y, b.hi.z - b.lo.z));
    std::mt19937_64 rng(seed ^ kStream);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    SurfacePoint centre{};
    for (std::uint32_t i = 0; i < n; ++i) {
        if (i % kStack == 0) centre = surfaces.sample(rng);
        const float half = diagonal * (kMinHalfSize + (kMaxHalfSize - kMinHalfSize) * u01(rng));
        const float theta = 2.0f * std::numbers::pi_v<float> * u01(rng);
        // Jitter in the tangent plane, small enough that the stack's centre stays covered.
        const glm::mat4 tangent = decal_frame(centre.p, centre.n, theta, glm::vec3(1.0f));
        const glm::vec3 offset = (glm::vec3(tangent[0]) * (u01(rng) * 2.0f - 1.0f) + glm::vec3(tangent[1]) * (u01(rng) * 2.0f - 1.0f)) *
                                 (kStackJitter * kMinHalfSize * diagonal);
        DecalNode d;
        d.name = "decal" + std::to_string(i);
        d.transform = decal_frame(centre.p + offset, centre.n, theta, glm::vec3(half, half * (0.7f + 0.6f * u01(rng)), half * kDepth));
        d.color = glm::vec4(hue_color(u01(rng), 1.0f), 0.6f + 0.4f * u01(rng));
        const std::size_t pick = std::size_t(u01(rng) * float(textures.size() + 1));
        d.texture = pick < textures.size() ? textures[pick] : -1;
        d.order = int(u01(rng) * 4.0f) % 4;
        if (u01(rng) < 0.3f) d.roughness = u01(rng);
        add_decal_node(model, d);
    }
}

}  // namespace hbig
