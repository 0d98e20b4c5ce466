#include "support/stress_util.h"

#include "support/candidates_util.h"
#include "scenegen/room.h"

#include <limits>
#include <stdexcept>

namespace hbig::support {
namespace {

/// Room lights of one size, about two per point, wherever the room stands.
std::vector<Box> stress_room(std::uint32_t n, std::uint64_t seed, float offset = 0, float scale = 1)
{
    return room_boxes(n, seed, {.per_point = 2.0, .jitter = 0.0f, .offset = offset, .scale = scale});
}

}  // namespace

std::vector<StressScene> stress_scenes()
{
    std::vector<StressScene> s;
    s.push_back({"offset_1e4", stress_room(3000, 1, 1e4f), {}, {}});
    s.push_back({"offset_1e6", stress_room(3000, 1, 1e6f), {}, {}});
    s.push_back({"offset_1e7", stress_room(3000, 1, 1e7f), {}, {}});
    s.push_back({"offset_minus_1e6", stress_room(2000, 2, -1e6f), {}, {}});
    s.push_back({"extent_1e_6", stress_room(3000, 3, 0, 1e-6f), {}, {}});
    s.push_back({"extent_1e6", stress_room(3000, 4, 0, 1e6f), {}, {}});
    s.push_back({"extent_1e_6_at_1e4", stress_room(1500, 5, 1e4f, 1e-6f), {}, {}});

    StressScene zero{"zero_size_boxes", stress_room(2000, 6), {}, {}};
    for (Box& b : zero.boxes) {
        b.hi = b.lo;
        zero.points.push_back(b.lo);
    }
    s.push_back(std::move(zero));

    const Box one{{1, 2, 3}, {4, 5, 6}};
    s.push_back({"identical_boxes", std::vector<Box>(1500, one), {one.lo, one.hi, {2.5f, 3.5f, 4.5f}}, {}});
    // Identical points: the bounds are degenerate on every axis and widened.
    const Box point{{7, -8, 9}, {7, -8, 9}};
    s.push_back({"identical_point_boxes", std::vector<Box>(1200, point), {point.lo}, {}});

    // Same centre, different sizes: all Morton codes tie.
    StressScene centroids{"identical_centroids", {}, {{5, 5, 5}}, {}};
    for (int i = 0; i < 2000; ++i) {
        const float h = 0.001f * float(1 + i);
        centroids.boxes.push_back({{5 - h, 5 - h, 5 - h}, {5 + h, 5 + h, 5 + h}});
    }
    s.push_back(std::move(centroids));

    std::vector<Box> huge = stress_room(1500, 7);
    for (std::size_t i = 0; i < huge.size(); i += 3) huge[i] = {{-1e30f, -1e30f, -1e30f}, {1e30f, 1e30f, 1e30f}};
    s.push_back({"huge_boxes_explicit_bounds", huge, {}, Box{{10, 4, 4}, {12, 6, 6}}});
    s.push_back({"huge_boxes", huge, {}, {}});

    const float big = std::numeric_limits<float>::max();
    StressScene extreme{"values_near_flt_max", stress_room(1100, 8),
                        {{big, big, big}, {-big, 0.5f, 0.5f}, {1, 1, 1}}, {}};
    extreme.boxes.push_back({{-big, -big, -big}, {big, big, big}});
    extreme.boxes.push_back({{big, big, big}, {big, big, big}});
    extreme.boxes.push_back({{-big, 0, 0}, {-big, 1, 1}});
    s.push_back(std::move(extreme));
    return s;
}

StressScene stress_scene(const std::string& name)
{
    for (StressScene& s : stress_scenes())
        if (s.name == name) return std::move(s);
    throw std::out_of_range("no stress scene " + name);
}

std::vector<Vec3> stress_points(const StressScene& scene, std::uint32_t resolution)
{
    const Box B = resolve_bounds(scene.boxes, scene.bounds, resolution);
    std::vector<Vec3> pts = probe_points(scene.boxes, B, resolution, 1500, scene.boxes.size() + 17);
    pts.insert(pts.end(), scene.points.begin(), scene.points.end());
    return pts;
}

std::vector<std::vector<Box>> invalid_entry_sets()
{
    const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                         -std::numeric_limits<float>::infinity()};
    std::vector<std::vector<Box>> sets;
    for (float v : bad)
        for (int a = 0; a < 6; ++a) {
            std::vector<Box> boxes = stress_room(50, 9);
            float* f = a < 3 ? &boxes[kInvalidEntry].lo[a] : &boxes[kInvalidEntry].hi[a - 3];
            *f = v;
            sets.push_back(std::move(boxes));
        }
    return sets;
}

}  // namespace hbig::support
