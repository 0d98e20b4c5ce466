// hbig/types.h - the vocabulary of the HBIG library (DESIGN.md §3): points,
// closed boxes (the entries), build options and build timings. Headers that
// only pass boxes and points around include this file rather than grid.h.
#ifndef HBIG_TYPES_H
#define HBIG_TYPES_H

#include <hbig/layout.h>

#include <cstddef>
#include <cstdint>
#include <optional>

namespace hbig {

/// A point or a vector in float32.
struct Vec3 {
    float x = 0.0f, y = 0.0f, z = 0.0f;
    constexpr float operator[](int axis) const { return axis == 0 ? x : axis == 1 ? y : z; }
    constexpr float& operator[](int axis) { return axis == 0 ? x : axis == 1 ? y : z; }
};

/// A closed axis-aligned box [lo, hi].
struct Box {
    Vec3 lo, hi;
    /// True when lo <= p <= hi on every axis (NaN is never contained).
    constexpr bool contains(Vec3 p) const
    {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z &&
               p.z <= hi.z;
    }
    /// True when the closed boxes share at least one point.
    constexpr bool overlaps(const Box& b) const
    {
        return lo.x <= b.hi.x && hi.x >= b.lo.x && lo.y <= b.hi.y && hi.y >= b.lo.y &&
               lo.z <= b.hi.z && hi.z >= b.lo.z;
    }
};

/// A switch that can be left to the library (on from kAutoThreshold entries).
enum class Toggle { Auto, On, Off };

/// Resolves a Toggle for n entries.
constexpr bool resolve(Toggle t, std::size_t n)
{
    return t == Toggle::On || (t == Toggle::Auto && n >= kAutoThreshold);
}

/// What to build.
struct BuildOptions {
    /// Slabs per axis, 1..65536.
    std::uint32_t resolution = kDefaultResolution;
    Toggle sort = Toggle::Auto;
    Toggle hierarchy = Toggle::Auto;
    /// Grid bounds; default: the union of the entry boxes. Either way a
    /// degenerate axis is widened (see resolve_bounds).
    std::optional<Box> bounds;
    /// Worker threads for the build; 0 = TBB's default.
    unsigned threads = 0;
};

/// The centroid (lo + hi) * 0.5 of a box, in float32.
constexpr Vec3 centroid(const Box& b)
{
    return {(b.lo.x + b.hi.x) * 0.5f, (b.lo.y + b.hi.y) * 0.5f, (b.lo.z + b.hi.z) * 0.5f};
}

/// Per-phase times of the last build, in milliseconds.
struct BuildTimings {
    double sort_ms = 0;       ///< centroid bounds, Morton codes, radix sort
    double ranges_ms = 0;     ///< per-entry slab ranges
    double bitmask_ms = 0;    ///< bitmask words (and, on the CPU, the hierarchy)
    double hierarchy_ms = 0;  ///< hierarchy words where built as a step of its own
    double total_ms = 0;      ///< everything, allocation and validation included
};

}  // namespace hbig

#endif  // HBIG_TYPES_H
