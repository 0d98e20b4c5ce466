#include "render/light_bvh.h"

#include "scene/light.h"

#include <hbig/stopwatch.h>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <xmmintrin.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

namespace hbig {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint32_t kNone = ~std::uint32_t(0);
constexpr int kBuckets = 12;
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

/// Square root by the SSE instruction (no errno path); x >= 0.
inline float fast_sqrt(float x) { return _mm_cvtss_f32(_mm_sqrt_ss(_mm_set_ss(x))); }
inline float safe_sqrt(float x) { return fast_sqrt(std::max(0.0f, x)); }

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

    /// The group of one light.
    static Group of(const Prim& q) { return {q.p, q.p, q.phi, q.range, q.w, q.cos_e, 1, q.point}; }
    void add(const Prim& q) { add(of(q)); }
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

/// Spreads the low 10 bits of v to every third bit.
inline std::uint32_t spread_bits(std::uint32_t v)
{
    v &= 0x3ffu;
    v = (v | (v << 16)) & 0x030000ffu;
    v = (v | (v << 8)) & 0x0300f00fu;
    v = (v | (v << 4)) & 0x030c30c3u;
    v = (v | (v << 2)) & 0x09249249u;
    return v;
}

/// A run of lights adjacent in Morton order, the unit of the SAOH levels.
struct Cluster {
    Group g;
    glm::vec3 w{0.0f, 0.0f, 1.0f};  ///< cone axis
    float cos_o = -1;               ///< cone spread (-1: the sphere)
    glm::vec3 centre{0.0f};
    std::uint32_t begin = 0, end = 0;  ///< into the Morton-sorted lights
};

/// The cone of lights (spots only, with their mean axis) or of clusters.
template <class Item, class Axis, class Spread>
void cone_of(const Group& g, const Item* items, std::size_t n, Axis axis, Spread spread, glm::vec3& w, float& cos_o)
{
    w = glm::vec3(0.0f, 0.0f, 1.0f);
    cos_o = -1.0f;
    glm::vec3 mean;
    if (!g.axis(mean)) return;
    float c = 1.0f;
    for (std::size_t i = 0; i < n && c > -1.0f; ++i) c = std::min(c, cos_sum(glm::dot(mean, axis(items[i])), spread(items[i])));
    w = mean;
    cos_o = c <= -0.999f ? -1.0f : std::min(1.0f, c);
}

/// Builds the tree: lights sorted by Morton code, cut into clusters of at
/// most kCluster along the code's bits; binned SAOH over the clusters,
/// then the code's bits inside each cluster. Each subtree of n lights owns
/// nodes [node, node + 2n - 1) of the depth-first layout.
class Builder {
public:
    Builder(std::vector<Prim>& prims, PodBuffer<LightBounds>& nodes, std::vector<std::uint64_t>& trail,
            std::vector<std::uint32_t>& leaf_of, float phi_scale)
        : prims_(prims), nodes_(nodes), trail_(trail), leaf_of_(leaf_of), phi_scale_(phi_scale)
    {
    }

    int run()
    {
        sort_by_code();
        cut(0, std::uint32_t(prims_.size()));
        Group all;
        for (const Cluster& c : clusters_) all.add(c.g);
        return build_clusters(0, 0, std::uint32_t(clusters_.size()), all, 0, 0);
    }

private:
    static constexpr std::uint32_t kCluster = 16;         // lights per cluster at most
    static constexpr std::uint32_t kParallelClusters = 64;  // SAOH nodes this large build their halves in parallel
    static constexpr int kTopCountDepth = 24;  // SAOH nodes this deep split by count
    static constexpr int kBottomCountDepth = 56;  // cluster nodes this deep split by count (depth stays <= 64)

