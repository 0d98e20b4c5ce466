#include "render/light_bvh.h"

#include "scene/light.h"

#include <hbig/stopwatch.h>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace hbig {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint32_t kNone = ~std::uint32_t(0);
constexpr int kBuckets = 12;
constexpr std::uint32_t kThreeAxes = 256;    // nodes this large try every axis
constexpr std::uint32_t kMidpoint = 16;      // nodes smaller split at the longest axis's midpoint
constexpr std::uint32_t kParallel = 2048;    // nodes this large build their halves in parallel
constexpr int kCountSplitDepth = 32;         // deeper nodes split by count (depth stays <= 64 for 2^32 lights)
constexpr float kBelowOne = 1.0f - std::numeric_limits<float>::epsilon() / 2;

/// A light as the build sorts it.
struct Prim {
    glm::vec3 p;
    float phi;
    glm::vec3 w;  ///< spot axis
    float cos_e;  ///< spot: cos outer; point: 0
    float range;  ///< +inf without one
    std::uint32_t light;
    bool point;  ///< emits in every direction
};

/// cos and sin of max(0, a - b) for angles given by their cos and sin (a, b in [0, pi]).
inline void sub_clamped(float cos_a, float sin_a, float cos_b, float sin_b, float& c, float& s)
{
    if (cos_a >= cos_b) {
        c = 1.0f;
        s = 0.0f;
    } else {
        c = cos_a * cos_b + sin_a * sin_b;
        s = sin_a * cos_b - cos_a * sin_b;
    }
}

inline float safe_sqrt(float x) { return std::sqrt(std::max(0.0f, x)); }

/// cos(alpha + beta) for alpha, beta in [0, pi] by their cosines, -1 past pi.
inline float cos_sum(float cos_a, float cos_b)
{
    if (cos_a < -cos_b) return -1.0f;  // alpha + beta > pi
    return std::max(-1.0f, cos_a * cos_b - safe_sqrt(1.0f - cos_a * cos_a) * safe_sqrt(1.0f - cos_b * cos_b));
}

/// What a group of lights adds up to, before its cone is known.
struct Group {
    glm::vec3 lo{kInf}, hi{-kInf};
    float phi = 0, range = 0;
    glm::vec3 w_sum{0.0f};
    float cos_e = 1;
    std::uint32_t count = 0;
    bool point = false;

    void add(const Prim& q)
    {
        lo = glm::min(lo, q.p);
        hi = glm::max(hi, q.p);
        phi += q.phi;
        range = std::max(range, q.range);
        w_sum += q.w;
        cos_e = std::min(cos_e, q.cos_e);
        ++count;
        point |= q.point;
    }
    void add(const Group& g)
    {
        lo = glm::min(lo, g.lo);
        hi = glm::max(hi, g.hi);
        phi += g.phi;
        range = std::max(range, g.range);
        w_sum += g.w_sum;
        cos_e = std::min(cos_e, g.cos_e);
        count += g.count;
        point |= g.point;
    }
    /// The mean axis; false when the group's cone must be the whole sphere.
    bool axis(glm::vec3& w) const
    {
        if (point) return false;
        const float len = glm::length(w_sum);
        if (!(len > 1e-3f * float(count))) return false;  // axes cancel out
        w = w_sum / len;
        return true;
    }
};

/// The solid-angle measure of a cone of axes spread theta_o, emitting theta_e about each (Conty Estevez and Kulla, eq. 1).
float orientation_measure(float cos_o, float cos_e)
{
    if (cos_o <= -1.0f) return 4.0f * std::numbers::pi_v<float>;
    const float theta_o = std::acos(std::clamp(cos_o, -1.0f, 1.0f)), theta_e = std::acos(std::clamp(cos_e, -1.0f, 1.0f));
    const float theta_w = std::min(theta_o + theta_e, std::numbers::pi_v<float>);
    const float sin_o = std::sin(theta_o);
    return 2.0f * std::numbers::pi_v<float> * (1.0f - cos_o) +
           0.5f * std::numbers::pi_v<float> *
               (2.0f * theta_w * sin_o - std::cos(theta_o - 2.0f * theta_w) - 2.0f * theta_o * sin_o + cos_o);
}

/// Surface area of a box, every extent at least floor (lines and points are not free).
float area(glm::vec3 lo, glm::vec3 hi, float floor)
{
    const glm::vec3 e = glm::max(hi - lo, glm::vec3(floor));
    return 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
}

class Builder {
public:
    Builder(std::vector<Prim>& prims, std::vector<LightBounds>& nodes, std::vector<std::uint64_t>& trail,
            std::vector<std::uint32_t>& leaf_of, float phi_scale)
        : prims_(prims), nodes_(nodes), trail_(trail), leaf_of_(leaf_of), phi_scale_(phi_scale)
    {
    }

