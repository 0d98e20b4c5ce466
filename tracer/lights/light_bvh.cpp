#include "lights/light_bvh.h"

#include "lights/light.h"

#include <hbig/stopwatch.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

namespace hbig {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kBuckets = 12;
constexpr float kBelowOne = 1.0f - std::numeric_limits<float>::epsilon() / 2;
constexpr float kPad = 1.0f / (1 << 20);  ///< relative padding of bounds against rounding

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

// ---- The importance in lanes: one template for one float and for eight
// (two SSE halves), with the same operations in the same order, so a lane
// of the descent equals LightBounds::importance bit for bit. min and max
// have the SSE instructions' meaning (the second operand where either is
// NaN); masks are bool for one lane.

inline float vmin(float a, float b) { return a < b ? a : b; }
inline float vmax(float a, float b) { return a > b ? a : b; }
inline float vsqrt(float x) { return fast_sqrt(x); }
inline float select(bool m, float a, float b) { return m ? a : b; }
inline float keep(bool m, float a) { return m ? a : 0.0f; }
inline bool and_not(bool ruled, bool m) { return m && !ruled; }

/// Eight float lanes as two SSE registers.
struct F8 {
    __m128 a, b;
    F8() = default;
    F8(__m128 x, __m128 y) : a(x), b(y) {}
    explicit F8(float x) : a(_mm_set1_ps(x)), b(a) {}
    static F8 load(const float* p) { return {_mm_load_ps(p), _mm_load_ps(p + 4)}; }
    void store(float* p) const
    {
        _mm_store_ps(p, a);
        _mm_store_ps(p + 4, b);
    }
};
/// Eight lanes' masks (all ones or all zeros per lane).
struct M8 {
    __m128 a, b;
};
inline F8 operator+(F8 x, F8 y) { return {_mm_add_ps(x.a, y.a), _mm_add_ps(x.b, y.b)}; }
inline F8 operator-(F8 x, F8 y) { return {_mm_sub_ps(x.a, y.a), _mm_sub_ps(x.b, y.b)}; }
inline F8 operator*(F8 x, F8 y) { return {_mm_mul_ps(x.a, y.a), _mm_mul_ps(x.b, y.b)}; }
inline F8 operator/(F8 x, F8 y) { return {_mm_div_ps(x.a, y.a), _mm_div_ps(x.b, y.b)}; }
inline F8 vmin(F8 x, F8 y) { return {_mm_min_ps(x.a, y.a), _mm_min_ps(x.b, y.b)}; }
inline F8 vmax(F8 x, F8 y) { return {_mm_max_ps(x.a, y.a), _mm_max_ps(x.b, y.b)}; }
inline F8 vsqrt(F8 x) { return {_mm_sqrt_ps(x.a), _mm_sqrt_ps(x.b)}; }
inline M8 operator<(F8 x, F8 y) { return {_mm_cmplt_ps(x.a, y.a), _mm_cmplt_ps(x.b, y.b)}; }
inline M8 operator<=(F8 x, F8 y) { return {_mm_cmple_ps(x.a, y.a), _mm_cmple_ps(x.b, y.b)}; }
inline M8 operator>(F8 x, F8 y) { return {_mm_cmpgt_ps(x.a, y.a), _mm_cmpgt_ps(x.b, y.b)}; }
inline M8 operator>=(F8 x, F8 y) { return {_mm_cmpge_ps(x.a, y.a), _mm_cmpge_ps(x.b, y.b)}; }
inline M8 operator&(M8 x, M8 y) { return {_mm_and_ps(x.a, y.a), _mm_and_ps(x.b, y.b)}; }
inline M8 operator|(M8 x, M8 y) { return {_mm_or_ps(x.a, y.a), _mm_or_ps(x.b, y.b)}; }
inline F8 select(M8 m, F8 x, F8 y)
{
    return {_mm_or_ps(_mm_and_ps(m.a, x.a), _mm_andnot_ps(m.a, y.a)), _mm_or_ps(_mm_and_ps(m.b, x.b), _mm_andnot_ps(m.b, y.b))};
}
inline F8 keep(M8 m, F8 x) { return {_mm_and_ps(m.a, x.a), _mm_and_ps(m.b, x.b)}; }
/// m without the lanes ruled out.
inline M8 and_not(M8 ruled, M8 m) { return {_mm_andnot_ps(ruled.a, m.a), _mm_andnot_ps(ruled.b, m.b)}; }

/// cos and sin of max(0, a - b) for angles in [0, pi] given by their cos and sin.
template <class F>
inline void sub_clamped(F cos_a, F sin_a, F cos_b, F sin_b, F& c, F& s)
{
    const auto whole = cos_a >= cos_b;
    c = select(whole, F(1.0f), cos_a * cos_b + sin_a * sin_b);
    s = select(whole, F(0.0f), sin_a * cos_b - cos_a * sin_b);
}

inline bool any(bool m) { return m; }
inline bool any(M8 m) { return _mm_movemask_ps(_mm_or_ps(m.a, m.b)) != 0; }

/// A child's bounds as lanes (see the header for the terms).
template <class F>
struct Lanes {
    F c[3], h[3], r, phi, inv_range2, inv_near2, w[3], cos_o, sin_o, cos_e;
};

/// The importance of each lane at p; has_n: n is a normal (not zero).
template <class F>
[[gnu::always_inline]] inline F importance_lanes(const Lanes<F>& b, glm::vec3 p, glm::vec3 n, bool has_n)
{
    const F zero(0.0f), one(1.0f);
    const F vx = F(p.x) - b.c[0], vy = F(p.y) - b.c[1], vz = F(p.z) - b.c[2];  // from the box's centre to p
    // The window: zero past the largest range (t = 0 without one).
    const F qx = vmax(vmax(vx, zero - vx) - b.h[0], zero), qy = vmax(vmax(vy, zero - vy) - b.h[1], zero),
            qz = vmax(vmax(vz, zero - vz) - b.h[2], zero);
    const F t = (qx * qx + qy * qy + qz * qz) * b.inv_range2;
    const F d2 = vx * vx + vy * vy + vz * vz, r2 = b.r * b.r;
    auto ok = (t < one) & (b.phi > zero) & ((d2 > zero) | (r2 > zero));  // not an empty lane, not p on the light itself
    const F window = one - t * t;
    const F inv = one / vsqrt(d2);
    // Outside the bounding sphere: I / d^2, and the cones can rule directions out; inside, I / r^2.
    const auto outside = d2 > r2;
    F imp = b.phi * window * (inv * inv);
    if (any(d2 <= r2)) imp = select(outside, imp, b.phi * window / r2);
    const F sin_b = vmin(b.r * inv, one), cos_b = vsqrt(vmax(one - sin_b * sin_b, zero));
    const F wx = vx * inv, wy = vy * inv, wz = vz * inv;
    const auto cone = outside & (b.cos_o > F(-1.0f));
    if (any(cone)) {
        const F cos_w = b.w[0] * wx + b.w[1] * wy + b.w[2] * wz;
        const F sin_w = vsqrt(vmax(one - cos_w * cos_w, zero));
        F cos_x, sin_x, cos_p, sin_p;
        sub_clamped(cos_w, sin_w, b.cos_o, b.sin_o, cos_x, sin_x);
        sub_clamped(cos_x, sin_x, cos_b, sin_b, cos_p, sin_p);
        ok = and_not(cone & (cos_p <= b.cos_e), ok);
        imp = imp * select(cone, cos_p, one);
    }
    if (has_n) {
        // The whole box behind the surface's plane (tighter than the sphere's cone).
        const F nx(n.x), ny(n.y), nz(n.z), ax(std::fabs(n.x)), ay(std::fabs(n.y)), az(std::fabs(n.z));
        const F plane = (zero - (nx * vx + ny * vy + nz * vz)) + (ax * b.h[0] + ay * b.h[1] + az * b.h[2]);
        const F cos_i = zero - (nx * wx + ny * wy + nz * wz), sin_i = vsqrt(vmax(one - cos_i * cos_i, zero));
        F cos_ip, sin_ip;
        sub_clamped(cos_i, sin_i, cos_b, sin_b, cos_ip, sin_ip);
        ok = and_not(and_not((plane > zero) & (cos_ip > zero), outside), ok);  // outside, unless both hold
        imp = imp * select(outside, cos_ip, one);
    }
    const auto near = b.inv_near2 > zero;
    if (any(near)) {
        // A leaf's far-field factor 1 - w(d) = min(1, (d^2 / r^2)^2).
        const F s = d2 * b.inv_near2;
        imp = imp * select(near, vmin(s * s, one), one);
    }
    return keep(ok, imp);
}

Lanes<F8> load_lanes(const LightNode& nd)
{
    Lanes<F8> b;
    for (int a = 0; a < 3; ++a) {
        b.c[a] = F8::load(nd.c[a]);
        b.h[a] = F8::load(nd.h[a]);
        b.w[a] = F8::load(nd.w[a]);
    }
    b.r = F8::load(nd.r);
    b.phi = F8::load(nd.phi);
    b.inv_range2 = F8::load(nd.inv_range2);
    b.inv_near2 = F8::load(nd.inv_near2);
    b.cos_o = F8::load(nd.cos_o);
    b.sin_o = F8::load(nd.sin_o);
    b.cos_e = F8::load(nd.cos_e);
    return b;
}

/// The probabilities of node's lanes at p (their importances over their
/// sum; infinite ones share outright); false when none can light p.
[[gnu::always_inline]] inline bool lane_probabilities(const LightNode& nd, glm::vec3 p, glm::vec3 n, bool has_n, float* prob)
{
    F8 imp = importance_lanes(load_lanes(nd), p, n, has_n);
    const F8 inf(kInf);
    const M8 is_inf = {_mm_cmpeq_ps(imp.a, inf.a), _mm_cmpeq_ps(imp.b, inf.b)};
    if (_mm_movemask_ps(_mm_or_ps(is_inf.a, is_inf.b))) imp = keep(is_inf, F8(1.0f));
    const __m128 s4 = _mm_add_ps(imp.a, imp.b);                               // lanes k + k+4
    const __m128 s2 = _mm_add_ps(s4, _mm_movehl_ps(s4, s4));                  // (0+4)+(2+6), (1+5)+(3+7)
    const __m128 s1 = _mm_add_ss(s2, _mm_shuffle_ps(s2, s2, _MM_SHUFFLE(1, 1, 1, 1)));
    const float sum = _mm_cvtss_f32(s1);
    if (!(sum > 0.0f)) return false;
    (imp / F8(sum)).store(prob);
    return true;
}

}  // namespace

