// The GPU builder's integer-exact Morton scale (params.h) against the CPU
// mirror's float division 1024.0f / e, and the order-preserving float keys of
// the centroid-bounds reduction. Integer arithmetic is exact on every
// device, so agreement here proves the GPU's scale bit-identical.
#include <params.h>

#include <hbig/grid.h>

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace {

std::uint32_t cpu_scale_bits(std::uint32_t e_bits)
{
    const float e = std::bit_cast<float>(e_bits);
    const float s = e > 0.0f ? hbig::kMortonCells / e : 0.0f;
    return std::bit_cast<std::uint32_t>(s);
}

TEST(GpuMortonScale, MatchesCpuDivisionOnSpecialValues)
{
    const float inf = std::numeric_limits<float>::infinity();
    const float values[] = {0.0f, -0.0f, 1.0f, 2.0f, 3.0f, 1024.0f, 1e-6f, 1e6f, 1e-30f, 1e30f,
                            std::numeric_limits<float>::min(), std::numeric_limits<float>::denorm_min(),
                            std::numeric_limits<float>::max(), inf, -inf, -1.0f,
                            std::numeric_limits<float>::quiet_NaN(), 0x1p-118f, 0x1p-117f, 0x1.fffffep-119f,
                            0x1.000002p-118f, 0x1.fffffep+127f, 0x1.8p-120f};
    for (float v : values) {
        const std::uint32_t b = std::bit_cast<std::uint32_t>(v);
        EXPECT_EQ(hbig::gpu::morton_scale_bits(b), cpu_scale_bits(b)) << "e = " << v << " (bits 0x" << std::hex << b << ")";
    }
}

TEST(GpuMortonScale, MatchesCpuDivisionOverEveryExponent)
{
    // Every 61st bit pattern of the non-negative floats (35 million values,
    // every exponent and denormals), then the sign bit set.
    std::uint64_t mismatches = 0;
    std::uint32_t first = 0;
    for (std::uint64_t b = 0; b <= 0x7fffffffu; b += 61) {
        const auto bits = std::uint32_t(b);
        if (hbig::gpu::morton_scale_bits(bits) != cpu_scale_bits(bits) && mismatches++ == 0) first = bits;
        const std::uint32_t neg = bits | 0x80000000u;
        if (hbig::gpu::morton_scale_bits(neg) != cpu_scale_bits(neg) && mismatches++ == 0) first = neg;
    }
    EXPECT_EQ(mismatches, 0u) << "first mismatch at bits 0x" << std::hex << first;
}

TEST(GpuMortonScale, MatchesCpuDivisionOnEveryMantissaOfOneExponent)
{
    // All 2^23 significands at exponents 0 and -20 (rounding ties and carries).
    for (std::uint32_t exponent : {127u, 107u}) {
        std::uint32_t mismatches = 0, first = 0;
        for (std::uint32_t m = 0; m < (1u << 23); ++m) {
            const std::uint32_t bits = (exponent << 23) | m;
            if (hbig::gpu::morton_scale_bits(bits) != cpu_scale_bits(bits) && mismatches++ == 0) first = bits;
        }
        EXPECT_EQ(mismatches, 0u) << "first mismatch at bits 0x" << std::hex << first;
    }
}

TEST(GpuOrderedFloat, KeysPreserveOrderAndRoundTrip)
{
    const float values[] = {-std::numeric_limits<float>::infinity(), -1e30f, -1.0f, -1e-40f, -0.0f, 0.0f,
                            1e-40f, 1.0f, 1e30f, std::numeric_limits<float>::infinity()};
    for (std::size_t i = 0; i < std::size(values); ++i) {
        const std::uint32_t b = std::bit_cast<std::uint32_t>(values[i]);
        EXPECT_EQ(hbig::gpu::float_bits_from_ordered(hbig::gpu::ordered_from_float_bits(b)), b);
        if (i > 0) {
            EXPECT_LT(hbig::gpu::ordered_from_float_bits(std::bit_cast<std::uint32_t>(values[i - 1])),
                      hbig::gpu::ordered_from_float_bits(b));
        }
    }
}

}  // namespace
