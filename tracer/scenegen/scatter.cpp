// Light scattering: random points of the open space (every axis ray but one
// hits geometry, none nearer than a clearance), coloured by a random hue.
#include "scenegen/mesh_builder.h"
#include "scenegen/scenes.h"

#include "embree/embree.h"
#include "render/scene_geometry.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace hbig {
namespace {

constexpr float kClearance = 0.25f;         // metres from any surface, at most
constexpr float kClearanceFraction = 0.02f;  // of the scene's diagonal, at most
constexpr std::uint32_t kTriesPerLight = 200;

bool open_space(const SceneGeometry& geometry, glm::vec3 p, float extent, float clearance)
{
    int hits = 0;
    for (int a = 0; a < 3; ++a)
        for (float s : {1.0f, -1.0f}) {
            glm::vec3 d(0.0f);
            d[a] = s;
            // Key 0: placement is no render, any fixed key keeps it deterministic.
            if (geometry.occluded(p, d, clearance, 0)) return false;
            hits += geometry.occluded(p, d, extent, 0) ? 1 : 0;
        }
    return hits >= 5;
}

}  // namespace

glm::vec3 hue_color(float h, float s)
{
    const glm::vec3 k(0.0f, 2.0f / 3.0f, 1.0f / 3.0f);
    glm::vec3 c;
    for (int i = 0; i < 3; ++i) c[i] = std::clamp(std::fabs(std::fmod(h + k[i], 1.0f) * 6.0f - 3.0f) - 1.0f, 0.0f, 1.0f);
    return glm::mix(glm::vec3(1.0f), c, s);  // max component stays 1
}

void scatter_lights(tinygltf::Model& model, const Scene& scene, std::uint32_t n, std::uint64_t seed, float reach, float cutoff,
                    bool ranged)
{
    if (scene.meshes.empty()) throw SceneError(scene.source + ": no geometry to scatter lights in");
    const EmbreeDevice device(1);
    const SceneGeometry geometry(scene, device);
    const Box& b = scene.bounds;
    const glm::vec3 lo(b.lo.x, b.lo.y, b.lo.z), hi(b.hi.x, b.hi.y, b.hi.z);
    const float extent = 2.0f * glm::length(hi - lo);
    const float clearance = std::min(kClearance, kClearanceFraction * 0.5f * extent);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    // Candidates drawn in order from rng and tested in blocks on every
    // thread, accepted in order: the points the one-by-one loop would pick.
    // A first block that finds too little open space refuses at once.
    constexpr std::size_t kBlock = 8192;
    const std::uint64_t max_tries = std::uint64_t(n) * kTriesPerLight;
    std::vector<glm::vec3> points, candidates(kBlock);
    std::vector<unsigned char> is_open(kBlock);
    points.reserve(n);
    std::uint64_t tries = 0, accepted_tries = 0;
    while (points.size() < n) {
        if (tries >= max_tries) throw SceneError(scene.source + ": not enough open space for the lights");
        const std::size_t m = std::size_t(std::min<std::uint64_t>(kBlock, max_tries - tries));
        for (std::size_t k = 0; k < m; ++k) candidates[k] = lo + (hi - lo) * glm::vec3(u01(rng), u01(rng), u01(rng));
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m, 256), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t k = r.begin(); k != r.end(); ++k) is_open[k] = open_space(geometry, candidates[k], extent, clearance);
        });
        const bool first_block = tries == 0;
        const auto found = std::size_t(std::count(is_open.begin(), is_open.begin() + std::ptrdiff_t(m), 1));
        for (std::size_t k = 0; k < m && points.size() < n; ++k) {
            ++tries;
            if (!is_open[k]) continue;
            points.push_back(candidates[k]);
            accepted_tries = tries;
        }
        if (first_block && points.size() < n) {
            // The rate the first block met: the tries n lights would take.
            const double rate = double(found) / double(m);
            if (found == 0)
                throw SceneError(scene.source + ": no open space to scatter lights in: none of " + std::to_string(m) +
                                 " random points of its bounds is enclosed by its geometry (5 of 6 axis rays hit it) and " +
                                 std::to_string(clearance) + " m clear of it");
            if (double(n) / rate > double(max_tries))
                throw SceneError(scene.source + ": not enough open space for " + std::to_string(n) + " lights: 1 in " +
                                 std::to_string(std::lround(1.0 / rate)) + " random points of its bounds is open, so they would take about " +
                                 std::to_string(std::llround(double(n) / rate)) + " tries (at most " + std::to_string(kTriesPerLight) +
                                 " a light)");
        }
    }
    // rng as the one-by-one loop leaves it (three draws a try, one engine
    // call each), for the colours below.
    rng.seed(seed);
    rng.discard(3 * accepted_tries);
    // Open volume ~ box volume x acceptance rate; radius so that ~reach lights cover a point.
    const glm::vec3 size = hi - lo;
    const double open = double(size.x) * size.y * size.z * double(n) / double(std::max<std::uint64_t>(accepted_tries, 1));
    const double radius = std::cbrt(double(reach) * open / (double(n) * 4.0 / 3.0 * std::numbers::pi));
    const float intensity = float(radius * radius * cutoff);  // sqrt(max(color) I / cutoff) = radius, max(color) = 1
    const std::size_t first = model.lights.size();
    // Room made once: tinygltf's nodes copy (their moves may throw) when a vector grows.
    model.lights.reserve(first + n);
    model.nodes.reserve(model.nodes.size() + n);
    if (!model.scenes.empty()) model.scenes[std::size_t(std::max(0, model.defaultScene))].nodes.reserve(model.nodes.size() + n);
    for (std::uint32_t i = 0; i < n; ++i)
        add_point_light(model, "light" + std::to_string(first + i), points[i], hue_color(u01(rng), 0.4f + 0.6f * u01(rng)),
                        intensity, ranged ? float(radius) : 0.0f);
}

}  // namespace hbig