namespace {

/// A piece of the tree not yet split: clusters [begin, end), or lights
/// [begin, end) of the sorted order inside one cluster, holding count lights.
struct Part {
    std::uint32_t begin = 0, end = 0, count = 0;
    bool lights = false;
};

/// Builds the tree: lights sorted by Morton code, cut into clusters of at
/// most kCluster along the code's bits; nodes made top-down by splitting
/// their largest part (binned SAOH over clusters, the code's bits inside a
/// cluster) until they hold eight.
class Builder {
public:
    /// inv_near2: per light, a leaf's LightBounds::inv_near2 (null: none).
    Builder(LightNode* nodes, std::uint32_t* parent, std::uint32_t* leaf_of, float phi_scale, const float* inv_near2 = nullptr)
        : nodes_(nodes), parent_(parent), leaf_of_(leaf_of), phi_scale_(phi_scale), inv_near2_(inv_near2)
    {
    }

    /// Builds over the kept lights (lo..hi their positions' box) as
    /// shading reads them; returns the tree's depth in nodes.
    int run(const ShadingLight* shading, const std::vector<std::uint32_t>& kept, glm::vec3 lo, glm::vec3 hi)
    {
        sort_by_code(shading, kept, lo, hi);
        cut(0, std::uint32_t(prims_.size()));
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, clusters_.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i < r.end(); ++i) finish_cluster(clusters_[i]);
        });
        const Part root{0, std::uint32_t(clusters_.size()), std::uint32_t(prims_.size()), false};
        return make_node(root, LightNode::kEmpty, 1).depth;
    }

    std::uint32_t node_count() const { return next_node_.load(); }

