// scenegen/room.h - light-like boxes for `hbig bench` and the test suites:
// cubes with centres uniform in a 30 x 13 x 14 m room (the atrium's size),
// and points uniform in it. One generator, so that every study and every
// suite means the same by "room boxes". A library of its own (hbig_room,
// linking only hbig::cpu), so the HBIG's own suites need nothing else.
#pragma once

#include <hbig/types.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace hbig {

/// The room, 30 x 13 x 14 m, its lower corner at the origin.
inline constexpr Box kRoom{{0, 0, 0}, {30, 13, 14}};

/// Where the room stands and how large its cubes are.
struct RoomLayout {
    /// Mean number of cubes containing a point of the room; with n and the
    /// room's volume it sets the cubes' mean side.
    double per_point = 20.0;
    /// Each cube's side is the mean side times a factor uniform in
    /// [1 - jitter, 1 + jitter]; 0 gives cubes of one size.
    float jitter = 0.5f;
    /// The room is moved to start at `offset` on every axis and scaled by
    /// `scale`: [offset, offset + (30, 13, 14) * scale].
    float offset = 0.0f;
    float scale = 1.0f;
};

/// The room these options describe.
Box room(const RoomLayout& options = {});

/// n cubes with centres uniform in the room; the same for the same seed.
std::vector<Box> room_boxes(std::uint32_t n, std::uint64_t seed, const RoomLayout& options = {});

/// m points uniform in kRoom; the same for the same seed.
std::vector<Vec3> room_points(std::size_t m, std::uint64_t seed);

}  // namespace hbig