    /// Builds prims [begin, end) into nodes [node, node + 2n - 1); returns the subtree's depth.
    int build(std::uint32_t node, std::uint32_t begin, std::uint32_t end, int depth, std::uint64_t trail)
    {
        Group g;
        for (std::uint32_t i = begin; i < end; ++i) g.add(prims_[i]);
        LightBounds& b = nodes_[node];
        b.lo = g.lo;
        b.hi = g.hi;
        b.phi = g.phi * phi_scale_;
        b.max_range = g.range;
        b.cos_theta_e = g.point ? 0.0f : g.cos_e;
        glm::vec3 w;
        if (g.axis(w)) {
            float cos_o = 1.0f;
            for (std::uint32_t i = begin; i < end; ++i) cos_o = std::min(cos_o, glm::dot(w, prims_[i].w));
            b.w = w;
            b.cos_theta_o = cos_o <= -0.999f ? -1.0f : std::min(1.0f, cos_o);
        } else {
            b.w = glm::vec3(0.0f, 0.0f, 1.0f);
            b.cos_theta_o = -1.0f;
        }
        const std::uint32_t n = end - begin;
        if (n == 1) {
            b.leaf = true;
            b.index = prims_[begin].light;
            trail_[b.index] = trail;
            leaf_of_[b.index] = node;
            return depth;
        }
        b.leaf = false;
        const std::uint32_t mid = split(g, begin, end, depth);
        const std::uint32_t second = node + 2 * (mid - begin);
        b.index = second;
        const std::uint64_t bit = std::uint64_t(1) << depth;
        int d0 = 0, d1 = 0;
        if (n >= kParallel) {
            tbb::task_group tasks;
            tasks.run([&] { d0 = build(node + 1, begin, mid, depth + 1, trail); });
            d1 = build(second, mid, end, depth + 1, trail | bit);
            tasks.wait();
        } else {
            d0 = build(node + 1, begin, mid, depth + 1, trail);
            d1 = build(second, mid, end, depth + 1, trail | bit);
        }
        return std::max(d0, d1);
    }

private:
    /// Partitions [begin, end) in two non-empty halves; returns where the second starts.
    std::uint32_t split(const Group& g, std::uint32_t begin, std::uint32_t end, int depth)
    {
        const std::uint32_t n = end - begin;
        const glm::vec3 extent = g.hi - g.lo;
        int longest = 0;
        for (int a = 1; a < 3; ++a)
            if (extent[a] > extent[longest]) longest = a;
        const auto by_count = [&](int axis) {
            const std::uint32_t mid = begin + n / 2;
            if (extent[axis] > 0.0f)
                std::nth_element(prims_.begin() + begin, prims_.begin() + mid, prims_.begin() + end,
                                 [axis](const Prim& a, const Prim& b) { return a.p[axis] < b.p[axis]; });
            return mid;
        };
        if (!(extent[longest] > 0.0f) || depth >= kCountSplitDepth) return by_count(longest);
        if (n < kMidpoint) {
            const float c = 0.5f * (g.lo[longest] + g.hi[longest]);
            const auto it = std::partition(prims_.begin() + begin, prims_.begin() + end,
                                           [&](const Prim& q) { return q.p[longest] < c; });
            const std::uint32_t mid = std::uint32_t(it - prims_.begin());
            return mid == begin || mid == end ? by_count(longest) : mid;
        }
        // Binned SAOH: cost of a side = phi * M_omega * area, times the axis's Kr.
        const float floor = 1e-4f * extent[longest];
        float best = kInf;
        int best_axis = -1, best_split = 0;
        for (int a = 0; a < 3; ++a) {
            if (n < kThreeAxes && a != longest) continue;
            if (!(extent[a] > 0.0f)) continue;
            std::array<Group, kBuckets> buckets;
            std::array<float, kBuckets> bucket_cos_o;
            const float scale = float(kBuckets) / extent[a];
            const auto bucket_of = [&](const Prim& q) { return std::min(kBuckets - 1, int((q.p[a] - g.lo[a]) * scale)); };
            for (std::uint32_t i = begin; i < end; ++i) buckets[std::size_t(bucket_of(prims_[i]))].add(prims_[i]);
            std::array<glm::vec3, kBuckets> axes;
            bool spots = false;
            for (int k = 0; k < kBuckets; ++k) {
                bucket_cos_o[k] = -1.0f;
                if (buckets[k].count && buckets[k].axis(axes[k])) {
                    bucket_cos_o[k] = 1.0f;
                    spots = true;
                }
            }
            if (spots)
                for (std::uint32_t i = begin; i < end; ++i) {
                    const int k = bucket_of(prims_[i]);
                    if (bucket_cos_o[k] > -1.0f) bucket_cos_o[k] = std::min(bucket_cos_o[k], glm::dot(axes[k], prims_[i].w));
                }
            // The cone of buckets [from, to): their mean axis widened to every bucket's cone.
            const auto cost = [&](int from, int to) {
                Group side;
                for (int k = from; k < to; ++k) side.add(buckets[k]);
                glm::vec3 w;
                float cos_o = -1.0f;
                if (side.axis(w)) {
                    cos_o = 1.0f;
                    for (int k = from; k < to && cos_o > -1.0f; ++k)
                        if (buckets[k].count)
                            cos_o = bucket_cos_o[k] <= -1.0f ? -1.0f : std::min(cos_o, cos_sum(glm::dot(w, axes[k]), bucket_cos_o[k]));
                }
                return side.phi * orientation_measure(cos_o, side.point ? 0.0f : side.cos_e) * area(side.lo, side.hi, floor);
            };
            std::uint32_t left = 0;
            const float kr = extent[longest] / extent[a];
            for (int s = 1; s < kBuckets; ++s) {
                left += buckets[s - 1].count;
                if (left == 0 || left == n) continue;
                const float c = kr * (cost(0, s) + cost(s, kBuckets));
                if (c < best) {
                    best = c;
                    best_axis = a;
                    best_split = s;
                }
            }
        }
        if (best_axis < 0) return by_count(longest);
        const int a = best_axis;
        const float scale = float(kBuckets) / extent[a];
        const auto it = std::partition(prims_.begin() + begin, prims_.begin() + end, [&](const Prim& q) {
            return std::min(kBuckets - 1, int((q.p[a] - g.lo[a]) * scale)) < best_split;
        });
        const std::uint32_t mid = std::uint32_t(it - prims_.begin());
        return mid == begin || mid == end ? by_count(longest) : mid;
    }