private:
    static constexpr std::uint32_t kCluster = 16;            // lights per cluster at most
    static constexpr std::uint32_t kLeafLanes = 8;           // a part this small can become leaves
    static constexpr std::uint32_t kParallelLights = 2048;   // children this large are built in parallel
    static constexpr int kCountDepth = 12;                   // nodes this deep split clusters by count
    static constexpr int kLightCountDepth = 40;              // and lights by count (depth stays small)

    /// The kept lights as prims in Morton order of their positions (lo..hi their box).
    void sort_by_code(const ShadingLight* shading, const std::vector<std::uint32_t>& kept, glm::vec3 lo, glm::vec3 hi)
    {
        const glm::vec3 extent = hi - lo;
        const glm::vec3 scale(extent.x > 0 ? 1023.0f / extent.x : 0.0f, extent.y > 0 ? 1023.0f / extent.y : 0.0f,
                              extent.z > 0 ? 1023.0f / extent.z : 0.0f);
        const std::size_t n = kept.size();
        PodBuffer<std::uint64_t> keys(n), tmp(n);  // code << 32 | light
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i < r.end(); ++i) {
                const glm::vec3 q = glm::clamp((shading[kept[i]].position - lo) * scale, glm::vec3(0.0f), glm::vec3(1023.0f));
                const std::uint32_t code =
                    spread_bits(std::uint32_t(q.x)) << 2 | spread_bits(std::uint32_t(q.y)) << 1 | spread_bits(std::uint32_t(q.z));
                keys[i] = std::uint64_t(code) << 32 | kept[i];
            }
        });
        // LSD radix sort on the 30-bit code, three 10-bit digits (stable: ties keep light order).
        for (int shift = 32; shift < 62; shift += 10) {
            std::array<std::uint32_t, 1025> start{};
            for (std::size_t i = 0; i < n; ++i) ++start[((keys[i] >> shift) & 1023u) + 1];
            for (std::size_t d = 1; d < start.size(); ++d) start[d] += start[d - 1];
            for (std::size_t i = 0; i < n; ++i) tmp[start[(keys[i] >> shift) & 1023u]++] = keys[i];
            keys.swap(tmp);
        }
        prims_.resize(n);
        codes_.resize(n);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i < r.end(); ++i) {
                const std::uint32_t light = std::uint32_t(keys[i] & 0xffffffffu);
                const ShadingLight& l = shading[light];  // one line per light, unlike the scene's
                prims_[i] = {l.position,
                             l.intensity.r + l.intensity.g + l.intensity.b,
                             l.spot ? l.direction : glm::vec3(0.0f),
                             l.spot ? l.cos_outer : 0.0f,
                             l.radius,
                             light,
                             !l.spot};
                codes_[i] = std::uint32_t(keys[i] >> 32);
            }
        });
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

    /// The clusters' ranges along the codes (their bounds come after, in parallel).
    void cut(std::uint32_t begin, std::uint32_t end)
    {
        if (end - begin > kCluster) {
            const std::uint32_t mid = code_split(begin, end);
            cut(begin, mid);
            cut(mid, end);
            return;
        }
        Cluster c;
        c.begin = begin;
        c.end = end;
        clusters_.push_back(c);
    }

    void finish_cluster(Cluster& c) const
    {
        c.g = summary(c.begin, c.end);
        c.centre = 0.5f * (c.g.lo + c.g.hi);
        cone_of(c.g, prims_.data() + c.begin, c.end - c.begin, [](const Prim& q) { return q.w; }, [](const Prim&) { return 1.0f; }, c.w,
                c.cos_o);
    }

    /// The number of lights in clusters [begin, end).
    std::uint32_t lights_in(std::uint32_t begin, std::uint32_t end) const
    {
        std::uint32_t n = 0;
        for (std::uint32_t c = begin; c < end; ++c) n += clusters_[c].end - clusters_[c].begin;
        return n;
    }

    /// Splits part (two or more lights) in two.
    void split_part(const Part& part, int depth, Part& first, Part& second)
    {
        if (!part.lights && part.end - part.begin == 1) {  // one cluster: its lights
            const Cluster& c = clusters_[part.begin];
            split_part({c.begin, c.end, part.count, true}, depth, first, second);
            return;
        }
        const std::uint32_t mid = part.lights ? (depth >= kLightCountDepth ? part.begin + (part.end - part.begin) / 2
                                                                            : code_split(part.begin, part.end))
                                              : split(part.begin, part.end, depth);
        first = {part.begin, mid, part.lights ? mid - part.begin : lights_in(part.begin, mid), part.lights};
        second = {mid, part.end, part.count - first.count, part.lights};
    }

    /// The sorted position of a part of one light.
    std::uint32_t only_light(const Part& p) const { return p.lights ? p.begin : clusters_[p.begin].begin; }

    /// Appends part's lights, one part each, to parts.
    void leaves(const Part& part, std::array<Part, LightNode::kLanes>& parts, int& n) const
    {
        const auto add = [&](std::uint32_t begin, std::uint32_t end) {
            for (std::uint32_t i = begin; i < end; ++i) parts[std::size_t(n++)] = {i, i + 1, 1, true};
        };
        if (part.lights) {
            add(part.begin, part.end);
            return;
        }
        for (std::uint32_t c = part.begin; c < part.end; ++c) add(clusters_[c].begin, clusters_[c].end);
    }

    /// Part's bounds as a lane holds them.
    LightBounds bounds_of(const Part& part) const
    {
        Group g;
        glm::vec3 w(0.0f, 0.0f, 1.0f);
        float cos_o = -1.0f;
        if (part.count == 1) {
            const Prim& q = prims_[only_light(part)];
            g = Group::of(q);
            if (!q.point) {
                w = q.w;
                cos_o = 1.0f;
            }
        } else if (part.lights) {
            g = summary(part.begin, part.end);
            cone_of(g, prims_.data() + part.begin, part.end - part.begin, [](const Prim& q) { return q.w; }, [](const Prim&) { return 1.0f; },
                    w, cos_o);
        } else if (part.end - part.begin == 1) {
            const Cluster& c = clusters_[part.begin];
            g = c.g;
            w = c.w;
            cos_o = c.cos_o;
        } else {
            for (std::uint32_t c = part.begin; c < part.end; ++c) g.add(clusters_[c].g);
            cone_of(g, clusters_.data() + part.begin, part.end - part.begin, [](const Cluster& c) { return c.w; },
                    [](const Cluster& c) { return c.cos_o; }, w, cos_o);
        }
        LightBounds b;
        if (g.count == 1) {
            b.centre = g.lo;  // exact: half and radius 0
        } else {
            // Padded by a few units in the last place of the largest
            // coordinate: the box about the rounded centre holds every light.
            const glm::vec3 big = glm::max(glm::abs(g.lo), glm::abs(g.hi));
            b.centre = 0.5f * (g.lo + g.hi);
            b.half = 0.5f * (g.hi - g.lo) + big * kPad;
            b.radius = fast_sqrt(glm::dot(b.half, b.half)) * (1.0f + kPad);
        }
        b.phi = g.phi * phi_scale_;
        b.inv_range2 = g.range < kInf ? 1.0f / (g.range * g.range) * (1.0f - kPad) : 0.0f;
        if (part.count == 1 && inv_near2_) b.inv_near2 = inv_near2_[prims_[only_light(part)].light];
        b.w = w;
        b.cos_theta_o = cos_o;
        b.sin_theta_o = safe_sqrt(1.0f - cos_o * cos_o);
        b.cos_theta_e = g.point ? 0.0f : g.cos_e;
        return b;
    }

    struct Made {
        std::uint32_t node = 0;
        int depth = 0;  ///< of its deepest node
    };

    /// Makes the node of part (two or more lights, or the root) at depth.
    Made make_node(const Part& part, std::uint32_t parent_ref, int depth)
    {
        const std::uint32_t node = next_node_.fetch_add(1, std::memory_order_relaxed);
        parent_[node] = parent_ref;
        std::array<Part, LightNode::kLanes> parts;
        int n = 1;
        parts[0] = part;
        const auto split_at = [&](int k) {
            Part a, b;
            split_part(parts[std::size_t(k)], depth, a, b);
            parts[std::size_t(k)] = a;
            parts[std::size_t(n++)] = b;
        };
        while (n < LightNode::kLanes) {
            int largest = 0;
            for (int k = 1; k < n; ++k)
                if (parts[std::size_t(k)].count > parts[std::size_t(largest)].count) largest = k;
            const std::uint32_t most = parts[std::size_t(largest)].count;
            if (most <= 1) break;  // all leaves
            if (most > kLeafLanes) {
                split_at(largest);
                continue;
            }
            // Every part would fit a node of leaves: make leaves here of
            // those that fit the free lanes, smallest first; the others
            // become nodes of leaves (no node of few lanes above them).
            bool expanded = false;
            for (;;) {
                int smallest = -1;
                for (int k = 0; k < n; ++k) {
                    const std::uint32_t c = parts[std::size_t(k)].count;
                    if (c >= 2 && std::uint32_t(n) - 1 + c <= std::uint32_t(LightNode::kLanes) &&
                        (smallest < 0 || c < parts[std::size_t(smallest)].count))
                        smallest = k;
                }
                if (smallest < 0) break;
                const Part p = parts[std::size_t(smallest)];
                parts[std::size_t(smallest)] = parts[std::size_t(--n)];
                leaves(p, parts, n);
                expanded = true;
            }
            if (!expanded) break;
        }
        LightNode& nd = nodes_[node];
        for (int k = 0; k < n; ++k) nd.set(k, bounds_of(parts[std::size_t(k)]));
        for (int k = n; k < LightNode::kLanes; ++k) {
            nd.set(k, LightBounds{});
            nd.child[k] = LightNode::kEmpty;
        }
        // Leaves, then the child nodes (the large ones in parallel).
        std::array<int, LightNode::kLanes> depths{};
        std::optional<tbb::task_group> tasks;  // only where a child is large (a task group is not free)
        for (int k = 0; k < n; ++k) {
            const Part& p = parts[std::size_t(k)];
            const std::uint32_t ref = node << 3 | std::uint32_t(k);
            depths[std::size_t(k)] = depth;
            if (p.count == 1) {
                const std::uint32_t light = prims_[only_light(p)].light;
                nd.child[k] = LightNode::kLeaf | light;
                leaf_of_[light] = ref;
                continue;
            }
            const auto child = [this, &nd, &depths, &parts, ref, k, depth] {
                const Made m = make_node(parts[std::size_t(k)], ref, depth + 1);
                nd.child[k] = m.node;
                depths[std::size_t(k)] = m.depth;
            };
            if (p.count >= kParallelLights) {
                if (!tasks) tasks.emplace();
                tasks->run(child);
            } else {
                child();
            }
        }
        if (tasks) tasks->wait();
        return {node, *std::max_element(depths.begin(), depths.begin() + n)};
    }

    /// Partitions clusters [begin, end) in two non-empty halves; returns
    /// where the second starts.
    std::uint32_t split(std::uint32_t begin, std::uint32_t end, int depth)
    {
        const std::uint32_t n = end - begin;
        glm::vec3 clo(kInf), chi(-kInf);  // the centres' box
        Group g;
        for (std::uint32_t i = begin; i < end; ++i) {
            clo = glm::min(clo, clusters_[i].centre);
            chi = glm::max(chi, clusters_[i].centre);
            g.add(clusters_[i].g);
        }
        const glm::vec3 extent = chi - clo;
        int longest = 0;
        for (int a = 1; a < 3; ++a)
            if (extent[a] > extent[longest]) longest = a;
        const auto by_count = [&](int axis) {
            const std::uint32_t mid = begin + n / 2;
            if (extent[axis] > 0.0f)
                std::nth_element(clusters_.begin() + begin, clusters_.begin() + mid, clusters_.begin() + end,
                                 [axis](const Cluster& a, const Cluster& b) { return a.centre[axis] < b.centre[axis]; });
            return mid;
        };
        if (!(extent[longest] > 0.0f) || depth >= kCountDepth || n < kSmallClusters) return by_count(longest);
        // Binned SAOH on every axis: cost of a side = phi * M_omega * area, times the axis's Kr.
        std::array<std::array<Group, kBuckets>, 3> buckets;
        std::array<float, 3> scale{};
        for (int a = 0; a < 3; ++a) scale[a] = extent[a] > 0.0f ? float(kBuckets) / extent[a] : 0.0f;
        const auto bucket_of = [&](const Cluster& c, int a) { return std::min(kBuckets - 1, int((c.centre[a] - clo[a]) * scale[a])); };
        // Three axes for large nodes, the longest below.
        const int first_axis = n >= kThreeAxisClusters ? 0 : longest, last_axis = n >= kThreeAxisClusters ? 2 : longest;
        for (std::uint32_t i = begin; i < end; ++i)
            for (int a = first_axis; a <= last_axis; ++a) buckets[a][std::size_t(bucket_of(clusters_[i], a))].add(clusters_[i].g);
        const float floor = 1e-4f * std::max({g.hi.x - g.lo.x, g.hi.y - g.lo.y, g.hi.z - g.lo.z});
        const bool spots = !g.point;  // some cluster has a cone narrower than the sphere
        float best = kInf;
        int best_axis = -1, best_split = 0;
        for (int a = first_axis; a <= last_axis; ++a) {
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
        return mid;
    }

    static constexpr std::uint32_t kSmallClusters = 8;       // fewer clusters split by count
    static constexpr std::uint32_t kThreeAxisClusters = 64;  // this many try all three axes

    std::vector<Prim> prims_;  ///< the kept lights in Morton order
    LightNode* nodes_;
    std::uint32_t* parent_;
    std::uint32_t* leaf_of_;
    float phi_scale_;
    const float* inv_near2_;
    std::vector<std::uint32_t> codes_;  ///< per sorted light
    std::vector<Cluster> clusters_;
    alignas(64) std::atomic<std::uint32_t> next_node_{0};  ///< its own cache line: the members above are read by every thread
};