    void sort_by_code()
    {
        glm::vec3 lo(kInf), hi(-kInf);
        for (const Prim& q : prims_) {
            lo = glm::min(lo, q.p);
            hi = glm::max(hi, q.p);
        }
        const glm::vec3 extent = hi - lo;
        const glm::vec3 scale(extent.x > 0 ? 1023.0f / extent.x : 0.0f, extent.y > 0 ? 1023.0f / extent.y : 0.0f,
                              extent.z > 0 ? 1023.0f / extent.z : 0.0f);
        const std::size_t n = prims_.size();
        std::vector<std::uint64_t> keys(n), tmp(n);  // code << 32 | position
        for (std::size_t i = 0; i < n; ++i) {
            const glm::vec3 q = glm::clamp((prims_[i].p - lo) * scale, glm::vec3(0.0f), glm::vec3(1023.0f));
            const std::uint32_t code =
                spread_bits(std::uint32_t(q.x)) << 2 | spread_bits(std::uint32_t(q.y)) << 1 | spread_bits(std::uint32_t(q.z));
            keys[i] = std::uint64_t(code) << 32 | i;
        }
        // LSD radix sort on the 30-bit code, three 10-bit digits (stable: ties keep light order).
        for (int shift = 32; shift < 62; shift += 10) {
            std::array<std::uint32_t, 1025> start{};
            for (std::uint64_t k : keys) ++start[((k >> shift) & 1023u) + 1];
            for (std::size_t d = 1; d < start.size(); ++d) start[d] += start[d - 1];
            for (std::uint64_t k : keys) tmp[start[(k >> shift) & 1023u]++] = k;
            keys.swap(tmp);
        }
        std::vector<Prim> sorted;
        sorted.reserve(n);
        codes_.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            sorted.push_back(prims_[keys[i] & 0xffffffffu]);
            codes_[i] = std::uint32_t(keys[i] >> 32);
        }
        prims_.swap(sorted);
    }

    /// Where [begin, end) splits at the highest bit its codes differ in;
    /// by count where they are all equal.
    std::uint32_t code_split(std::uint32_t begin, std::uint32_t end) const
    {
        const std::uint32_t first = codes_[begin], last = codes_[end - 1];
        if (first == last) return begin + (end - begin) / 2;
        const std::uint32_t bit = 1u << (31 - std::countl_zero(first ^ last));
        return std::uint32_t(std::partition_point(codes_.begin() + begin, codes_.begin() + end,
                                                  [bit](std::uint32_t c) { return !(c & bit); }) -
                             codes_.begin());
    }

    Group summary(std::uint32_t begin, std::uint32_t end) const
    {
        Group g;
        for (std::uint32_t i = begin; i < end; ++i) g.add(prims_[i]);
        return g;
    }

    void cut(std::uint32_t begin, std::uint32_t end)
    {
        if (end - begin > kCluster) {
            const std::uint32_t mid = code_split(begin, end);
            cut(begin, mid);
            cut(mid, end);
            return;
        }
        Cluster c;
        c.g = summary(begin, end);
        c.begin = begin;
        c.end = end;
        c.centre = 0.5f * (c.g.lo + c.g.hi);
        cone_of(c.g, prims_.data() + begin, end - begin, [](const Prim& q) { return q.w; }, [](const Prim&) { return 1.0f; }, c.w,
                c.cos_o);
        clusters_.push_back(c);
    }

    /// Writes node's bounds (g and its cone).
    void write(std::uint32_t node, const Group& g, glm::vec3 w, float cos_o)
    {
        LightBounds& b = nodes_[node];
        b.lo = g.lo;
        b.hi = g.hi;
        b.phi = g.phi * phi_scale_;
        b.max_range = g.range;
        b.cos_theta_e = g.point ? 0.0f : g.cos_e;
        b.w = w;
        b.cos_theta_o = cos_o;
        b.leaf = false;
    }

    /// What a subtree built bottom-up reports to its parent.
    struct Built {
        Group g;
        glm::vec3 w{0.0f, 0.0f, 1.0f};
        float cos_o = -1;
        int depth = 0;
    };