    std::vector<Prim>& prims_;
    std::vector<LightBounds>& nodes_;
    std::vector<std::uint64_t>& trail_;
    std::vector<std::uint32_t>& leaf_of_;
    float phi_scale_;
};

/// The two children's probabilities from their importances (an infinite
/// one wins outright); false when neither can light the point.
inline bool branch(float ia, float ib, float& pa, float& pb)
{
    if (std::isinf(ia) || std::isinf(ib)) {
        ia = std::isinf(ia) ? 1.0f : 0.0f;
        ib = std::isinf(ib) ? 1.0f : 0.0f;
    }
    const float sum = ia + ib;
    if (!(sum > 0.0f)) return false;
    pa = ia / sum;
    pb = ib / sum;
    return true;
}

}  // namespace

float LightBounds::importance(glm::vec3 p, glm::vec3 n) const
{
    float window = 1.0f;
    if (max_range < kInf) {
        const glm::vec3 q = glm::max(glm::max(lo - p, p - hi), glm::vec3(0.0f));
        const float t = glm::dot(q, q) / (max_range * max_range);
        if (!(t < 1.0f)) return 0.0f;
        window = 1.0f - t * t;
    }
    const glm::vec3 half = 0.5f * (hi - lo);
    const float r2 = glm::dot(half, half);
    const glm::vec3 v = p - (lo + half);  // from the bounding sphere's centre to p
    const float d2 = glm::dot(v, v);
    if (!(d2 > 0.0f) && !(r2 > 0.0f)) return 0.0f;  // p on the light itself
    float imp = phi * window / std::max(d2, r2);
    if (d2 <= r2) return imp;  // inside the bounding sphere: no direction is ruled out
    const float sin2_b = r2 / d2, sin_b = std::sqrt(sin2_b), cos_b = safe_sqrt(1.0f - sin2_b);
    const glm::vec3 wi = v / std::sqrt(d2);
    if (cos_theta_o > -1.0f) {
        const float cos_w = glm::dot(w, wi), sin_w = safe_sqrt(1.0f - cos_w * cos_w);
        const float sin_o = safe_sqrt(1.0f - cos_theta_o * cos_theta_o);
        float cos_x, sin_x, cos_p, sin_p;
        sub_clamped(cos_w, sin_w, cos_theta_o, sin_o, cos_x, sin_x);
        sub_clamped(cos_x, sin_x, cos_b, sin_b, cos_p, sin_p);
        if (cos_p <= cos_theta_e) return 0.0f;
        imp *= cos_p;
    }
    if (n.x != 0.0f || n.y != 0.0f || n.z != 0.0f) {
        // The whole box behind the surface's plane (tighter than the sphere's cone).
        if (!(glm::dot(n, -v) + glm::dot(glm::abs(n), half) > 0.0f)) return 0.0f;
        const float cos_i = -glm::dot(n, wi), sin_i = safe_sqrt(1.0f - cos_i * cos_i);
        float cos_ip, sin_ip;
        sub_clamped(cos_i, sin_i, cos_b, sin_b, cos_ip, sin_ip);
        if (!(cos_ip > 0.0f)) return 0.0f;
        imp *= cos_ip;
    }
    return imp;
}