/// The lane the descent takes for u, and u rescaled within it.
inline int choose(const float* prob, float& u)
{
    float cum = 0.0f, before = 0.0f;
    int k = -1;
    for (int j = 0; j < LightNode::kLanes; ++j) {
        if (!(prob[j] > 0.0f)) continue;
        k = j;
        before = cum;
        if (u < cum + prob[j]) break;
        cum += prob[j];
    }
    u = std::min((u - before) / prob[k], kBelowOne);  // the last lane takes what rounding left over
    return k;
}

}  // namespace

float LightBounds::importance(glm::vec3 p, glm::vec3 n) const
{
    Lanes<float> b;
    for (int a = 0; a < 3; ++a) {
        b.c[a] = centre[a];
        b.h[a] = half[a];
        b.w[a] = w[a];
    }
    b.r = radius;
    b.phi = phi;
    b.inv_range2 = inv_range2;
    b.inv_near2 = inv_near2;
    b.cos_o = cos_theta_o;
    b.sin_o = sin_theta_o;
    b.cos_e = cos_theta_e;
    return importance_lanes(b, p, n, n.x != 0.0f || n.y != 0.0f || n.z != 0.0f);
}

LightBounds LightNode::bounds(int k) const
{
    LightBounds b;
    for (int a = 0; a < 3; ++a) {
        b.centre[a] = c[a][k];
        b.half[a] = h[a][k];
        b.w[a] = w[a][k];
    }
    b.radius = r[k];
    b.phi = phi[k];
    b.inv_range2 = inv_range2[k];
    b.inv_near2 = inv_near2[k];
    b.cos_theta_o = cos_o[k];
    b.sin_theta_o = sin_o[k];
    b.cos_theta_e = cos_e[k];
    return b;
}

