// lights/light_bvh.h - the offline field's many-light sampler (DESIGN.md §7
// `--light-sampling bvh`): a BVH over every point and spot light whose
// nodes bound position, power and emission directions, descended
// stochastically by an importance estimate (Conty Estevez and Kulla 2018,
// "Importance Sampling of Many Lights with Adaptive Tree Splitting"; the
// light bounds of pbrt-v4's BVHLightSampler).
//
// The tree is 8-wide: a node holds up to eight children side by side
// (struct of arrays), and the descent evaluates all eight importances at
// once with SSE (two 4-lane halves, so the two dependency chains overlap)
// and picks one child with probability proportional to its importance.
// 65,536 lights make a tree of about 6 levels instead of a binary tree's 21.
//
// Per child: the box of the light positions, the total power phi (the sum
// of the lights' r + g + b intensity, the integrator's weight, as a
// fraction of all lights' so nothing overflows), the emission cone (axis w,
// cos theta_o bounding the axes' spread, cos theta_e the largest emission
// half-angle about an axis: a spot light is (its direction, 1, its outer
// angle), a point light the whole sphere), and the largest range among its
// lights (+inf when one has none).
//
// Importance of a child at a shading point p with normal n:
//   phi * window * cos theta' * cos theta_i' / max(d^2, r^2)
// d: distance to the box centre, r: half the box diagonal (the bounding
// sphere, which subtends theta_b at p); theta' = max(0, theta_w - theta_o -
// theta_b), zero past theta_e (no direction of the child's cones reaches p);
// theta_i' = max(0, theta_i - theta_b), zero past 90 degrees or when the
// whole box lies behind the surface's plane; window = 1 - (dmin / range)^4
// with dmin the distance from p to the box, zero past the largest range.
// A far-field BVH (`pou`: only lights without range) weighs each leaf by
// its light's 1 - w(d) = min(1, (d^2 / r^2)^2) for the near window of
// radius r (LightBounds::inv_near2); interior nodes keep the bound 1.
// Each factor only ever bounds from above, so a child holding a light that
// lights p has a positive importance: the estimator is unbiased. For one
// light (a leaf) it is exact but for the spot's smooth falloff and the BSDF.
// Where p is inside the bounding sphere no direction is ruled out.
//
// The descent rescales its one random number at each choice; the
// probability of the light it ends at is the product of its choices, and
// pmf() recomputes it for any light along the path from its leaf up (the
// same arithmetic, bit for bit). Where every child of a node it entered is
// ruled out (the parent's bounds were looser) the descent ends with no
// light: the lights' probabilities then sum to 1 minus that dead-end mass,
// which costs samples but no bias. sample_stratified() draws N samples at
// once for numbers (j + xi) / N: the integrator's `--light-samples N` are
// stratified so (unbiased, and lower variance than N independent draws), and
// the samples that pass through a node share its evaluation.
//
// Build: lights sorted by Morton code and cut into clusters of at most 16
// along the code's bits (in parallel); binned surface-area-orientation
// heuristic over the clusters (12 buckets on three axes for 64 clusters and
// more, the longest centroid axis below, a split by count under 8), the
// code's bits inside a cluster. A node is made by splitting its largest
// part until it has eight, where a part of at most eight lights that fits
// the free lanes becomes leaves at once; the children of large nodes are
// built in parallel. The tree (its shape, bounds and probabilities) is the
// same for any thread count; where each node lies in the array is not.
// Node cones are the mean axis widened to cover every light (no
// trigonometry in the build). Punctual lights emit on both sides of
// nothing, so unlike pbrt's area lights no two-sided flag is kept.
#pragma once

#include "lights/light_set.h"
#include "scene/scene.h"

#include <glm/glm.hpp>
#include <hbig/pod_buffer.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace hbig {

/// What a child of the light BVH bounds, one lane of a LightNode: its box
/// as centre and half extent (padded so the box holds every light though
/// the centre is rounded; a light's own is exact), the bounding sphere's
/// radius (padded up likewise), and what the build derived once so the
/// descent need not: the inverse square of the largest range and the sine
/// of the cone's spread.
struct LightBounds {
    glm::vec3 centre{0.0f};
    float radius = 0;  ///< of the sphere about centre holding the box
    glm::vec3 half{0.0f};
    float phi = 0;  ///< total power, a fraction of all lights' (0: an empty lane)
    glm::vec3 w{0.0f, 0.0f, 1.0f};
    float inv_range2 = 0;    ///< at most 1 / (largest range)^2; 0 when a light has no range
    /// A leaf's far-field factor min(1, (d^2 * inv_near2)^2), the 1 - w(d)
    /// of a near window clamp(1 - (d / r)^4, 0, 1) of radius r (inv_near2 =
    /// 1 / r^2: `pou`'s BVH); 0: none (every node, and every leaf of a BVH
    /// without near windows).
    float inv_near2 = 0;
    float cos_theta_o = -1;  ///< the axes' spread about w (-1: any direction)
    float sin_theta_o = 0;
    float cos_theta_e = 0;  ///< the largest emission half-angle about an axis

