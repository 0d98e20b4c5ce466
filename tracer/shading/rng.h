// shading/rng.h - a counter-based random number generator: every number is a
// pure function of (seed, pixel, sample, bounce, dimension), so an image does
// not depend on thread count, tile order or lookup strategy (DESIGN.md §7).
#pragma once

#include <cstdint>

namespace hbig {

/// SplitMix64's finaliser: a bijective 64-bit mix.
constexpr std::uint64_t mix64(std::uint64_t x)
{
    x ^= x >> 30;
    x *= 0xBF58476D1CE4E5B9ull;
    x ^= x >> 27;
    x *= 0x94D049BB133111EBull;
    x ^= x >> 31;
    return x;
}

/// The stream of one (seed, pixel, sample, bounce); uniform() walks its dimensions.
class Rng {
public:
    Rng(std::uint64_t seed, std::uint64_t pixel, std::uint32_t sample, std::uint32_t bounce)
        : key_(mix64(mix64(mix64(seed + 0x9E3779B97F4A7C15ull) ^ pixel) ^ ((std::uint64_t(sample) << 32) | bounce)))
    {
    }
    /// A float in [0, 1) with 24 random bits.
    float uniform()
    {
        const std::uint64_t x = mix64(key_ + (++dimension_) * 0xD1B54A32D192ED03ull);
        return float(x >> 40) * 0x1p-24f;
    }

    /// The key of ray index of this stream for alpha decisions
    /// (render/scene_geometry.h); a pure function of the stream and index
    /// that draws nothing, so it changes none of uniform()'s numbers.
    std::uint64_t ray_key(std::uint64_t index) const { return mix64(key_ ^ mix64(index + 0x632BE59BD9B4E019ull)); }

private:
    std::uint64_t key_;
    std::uint64_t dimension_ = 0;
};

}  // namespace hbig