void LightNode::set(int k, const LightBounds& b)
{
    for (int a = 0; a < 3; ++a) {
        c[a][k] = b.centre[a];
        h[a][k] = b.half[a];
        w[a][k] = b.w[a];
    }
    r[k] = b.radius;
    phi[k] = b.phi;
    inv_range2[k] = b.inv_range2;
    inv_near2[k] = b.inv_near2;
    cos_o[k] = b.cos_theta_o;
    sin_o[k] = b.sin_theta_o;
    cos_e[k] = b.cos_theta_e;
}

LightBvh::LightBvh(const Scene& scene, unsigned threads) : LightBvh(scene, threads, 0.0f) {}

LightBvh::LightBvh(const Scene& scene, unsigned threads, float near_cutoff)
{
    const Stopwatch clock;
    const std::size_t count = scene.lights.size();
    shading_.resize(count);
    leaf_of_.resize(count);
    tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : int(threads));
    arena.execute([&] {
        // What shading reads, and which lights can light anything (in parallel: a spot's box is some work).
        std::vector<std::uint8_t> keep(count);
        inv_near2_.assign(near_cutoff > 0.0f ? count : 0, 0.0f);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i < r.end(); ++i) {
                const PunctualLight& l = scene.lights[i];
                const bool spot = l.type == LightType::Spot;
                const float radius = l.range > 0.0f ? l.range : kInf;
                shading_[i] = {l.position, radius, l.intensity, l.cos_outer, l.direction, l.cos_inner, spot, std::uint32_t(i)};
                leaf_of_[i] = LightNode::kEmpty;
                const float phi = l.intensity.r + l.intensity.g + l.intensity.b;
                keep[i] = phi > 0.0f && !scene.meshes.empty() && (radius == kInf || light_box(l, radius).overlaps(scene.bounds));
                // A far field's BVH holds the lights without range, each with its near window.
                if (near_cutoff > 0.0f) {
                    keep[i] = keep[i] && radius == kInf;
                    inv_near2_[i] = near_cutoff / std::max({l.intensity.r, l.intensity.g, l.intensity.b});
                }
            }
        });
        std::vector<std::uint32_t> kept;
        kept.reserve(count);
        double total = 0;
        glm::vec3 lo(kInf), hi(-kInf);
        for (std::uint32_t i = 0; i < count; ++i) {
            if (!keep[i]) continue;
            const PunctualLight& l = scene.lights[i];
            kept.push_back(i);
            total += l.intensity.r + l.intensity.g + l.intensity.b;
            lo = glm::min(lo, l.position);
            hi = glm::max(hi, l.position);
        }
        culled_ = count - kept.size();
        prepare_ms_ = clock.ms();
        if (kept.empty()) return;
        // A node has eight lanes, or its parts are at most eight lights and
        // every subtree of such a node holds two lights or more a node: of
        // n nodes, at most (n - 1) / 8 hold the others, the rest L / 2.
        const std::size_t capacity = 4 * kept.size() / 7 + 2;
        nodes_.resize(capacity);
        parent_.resize(capacity);
        Builder builder(nodes_.data(), parent_.data(), leaf_of_.data(), float(1.0 / total), inv_near2_.empty() ? nullptr : inv_near2_.data());
        depth_ = builder.run(shading_.data(), kept, lo, hi);
        node_count_ = builder.node_count();
    });
    build_ms_ = clock.ms() - prepare_ms_;
}

