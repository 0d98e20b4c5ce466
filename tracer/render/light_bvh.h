// render/light_bvh.h - the offline field's many-light sampler (DESIGN.md §7
// `--light-sampling bvh`): a binary BVH over every point and spot light
// whose nodes bound position, power and emission directions, descended
// stochastically by an importance estimate (Conty Estevez and Kulla 2018,
// "Importance Sampling of Many Lights with Adaptive Tree Splitting"; the
// light bounds of pbrt-v4's BVHLightSampler).
//
// Per node: the box of the light positions, the total power phi (the sum of
// the lights' r + g + b intensity, the integrator's weight), the emission
// cone (axis w, cos theta_o bounding the axes' spread, cos theta_e the
// largest emission half-angle about an axis: a spot light is (its
// direction, 0, its outer angle), a point light the whole sphere), and the
// largest range among its lights (+inf when one has none).
//
// Importance of a node at a shading point p with normal n:
//   phi * window * cos theta' * cos theta_i' / max(d^2, r^2)
// d: distance to the box centre, r: half the box diagonal (the bounding
// sphere, which subtends theta_b at p); theta' = max(0, theta_w - theta_o -
// theta_b), zero past theta_e (no direction of the node's cones reaches p);
// theta_i' = max(0, theta_i - theta_b), zero past 90 degrees or when the
// whole box lies behind the surface's plane; window = 1 - (dmin / range)^4 with dmin the distance
// from p to the box, zero past the largest range. Each factor only ever
// bounds from above, so a node holding a light that lights p has a
// positive importance: the estimator is unbiased. For one light (a leaf) it
// is exact but for the spot's smooth falloff and the BSDF.
//
// The descent picks a child with probability proportional to its
// importance and rescales the one random number; the probability of the
// light it ends at is the product of those choices, and pmf() recomputes it
// for any light along its bit trail. Where both children of a node it
// entered are ruled out (the parent's bounds were looser) the descent ends
// with no light: the lights' probabilities then sum to 1 minus that
// dead-end mass, which costs samples but no bias.
//
// Build: binned surface-area-orientation heuristic (12 buckets; three axes
// for nodes of 256 lights and more, the longest centroid axis below), the
// midpoint of the longest centroid axis under 16 lights, split by count
// where the centroids coincide; the two halves of large nodes are built in
// parallel. Node cones are the mean axis widened to cover every light (no
// trigonometry in the build). Depth is at most 64 (count splits past 32).
// Punctual lights emit on both sides of nothing, so unlike pbrt's area
// lights no two-sided flag is kept.
#pragma once

#include "render/light_set.h"
#include "scene/scene.h"

#include <glm/glm.hpp>
#include <hbig/pod_buffer.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace hbig {

/// What a node of the light BVH bounds, in one 64-byte line.
struct alignas(64) LightBounds {
    glm::vec3 lo{0.0f};
    float phi = 0;  ///< total power (sum over lights of r + g + b intensity)
    glm::vec3 hi{0.0f};
    float max_range = 0;  ///< largest range; +inf when a light has none
    glm::vec3 w{0.0f, 0.0f, 1.0f};
    float cos_theta_o = -1;  ///< the axes' spread about w (-1: any direction)
    float cos_theta_e = 0;   ///< the largest emission half-angle about an axis
    /// Interior: the second child's node index (the first is the next node).
    /// Leaf: the light's index into Scene::lights.
    std::uint32_t index = 0;
    bool leaf = false;

    /// The importance estimate at p (n: the shading normal, or zero for none).
    float importance(glm::vec3 p, glm::vec3 n) const;
};

/// A light the descent chose and the probability it had.
struct LightChoice {
    std::uint32_t light = 0;  ///< index into Scene::lights
    float pmf = 0;
};

class LightBvh {
public:
    /// Builds over scene's point and spot lights with threads (0: all
    /// cores). A light without `range` has no cutoff (radius +inf); black
    /// lights and ranged lights whose sphere misses the scene's geometry are
    /// left out (they light nothing).
    LightBvh(const Scene& scene, unsigned threads);

    /// One light for the shading point p with shading normal n, u in [0,1);
    /// none when no light can light p.
    std::optional<LightChoice> sample(glm::vec3 p, glm::vec3 n, float u) const;
    /// The probability sample() gives light at p (0 for a light left out).
    float pmf(glm::vec3 p, glm::vec3 n, std::uint32_t light) const;

    /// What shading reads of light i (radius: its range, or +inf).
    const ShadingLight& shading(std::uint32_t i) const { return shading_[i]; }
    /// The light's own bounds (a leaf's), for tests: its importance().
    LightBounds light_bounds(std::uint32_t i) const;

    std::size_t lights() const { return leaf_of_.size() - culled_; }  ///< in the tree
    std::size_t culled() const { return culled_; }
    std::size_t nodes() const { return nodes_.size(); }
    int depth() const { return depth_; }
    std::size_t memory_bytes() const;
    double build_ms() const { return build_ms_; }
    /// Its build time and memory, as a lookup's (the CPU builds it).
    LookupStats stats() const;
    std::span<const LightBounds> node_array() const { return {nodes_.data(), nodes_.size()}; }

private:
    std::vector<ShadingLight> shading_;
    PodBuffer<LightBounds> nodes_;      ///< depth-first, root at 0; every node written by the build
    std::vector<std::uint64_t> trail_;  ///< per light: bit k = took the second child at depth k
    std::vector<std::uint32_t> leaf_of_;  ///< per light: its leaf node, or kNone
    std::size_t culled_ = 0;
    int depth_ = 0;
    double build_ms_ = 0;
};

}  // namespace hbig
