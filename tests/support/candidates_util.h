// support/candidates_util.h - an independent implementation of the
// DESIGN.md §3 candidate predicate, boxes and points that probe its edge
// cases, and candidate sets printed for failure messages: what the HBIG and
// lookup suites compare grids and strategies with.
#pragma once

#include <hbig/grid.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace hbig::support {

/// The slab of x written from the DESIGN.md text, independently of
/// layout.h: int(clamp(floor((x - lo) * inv), 0, R - 1)) in float32.
inline std::uint32_t design_slab(float x, float lo, float inv, std::uint32_t R)
{
    volatile float d = x - lo;  // volatile: one rounding per operation, no contraction
    volatile float t = d * inv;
    float f = std::floor(float(t));
    if (!(f >= 0.0f)) f = 0.0f;  // also NaN
    if (f > float(R - 1)) f = float(R - 1);
    return std::uint32_t(f);
}

/// Candidates of p by the predicate of DESIGN.md §3 over the grid's own
/// bounds: entries that overlap the bounds and whose slab range contains
/// p's slab on all three axes. Ascending original indices.
inline std::vector<std::uint32_t> design_candidates(const std::vector<Box>& boxes, const Box& B, std::uint32_t R,
                                                    Vec3 p)
{
    std::vector<std::uint32_t> out;
    if (!B.contains(p)) return out;
    float inv[3];
    std::uint32_t ps[3];
    for (int a = 0; a < 3; ++a) {
        inv[a] = float(R) / (B.hi[a] - B.lo[a]);
        ps[a] = design_slab(p[a], B.lo[a], inv[a], R);
    }
    for (std::size_t i = 0; i < boxes.size(); ++i) {
        const Box& b = boxes[i];
        bool hit = b.overlaps(B);
        for (int a = 0; a < 3 && hit; ++a)
            hit = design_slab(b.lo[a], B.lo[a], inv[a], R) <= ps[a] && ps[a] <= design_slab(b.hi[a], B.lo[a], inv[a], R);
        if (hit) out.push_back(std::uint32_t(i));
    }
    return out;
}

/// Boxes whose containment of p is checked directly; ascending.
inline std::vector<std::uint32_t> containing(const std::vector<Box>& boxes, Vec3 p)
{
    std::vector<std::uint32_t> out;
    for (std::size_t i = 0; i < boxes.size(); ++i)
        if (boxes[i].contains(p)) out.push_back(std::uint32_t(i));
    return out;
}

/// The grid's candidates of p, ascending; fails the test on a duplicate.
inline std::vector<std::uint32_t> grid_candidates(const Grid& g, Vec3 p)
{
    std::vector<std::uint32_t> out;
    g.for_each_candidate(p, [&](std::uint32_t i) { out.push_back(i); });
    std::sort(out.begin(), out.end());
    return out;
}

inline std::string str(Vec3 p)
{
    std::ostringstream s;
    s.precision(9);
    s << "(" << p.x << ", " << p.y << ", " << p.z << ")";
    return s.str();
}

inline std::string str(const std::vector<std::uint32_t>& v, std::size_t max = 16)
{
    std::ostringstream s;
    s << "{";
    for (std::size_t i = 0; i < v.size() && i < max; ++i) s << (i ? " " : "") << v[i];
    if (v.size() > max) s << " ... (" << v.size() << ")";
    s << "}";
    return s.str();
}

/// The first difference of two ascending sets, described.
inline std::string first_difference(const std::vector<std::uint32_t>& want, const std::vector<std::uint32_t>& got)
{
    std::vector<std::uint32_t> missing, extra;
    std::set_difference(want.begin(), want.end(), got.begin(), got.end(), std::back_inserter(missing));
    std::set_difference(got.begin(), got.end(), want.begin(), want.end(), std::back_inserter(extra));
    return "missing " + str(missing) + ", extra " + str(extra) + "; want " + str(want) + ", got " + str(got);
}

/// The scene box of the predicate suites, a 30 x 13 x 14 box off the origin.
inline constexpr Box kScene{{-5.0f, 0.0f, 2.0f}, {25.0f, 13.0f, 16.0f}};