LightBounds LightBvh::light_bounds(std::uint32_t i) const
{
    if (i >= leaf_of_.size() || leaf_of_[i] == LightNode::kEmpty) return LightBounds{};  // phi 0: importance 0
    return nodes_[leaf_of_[i] >> 3].bounds(int(leaf_of_[i] & 7u));
}

std::array<float, LightNode::kLanes> LightBvh::importances(std::uint32_t node, glm::vec3 p, glm::vec3 n) const
{
    alignas(16) std::array<float, LightNode::kLanes> out;
    importance_lanes(load_lanes(nodes_[node]), p, n, n.x != 0.0f || n.y != 0.0f || n.z != 0.0f).store(out.data());
    return out;
}

std::optional<LightChoice> LightBvh::sample(glm::vec3 p, glm::vec3 n, float u) const
{
    if (node_count_ == 0) return std::nullopt;
    const bool has_n = n.x != 0.0f || n.y != 0.0f || n.z != 0.0f;
    u = std::clamp(u, 0.0f, kBelowOne);
    float pmf = 1.0f;
    std::uint32_t node = 0;
    for (;;) {
        const LightNode& nd = nodes_[node];
        alignas(16) float prob[LightNode::kLanes];
        if (!lane_probabilities(nd, p, n, has_n, prob)) return std::nullopt;
        const int k = choose(prob, u);
        pmf *= prob[k];
        if (nd.leaf(k)) return LightChoice{nd.target(k), pmf};
        node = nd.child[k];
    }
}