    /// Lights [begin, end) of one cluster, split along their codes; each
    /// node's bounds are its children's merged (one pass per cluster, not per level).
    Built build_lights(std::uint32_t node, std::uint32_t begin, std::uint32_t end, int depth, std::uint64_t trail)
    {
        Built r;
        if (end - begin == 1) {
            const Prim& q = prims_[begin];
            r.g.add(q);
            if (!q.point) {
                r.w = q.w;
                r.cos_o = 1.0f;
            }
            r.depth = depth;
            write(node, r.g, r.w, r.cos_o);
            LightBounds& b = nodes_[node];
            b.leaf = true;
            b.index = q.light;
            trail_[q.light] = trail;
            leaf_of_[q.light] = node;
            return r;
        }
        const std::uint32_t mid = depth >= kBottomCountDepth ? begin + (end - begin) / 2 : code_split(begin, end);
        const std::uint32_t other = node + 2 * (mid - begin);
        const Built a = build_lights(node + 1, begin, mid, depth + 1, trail);
        const Built b = build_lights(other, mid, end, depth + 1, trail | std::uint64_t(1) << depth);
        r.g = a.g;
        r.g.add(b.g);
        r.depth = std::max(a.depth, b.depth);
        glm::vec3 mean;
        if (r.g.axis(mean)) {
            const float c = std::min(cos_sum(glm::dot(mean, a.w), a.cos_o), cos_sum(glm::dot(mean, b.w), b.cos_o));
            r.w = mean;
            r.cos_o = c <= -0.999f ? -1.0f : std::min(1.0f, c);
        }
        write(node, r.g, r.w, r.cos_o);
        nodes_[node].index = other;
        return r;
    }

    /// Clusters [begin, end), summarised by g, split by binned SAOH.
    int build_clusters(std::uint32_t node, std::uint32_t begin, std::uint32_t end, const Group& g, int depth, std::uint64_t trail)
    {
        if (end - begin == 1) {
            const Cluster& c = clusters_[begin];
            return build_lights(node, c.begin, c.end, depth, trail).depth;
        }
        glm::vec3 w;
        float cos_o;
        cone_of(g, clusters_.data() + begin, end - begin, [](const Cluster& c) { return c.w; }, [](const Cluster& c) { return c.cos_o; },
                w, cos_o);
        write(node, g, w, cos_o);
        Group first, second;
        const std::uint32_t mid = split(g, begin, end, depth, first, second);
        const std::uint32_t other = node + 2 * first.count;
        nodes_[node].index = other;
        const std::uint64_t bit = std::uint64_t(1) << depth;
        int d0 = 0, d1 = 0;
        if (end - begin >= kParallelClusters) {
            tbb::task_group tasks;
            tasks.run([&] { d0 = build_clusters(node + 1, begin, mid, first, depth + 1, trail); });
            d1 = build_clusters(other, mid, end, second, depth + 1, trail | bit);
            tasks.wait();
        } else {
            d0 = build_clusters(node + 1, begin, mid, first, depth + 1, trail);
            d1 = build_clusters(other, mid, end, second, depth + 1, trail | bit);
        }
        return std::max(d0, d1);
    }

