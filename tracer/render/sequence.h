// render/sequence.h - frame sequences (README "Animation"): the frame lists
// render managers write (`12`, `1-240`, `1-240x2`, comma lists), output
// names with a `#` run for the zero-padded frame number (Blender's
// convention), the time a frame shows (frame / fps) and its seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hbig {

/// The most frames one sequence holds, and the largest frame number.
inline constexpr std::size_t kMaxSequenceFrames = 1000000;
inline constexpr int kMaxFrameNumber = 99999999;

/// The frames of spec, in its order: comma-separated items, each `N`,
/// `A-B` (A <= B, both included) or `A-BxS` (every S-th from A up to B).
/// Frames are 0..kMaxFrameNumber, none twice. Throws Error naming the item.
std::vector<int> parse_frames(const std::string& spec);

/// pattern with its one run of `#` replaced by frame, zero-padded to the
/// run's length (longer numbers are written whole). A pattern without `#`
/// is returned as it is. Throws Error for two runs.
std::string frame_path(const std::string& pattern, int frame);

/// True when pattern has a `#` run (one file per frame).
bool has_frame_field(const std::string& pattern);

/// The seed of frame f of a sequence rendered with seed: a hash of both
/// (splitmix64 of seed + (f + 1) x 0x9E3779B97F4A7C15), so frames'
/// noise is independent and a frame rendered alone equals itself in its
/// sequence.
std::uint64_t frame_seed(std::uint64_t seed, int frame);

}  // namespace hbig