    /// The importance estimate at p (n: the shading normal, or zero for
    /// none); the same arithmetic as the descent's eight lanes, bit for bit.
    float importance(glm::vec3 p, glm::vec3 n) const;
};

/// A node: up to kLanes children's bounds side by side, then what each is.
struct alignas(64) LightNode {
    static constexpr int kLanes = 8;
    static constexpr std::uint32_t kLeaf = 0x80000000u;  ///< in child[]: a light, not a node
    static constexpr std::uint32_t kEmpty = 0xffffffffu;

    float c[3][kLanes], h[3][kLanes], r[kLanes];
    float phi[kLanes], inv_range2[kLanes], inv_near2[kLanes];
    float w[3][kLanes];
    float cos_o[kLanes], sin_o[kLanes], cos_e[kLanes];
    /// Per lane: a child node's index, kLeaf | a light's index into
    /// Scene::lights, or kEmpty (then phi is 0).
    std::uint32_t child[kLanes];

    bool empty(int k) const { return child[k] == kEmpty; }
    bool leaf(int k) const { return child[k] != kEmpty && (child[k] & kLeaf); }
    std::uint32_t target(int k) const { return child[k] & ~kLeaf; }  ///< node or light index
    LightBounds bounds(int k) const;
    void set(int k, const LightBounds& b);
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
    /// The far field of a partition of unity (`--light-sampling pou`):
    /// only the lights without range, each leaf weighted by its far-field
    /// factor 1 - w(d) for the near window of radius
    /// sqrt(max(color x intensity) / near_cutoff) (LightBounds::inv_near2),
    /// so a light wholly in its near field has no probability.
    LightBvh(const Scene& scene, unsigned threads, float near_cutoff);

    /// One light for the shading point p with shading normal n, u in [0,1);
    /// none when no light can light p.
    std::optional<LightChoice> sample(glm::vec3 p, glm::vec3 n, float u) const;
    /// count stratified samples at once: sample(p, n, u_j) for u_j = (j +
    /// xi) / count, j = 0..count-1, written to out in order of j (a sample
    /// that finds no light writes nothing); returns how many it wrote.
    /// The same choices and probabilities as count calls of sample(), bit
    /// for bit, but a node the samples share is evaluated once. us: room
    /// for count numbers.
    std::size_t sample_stratified(glm::vec3 p, glm::vec3 n, float xi, std::size_t count, float* us, LightChoice* out) const;
    /// The probability sample() gives light at p (0 for a light left out).
    float pmf(glm::vec3 p, glm::vec3 n, std::uint32_t light) const;
    /// What light's leaf weighs it by at p: its far-field factor 1 - w(d)
    /// in a far field's BVH (the constructor with a near cutoff), the same
    /// arithmetic bit for bit; 1 in any other.
    float far_weight(std::uint32_t light, glm::vec3 p) const;

    /// What shading reads of light i (radius: its range, or +inf).
    const ShadingLight& shading(std::uint32_t i) const { return shading_[i]; }
    /// The light's own bounds (its leaf lane's), for tests: its importance().
    LightBounds light_bounds(std::uint32_t i) const;
    /// The eight importances the descent computes at node (SSE), for tests.
    std::array<float, LightNode::kLanes> importances(std::uint32_t node, glm::vec3 p, glm::vec3 n) const;

    std::size_t lights() const { return shading_.size() - culled_; }  ///< in the tree
    std::size_t culled() const { return culled_; }
    std::size_t nodes() const { return node_count_; }
    int depth() const { return depth_; }  ///< levels of nodes from the root to the deepest leaf
    std::size_t memory_bytes() const;
    /// The tree's build (sort, clusters, nodes), as the HBIG's structure time.
    double build_ms() const { return build_ms_; }
    /// What comes before it, as a LightSet's preparation: the shading
    /// records and which lights can light anything.
    double prepare_ms() const { return prepare_ms_; }
    /// Its build time and memory, as a lookup's (the CPU builds it).
    LookupStats stats() const;
    /// The nodes, root at 0 (none without lights).
    std::span<const LightNode> node_array() const { return {nodes_.data(), node_count_}; }

private:
    void descend(std::uint32_t node, float* us, std::size_t m, float pmf, glm::vec3 p, glm::vec3 n, bool has_n, LightChoice* out,
                 std::size_t& found) const;

    PodBuffer<ShadingLight> shading_;
    PodBuffer<LightNode> nodes_;
    PodBuffer<std::uint32_t> parent_;  ///< per node: parent node << 3 | lane (the root's: kEmpty)
    PodBuffer<std::uint32_t> leaf_of_;  ///< per light: its node << 3 | lane, or kEmpty when left out
    std::vector<float> inv_near2_;      ///< per light: LightBounds::inv_near2 of its leaf (empty: no near windows)
    std::size_t node_count_ = 0;
    std::size_t culled_ = 0;
    int depth_ = 0;
    double prepare_ms_ = 0;
    double build_ms_ = 0;
};

}  // namespace hbig