    /// Partitions clusters [begin, end) in two non-empty halves, summarised
    /// into first and second; returns where the second starts.
    std::uint32_t split(const Group& g, std::uint32_t begin, std::uint32_t end, int depth, Group& first, Group& second)
    {
        const std::uint32_t n = end - begin;
        glm::vec3 clo(kInf), chi(-kInf);  // the centres' box
        for (std::uint32_t i = begin; i < end; ++i) {
            clo = glm::min(clo, clusters_[i].centre);
            chi = glm::max(chi, clusters_[i].centre);
        }
        const glm::vec3 extent = chi - clo;
        int longest = 0;
        for (int a = 1; a < 3; ++a)
            if (extent[a] > extent[longest]) longest = a;
        const auto summarise = [&](std::uint32_t mid) {
            first = Group{};
            second = Group{};
            for (std::uint32_t i = begin; i < mid; ++i) first.add(clusters_[i].g);
            for (std::uint32_t i = mid; i < end; ++i) second.add(clusters_[i].g);
            return mid;
        };
        const auto by_count = [&](int axis) {
            const std::uint32_t mid = begin + n / 2;
            if (extent[axis] > 0.0f)
                std::nth_element(clusters_.begin() + begin, clusters_.begin() + mid, clusters_.begin() + end,
                                 [axis](const Cluster& a, const Cluster& b) { return a.centre[axis] < b.centre[axis]; });
            return summarise(mid);
        };
        if (!(extent[longest] > 0.0f) || depth >= kTopCountDepth) return by_count(longest);
        // Binned SAOH on every axis: cost of a side = phi * M_omega * area, times the axis's Kr.
        std::array<std::array<Group, kBuckets>, 3> buckets;
        std::array<float, 3> scale{};
        for (int a = 0; a < 3; ++a) scale[a] = extent[a] > 0.0f ? float(kBuckets) / extent[a] : 0.0f;
        const auto bucket_of = [&](const Cluster& c, int a) { return std::min(kBuckets - 1, int((c.centre[a] - clo[a]) * scale[a])); };
        for (std::uint32_t i = begin; i < end; ++i)
            for (int a = 0; a < 3; ++a) buckets[a][std::size_t(bucket_of(clusters_[i], a))].add(clusters_[i].g);
        const float floor = 1e-4f * std::max({g.hi.x - g.lo.x, g.hi.y - g.lo.y, g.hi.z - g.lo.z});
        const bool spots = !g.point;  // some cluster has a cone narrower than the sphere
        float best = kInf;
        int best_axis = -1, best_split = 0;
        for (int a = 0; a < 3; ++a) {
            if (!(extent[a] > 0.0f)) continue;
            const std::array<Group, kBuckets>& bk = buckets[a];
            // Bucket cones (where there are spots): each bucket's mean axis
            // widened to its clusters' cones; a side's, its mean axis
            // widened to its buckets'.
            std::array<glm::vec3, kBuckets> axes;
            std::array<float, kBuckets> bucket_cos_o;
            bool cones = false;
            for (int k = 0; k < kBuckets; ++k) {
                bucket_cos_o[k] = -1.0f;
                if (spots && bk[k].count && bk[k].axis(axes[k])) {
                    bucket_cos_o[k] = 1.0f;
                    cones = true;
                }
            }
            if (cones)
                for (std::uint32_t i = begin; i < end; ++i) {
                    const Cluster& c = clusters_[i];
                    const int k = bucket_of(c, a);
                    if (bucket_cos_o[k] > -1.0f) bucket_cos_o[k] = std::min(bucket_cos_o[k], cos_sum(glm::dot(axes[k], c.w), c.cos_o));
                }
            const auto cost = [&](const Group& side, int from, int to) {
                float cos_o = -1.0f;
                glm::vec3 w;
                if (cones && side.axis(w)) {
                    cos_o = 1.0f;
                    for (int k = from; k < to && cos_o > -1.0f; ++k)
                        if (bk[k].count)
                            cos_o = bucket_cos_o[k] <= -1.0f ? -1.0f : std::min(cos_o, cos_sum(glm::dot(w, axes[k]), bucket_cos_o[k]));
                }
                return side.phi * orientation_measure(cos_o, side.point ? 0.0f : side.cos_e) * area(side.lo, side.hi, floor);
            };
            std::array<float, kBuckets> right_cost{};  // of buckets [s, kBuckets)
            Group right;
            for (int s = kBuckets - 1; s >= 1; --s) {
                right.add(bk[s]);
                right_cost[s] = right.count ? cost(right, s, kBuckets) : 0.0f;
            }
            Group left;
            const float kr = extent[longest] / extent[a];
            for (int s = 1; s < kBuckets; ++s) {
                left.add(bk[s - 1]);
                if (left.count == 0 || left.count == g.count) continue;
                const float c = kr * (cost(left, 0, s) + right_cost[s]);
                if (c < best) {
                    best = c;
                    best_axis = a;
                    best_split = s;
                }
            }
        }
        if (best_axis < 0) return by_count(longest);
        const int a = best_axis;
        const auto it = std::partition(clusters_.begin() + begin, clusters_.begin() + end,
                                       [&](const Cluster& c) { return bucket_of(c, a) < best_split; });
        const std::uint32_t mid = std::uint32_t(it - clusters_.begin());
        if (mid == begin || mid == end) return by_count(longest);
        return summarise(mid);
    }