std::size_t LightBvh::sample_stratified(glm::vec3 p, glm::vec3 n, float xi, std::size_t count, float* us, LightChoice* out) const
{
    if (node_count_ == 0 || count == 0) return 0;
    for (std::size_t j = 0; j < count; ++j) us[j] = std::clamp((float(j) + xi) / float(count), 0.0f, kBelowOne);  // ascending
    std::size_t found = 0;
    descend(0, us, count, 1.0f, p, n, n.x != 0.0f || n.y != 0.0f || n.z != 0.0f, out, found);
    return found;
}

/// The samples us[0..m) (ascending) that reached node with probability
/// pmf: each goes to the lane choose() would give it, rescaled the same way.
void LightBvh::descend(std::uint32_t node, float* us, std::size_t m, float pmf, glm::vec3 p, glm::vec3 n, bool has_n, LightChoice* out,
                       std::size_t& found) const
{
    const LightNode& nd = nodes_[node];
    alignas(16) float prob[LightNode::kLanes];
    if (!lane_probabilities(nd, p, n, has_n, prob)) return;  // a dead end for all of them
    int last = -1;
    for (int k = 0; k < LightNode::kLanes; ++k)
        if (prob[k] > 0.0f) last = k;
    float cum = 0.0f;
    std::size_t i = 0;
    for (int k = 0; k <= last && i < m; ++k) {
        if (!(prob[k] > 0.0f)) continue;
        const float before = cum, upto = cum + prob[k];
        const std::size_t b = i;
        if (k == last)
            i = m;  // what rounding left over, as choose()
        else
            while (i < m && us[i] < upto) ++i;
        cum = upto;
        if (i == b) continue;
        for (std::size_t q = b; q < i; ++q) us[q] = std::min((us[q] - before) / prob[k], kBelowOne);
        const float pk = pmf * prob[k];
        if (nd.leaf(k)) {
            for (std::size_t q = b; q < i; ++q) out[found++] = {nd.target(k), pk};
        } else {
            descend(nd.child[k], us + b, i - b, pk, p, n, has_n, out, found);
        }
    }
}