/// Probe points for a suite over n entries: n * points (the predicate's
/// cost) stays near 2e7.
inline std::size_t point_budget(std::size_t n)
{
    return std::clamp<std::size_t>(20'000'000 / std::max<std::size_t>(n, 1), 150, 3000);
}

/// Boxes in a scene box, sizes log-uniform from far below a slab to the
/// whole scene, some of zero size; fixed seed.
inline std::vector<Box> mixed_boxes(std::size_t n, const Box& scene, std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    std::vector<Box> boxes(n);
    for (Box& b : boxes) {
        const float kind = u01(rng);
        for (int a = 0; a < 3; ++a) {
            const float ext = scene.hi[a] - scene.lo[a];
            const float c = scene.lo[a] + u01(rng) * ext;
            float h = 0.0f;
            if (kind < 0.05f)
                h = 0.0f;  // a point box
            else if (kind < 0.10f)
                h = ext;  // covers the scene
            else
                h = ext * std::pow(10.0f, -5.0f + 5.0f * u01(rng)) * 0.5f;
            b.lo[a] = c - h;
            b.hi[a] = c + h;
        }
    }
    return boxes;
}

/// Points that probe every edge case of a grid with bounds B and resolution
/// R over these boxes: uniform (also beyond B), on box faces, edges and
/// corners, on slab boundaries and their float neighbours, on B's faces,
/// edges and corners, and just outside B.
inline std::vector<Vec3> probe_points(const std::vector<Box>& boxes, const Box& B, std::uint32_t R, std::size_t count,
                                      std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    std::uniform_int_distribution<int> pick3(0, 2);
    const auto in_b = [&](int a, float margin) {
        const float ext = B.hi[a] - B.lo[a];
        return B.lo[a] - margin * ext + u01(rng) * (1 + 2 * margin) * ext;
    };
    const auto nudge = [&](float x) {
        const int steps = std::uniform_int_distribution<int>(-2, 2)(rng);
        for (int i = 0; i < std::abs(steps); ++i) x = std::nextafter(x, steps > 0 ? INFINITY : -INFINITY);
        return x;
    };
    std::vector<Vec3> pts;
    pts.reserve(count);
    while (pts.size() < count) {
        Vec3 p;
        switch (pts.size() % 5) {
        case 0:  // uniform, a little beyond B too
            for (int a = 0; a < 3; ++a) p[a] = in_b(a, 0.05f);
            break;
        case 1:  // on a box's face, edge or corner (exactly, or a float step off)
            if (boxes.empty()) {
                for (int a = 0; a < 3; ++a) p[a] = in_b(a, 0.0f);
            } else {
                const Box& b = boxes[std::uniform_int_distribution<std::size_t>(0, boxes.size() - 1)(rng)];
                for (int a = 0; a < 3; ++a) {
                    const int k = pick3(rng);
                    p[a] = k == 0 ? b.lo[a] : k == 1 ? b.hi[a] : b.lo[a] + u01(rng) * (b.hi[a] - b.lo[a]);
                    if (u01(rng) < 0.3f) p[a] = nudge(p[a]);
                }
            }
            break;
        case 2:  // on slab boundaries and their neighbours
            for (int a = 0; a < 3; ++a) {
                const std::uint32_t k = std::uniform_int_distribution<std::uint32_t>(0, R)(rng);
                const float ext = B.hi[a] - B.lo[a];
                p[a] = nudge(B.lo[a] + float(double(k) * double(ext) / double(R)));
            }
            break;
        case 3:  // on B's faces, edges, corners
            for (int a = 0; a < 3; ++a) {
                const int k = pick3(rng);
                p[a] = k == 0 ? B.lo[a] : k == 1 ? B.hi[a] : in_b(a, 0.0f);
            }
            break;
        default:  // just outside B on one axis
            for (int a = 0; a < 3; ++a) p[a] = in_b(a, 0.0f);
            {
                const int a = pick3(rng);
                p[a] = u01(rng) < 0.5f ? std::nextafter(B.lo[a], -INFINITY) : std::nextafter(B.hi[a], INFINITY);
            }
            break;
        }
        pts.push_back(p);
    }
    return pts;
}

}  // namespace hbig::support