LightBvh::LightBvh(const Scene& scene, unsigned threads)
{
    const Stopwatch clock;
    const std::size_t count = scene.lights.size();
    shading_.resize(count);
    trail_.assign(count, 0);
    leaf_of_.assign(count, kNone);
    std::vector<Prim> prims;
    prims.reserve(count);
    double total = 0;
    for (std::uint32_t i = 0; i < count; ++i) {
        const PunctualLight& l = scene.lights[i];
        const bool spot = l.type == LightType::Spot;
        const float radius = l.range > 0.0f ? l.range : kInf;
        shading_[i] = {l.position, radius, l.intensity, l.cos_outer, l.direction, l.cos_inner, spot};
        const float phi = l.intensity.r + l.intensity.g + l.intensity.b;
        if (!(phi > 0.0f) || scene.meshes.empty()) continue;
        if (radius < kInf && !light_box(l, radius).overlaps(scene.bounds)) continue;  // lights nothing
        prims.push_back({l.position, phi, spot ? l.direction : glm::vec3(0.0f), spot ? l.cos_outer : 0.0f, radius, i, !spot});
        total += phi;
    }
    culled_ = count - prims.size();
    if (prims.empty()) {
        build_ms_ = clock.ms();
        return;
    }
    nodes_.resize(2 * prims.size() - 1);
    Builder builder(prims, nodes_, trail_, leaf_of_, float(1.0 / total));  // phi relative to the whole: no overflow
    tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : int(threads));
    arena.execute([&] { depth_ = builder.build(0, 0, std::uint32_t(prims.size()), 0, 0); });
    build_ms_ = clock.ms();
}

LightBounds LightBvh::light_bounds(std::uint32_t i) const
{
    if (leaf_of_[i] != kNone) return nodes_[leaf_of_[i]];
    return LightBounds{};  // phi 0: importance 0
}

std::optional<LightChoice> LightBvh::sample(glm::vec3 p, glm::vec3 n, float u) const
{
    if (nodes_.empty()) return std::nullopt;
    std::uint32_t k = 0;
    float pmf = 1.0f;
    u = std::clamp(u, 0.0f, kBelowOne);
    if (nodes_[0].leaf) {
        if (!(nodes_[0].importance(p, n) > 0.0f)) return std::nullopt;
        return LightChoice{nodes_[0].index, 1.0f};
    }
    while (!nodes_[k].leaf) {
        const std::uint32_t a = k + 1, b = nodes_[k].index;
        float pa, pb;
        if (!branch(nodes_[a].importance(p, n), nodes_[b].importance(p, n), pa, pb)) return std::nullopt;
        if (u < pa) {
            u = std::min(u / pa, kBelowOne);
            pmf *= pa;
            k = a;
        } else {
            u = std::min((u - pa) / pb, kBelowOne);
            pmf *= pb;
            k = b;
        }
    }
    return LightChoice{nodes_[k].index, pmf};
}

float LightBvh::pmf(glm::vec3 p, glm::vec3 n, std::uint32_t light) const
{
    if (light >= leaf_of_.size() || leaf_of_[light] == kNone) return 0.0f;
    if (nodes_[0].leaf) return nodes_[0].importance(p, n) > 0.0f ? 1.0f : 0.0f;
    const std::uint64_t bits = trail_[light];
    std::uint32_t k = 0;
    float pmf = 1.0f;
    for (int depth = 0; !nodes_[k].leaf; ++depth) {
        const std::uint32_t a = k + 1, b = nodes_[k].index;
        float pa, pb;
        if (!branch(nodes_[a].importance(p, n), nodes_[b].importance(p, n), pa, pb)) return 0.0f;
        const bool second = (bits >> depth) & 1u;
        pmf *= second ? pb : pa;
        k = second ? b : a;
    }
    return pmf;
}

std::size_t LightBvh::memory_bytes() const
{
    return nodes_.size() * sizeof(LightBounds) + shading_.size() * sizeof(ShadingLight) + trail_.size() * sizeof(std::uint64_t) +
           leaf_of_.size() * sizeof(std::uint32_t);
}

}  // namespace hbig