float LightBvh::pmf(glm::vec3 p, glm::vec3 n, std::uint32_t light) const
{
    if (light >= leaf_of_.size() || leaf_of_[light] == LightNode::kEmpty) return 0.0f;
    // The path from the leaf up, then its choices top-down as sample() makes them.
    std::array<std::uint32_t, 64> path;
    int m = 0;
    for (std::uint32_t ref = leaf_of_[light];; ref = parent_[ref >> 3]) {
        path[std::size_t(m++)] = ref;
        if ((ref >> 3) == 0) break;
    }
    const bool has_n = n.x != 0.0f || n.y != 0.0f || n.z != 0.0f;
    float pmf = 1.0f;
    for (int j = m - 1; j >= 0; --j) {
        alignas(16) float prob[LightNode::kLanes];
        if (!lane_probabilities(nodes_[path[std::size_t(j)] >> 3], p, n, has_n, prob)) return 0.0f;
        pmf *= prob[path[std::size_t(j)] & 7u];
    }
    return pmf;
}

float LightBvh::far_weight(std::uint32_t light, glm::vec3 p) const
{
    if (light >= inv_near2_.size()) return 1.0f;
    // importance_lanes' factor for a leaf (centre: the light's position).
    const glm::vec3 v = p - shading_[light].position;
    const float s = (v.x * v.x + v.y * v.y + v.z * v.z) * inv_near2_[light];
    return std::min(s * s, 1.0f);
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
    return node_count_ * (sizeof(LightNode) + sizeof(std::uint32_t)) + shading_.size() * (sizeof(ShadingLight) + sizeof(std::uint32_t)) +
           inv_near2_.size() * sizeof(float);
}

}  // namespace hbig