    std::vector<Prim>& prims_;
    PodBuffer<LightBounds>& nodes_;
    std::vector<std::uint64_t>& trail_;
    std::vector<std::uint32_t>& leaf_of_;
    float phi_scale_;
    std::vector<std::uint32_t> codes_;  ///< per sorted light
    std::vector<Cluster> clusters_;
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

namespace {

/// LightBounds::importance, inlined into the descent.
[[gnu::always_inline]] inline float importance_of(const LightBounds& b, glm::vec3 p, glm::vec3 n)
{
    float window = 1.0f;
    if (b.max_range < kInf) {
        const glm::vec3 q = glm::max(glm::max(b.lo - p, p - b.hi), glm::vec3(0.0f));
        const float t = glm::dot(q, q) / (b.max_range * b.max_range);
        if (!(t < 1.0f)) return 0.0f;
        window = 1.0f - t * t;
    }
    const glm::vec3 half = 0.5f * (b.hi - b.lo);
    const float r2 = glm::dot(half, half);
    const glm::vec3 v = p - (b.lo + half);  // from the bounding sphere's centre to p
    const float d2 = glm::dot(v, v);
    if (!(d2 > 0.0f) && !(r2 > 0.0f)) return 0.0f;  // p on the light itself
    float imp = b.phi * window / std::max(d2, r2);
    if (d2 <= r2) return imp;  // inside the bounding sphere: no direction is ruled out
    const float sin2_b = r2 / d2, sin_b = fast_sqrt(sin2_b), cos_b = safe_sqrt(1.0f - sin2_b);
    const glm::vec3 wi = v * (1.0f / fast_sqrt(d2));
    if (b.cos_theta_o > -1.0f) {
        const float cos_w = glm::dot(b.w, wi), sin_w = safe_sqrt(1.0f - cos_w * cos_w);
        const float sin_o = safe_sqrt(1.0f - b.cos_theta_o * b.cos_theta_o);
        float cos_x, sin_x, cos_p, sin_p;
        sub_clamped(cos_w, sin_w, b.cos_theta_o, sin_o, cos_x, sin_x);
        sub_clamped(cos_x, sin_x, cos_b, sin_b, cos_p, sin_p);
        if (cos_p <= b.cos_theta_e) return 0.0f;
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

}  // namespace

float LightBounds::importance(glm::vec3 p, glm::vec3 n) const { return importance_of(*this, p, n); }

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
    arena.execute([&] { depth_ = builder.run(); });
    build_ms_ = clock.ms();
}

LightBounds LightBvh::light_bounds(std::uint32_t i) const
{
    if (leaf_of_[i] != kNone) return nodes_[leaf_of_[i]];
    return LightBounds{};  // phi 0: importance 0
}

std::optional<LightChoice> LightBvh::sample(glm::vec3 p, glm::vec3 n, float u) const
{
    if (nodes_.size() == 0) return std::nullopt;
    std::uint32_t k = 0;
    float pmf = 1.0f;
    u = std::clamp(u, 0.0f, kBelowOne);
    if (nodes_[0].leaf) {
        if (!(importance_of(nodes_[0], p, n) > 0.0f)) return std::nullopt;
        return LightChoice{nodes_[0].index, 1.0f};
    }
    while (!nodes_[k].leaf) {
        const std::uint32_t a = k + 1, b = nodes_[k].index;
        float pa, pb;
        if (!branch(importance_of(nodes_[a], p, n), importance_of(nodes_[b], p, n), pa, pb)) return std::nullopt;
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
    if (nodes_[0].leaf) return importance_of(nodes_[0], p, n) > 0.0f ? 1.0f : 0.0f;
    const std::uint64_t bits = trail_[light];
    std::uint32_t k = 0;
    float pmf = 1.0f;
    for (int depth = 0; !nodes_[k].leaf; ++depth) {
        const std::uint32_t a = k + 1, b = nodes_[k].index;
        float pa, pb;
        if (!branch(importance_of(nodes_[a], p, n), importance_of(nodes_[b], p, n), pa, pb)) return 0.0f;
        const bool second = (bits >> depth) & 1u;
        pmf *= second ? pb : pa;
        k = second ? b : a;
    }
    return pmf;
}

LookupStats LightBvh::stats() const
{
    LookupStats s;
    s.build_ms = build_ms_;
    s.memory_bytes = memory_bytes();
    return s;
}

std::size_t LightBvh::memory_bytes() const
{
    return nodes_.size() * sizeof(LightBounds) + shading_.size() * sizeof(ShadingLight) + trail_.size() * sizeof(std::uint64_t) +
           leaf_of_.size() * sizeof(std::uint32_t);
}

}  // namespace hbig
