// support/stress_util.h - the numerical stress scenes (DESIGN.md §3, §9):
// scenes far from the origin, tiny and huge extents, zero-size and identical
// boxes, identical centroids, boxes far larger than the bounds, extreme
// finite values, and entries with NaN or infinite coordinates. The HBIG suite
// checks the grid on them, the lookup suite every strategy.
#pragma once

#include <hbig/grid.h>

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace hbig::support {

/// One stress scene.
struct StressScene {
    std::string name;            ///< letters, digits and underscores (a test name)
    std::vector<Box> boxes;
    std::vector<Vec3> points;    ///< the scene's own edge cases, probed besides probe_points
    std::optional<Box> bounds;   ///< explicit grid bounds; none: the default bounds
};

/// Prints the scene's name (GoogleTest's name for a parameter value).
inline void PrintTo(const StressScene& scene, std::ostream* os) { *os << scene.name; }

/// Every stress scene, in a fixed order; the same on every call.
std::vector<StressScene> stress_scenes();

/// The scene of that name; throws std::out_of_range for another name.
StressScene stress_scene(const std::string& name);

/// The points a suite probes a scene with at resolution R: probe_points over
/// its (resolved) bounds, then the scene's own points.
std::vector<Vec3> stress_points(const StressScene& scene, std::uint32_t resolution);

/// The entry that invalid_entry_sets spoils.
inline constexpr std::uint32_t kInvalidEntry = 42;

/// Sets of room boxes in which entry kInvalidEntry has one NaN, +Inf or -Inf
/// coordinate: every such value on each of its six coordinates.
std::vector<std::vector<Box>> invalid_entry_sets();

}  // namespace hbig::support
