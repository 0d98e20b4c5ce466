#include "render/sequence.h"

#include <hbig/error.h>

#include <charconv>
#include <set>
#include <string_view>

namespace hbig {
namespace {

/// s as a frame number, or -1.
int number(std::string_view s)
{
    int v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size() || v < 0 || v > kMaxFrameNumber) return -1;
    return v;
}

}  // namespace

std::vector<int> parse_frames(const std::string& spec)
{
    std::vector<int> out;
    std::set<int> seen;
    const auto bad = [&](std::string_view item, const std::string& why) {
        throw Error("--frames '" + spec + "': '" + std::string(item) + "' " + why +
                    " (expected N, A-B or A-BxS, comma-separated, frames 0.." + std::to_string(kMaxFrameNumber) + ")");
    };
    std::size_t start = 0;
    if (spec.empty()) bad(spec, "is empty");
    while (start <= spec.size()) {
        const std::size_t comma = spec.find(',', start);
        const std::string_view item = std::string_view(spec).substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        int first = -1, last = -1, step = 1;
        const std::size_t dash = item.find('-');
        if (dash == std::string_view::npos) {
            first = last = number(item);
            if (first < 0) bad(item, "is not a frame number");
        } else {
            const std::size_t x = item.find('x', dash);
            first = number(item.substr(0, dash));
            last = number(item.substr(dash + 1, x == std::string_view::npos ? std::string_view::npos : x - dash - 1));
            if (x != std::string_view::npos) {
                step = number(item.substr(x + 1));
                if (step < 1) bad(item, "has a step that is not a positive integer");
            }
            if (first < 0 || last < 0) bad(item, "is not a range of frame numbers");
            if (first > last) bad(item, "runs backwards");
        }
        for (long long f = first; f <= last; f += step) {
            if (!seen.insert(int(f)).second) bad(item, "repeats frame " + std::to_string(f));
            out.push_back(int(f));
            if (out.size() > kMaxSequenceFrames) bad(item, "makes more than " + std::to_string(kMaxSequenceFrames) + " frames");
        }
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

bool has_frame_field(const std::string& pattern) { return pattern.find('#') != std::string::npos; }

std::string frame_path(const std::string& pattern, int frame)
{
    const std::size_t first = pattern.find('#');
    if (first == std::string::npos) return pattern;
    std::size_t end = first;
    while (end < pattern.size() && pattern[end] == '#') ++end;
    if (pattern.find('#', end) != std::string::npos)
        throw Error("-o " + pattern + ": one run of # for the frame number, not two");
    std::string digits = std::to_string(frame);
    if (digits.size() < end - first) digits.insert(0, end - first - digits.size(), '0');
    return pattern.substr(0, first) + digits + pattern.substr(end);
}

std::uint64_t frame_seed(std::uint64_t seed, int frame)
{
    std::uint64_t z = seed + (std::uint64_t(frame) + 1) * 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

}  // namespace hbig
