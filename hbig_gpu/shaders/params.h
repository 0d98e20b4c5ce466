// hbig_gpu/shaders/params.h - workgroup shapes, push-constant structs and the
// integer-exact Morton scale of the GPU builder, written once for C++ (the
// host code) and GLSL (every shader includes it after hbig/layout.h).
//
// Rules as in hbig/layout.h: plain uint/float fields only (4 bytes each, so
// the C++ and std430 push-constant layouts agree), functions valid in both.
#ifndef HBIG_GPU_PARAMS_H
#define HBIG_GPU_PARAMS_H

#ifdef __cplusplus
#include <hbig/layout.h>
namespace hbig::gpu {
#define HBIG_CONST inline constexpr
#define HBIG_FN inline
#else
#define HBIG_CONST const
#define HBIG_FN
#endif

/// Invocations per workgroup of the one-entry-per-invocation steps
/// (centroid bounds, Morton keys, ranges, hierarchy). Vulkan guarantees 128.
HBIG_CONST uint kLinearGroup = 128u;

/// Entries per invocation of the centroid-bounds reduction.
HBIG_CONST uint kBoundsItems = 16u;

/// Radix sort: 6-bit digits, 5 passes cover the 30-bit Morton code.
HBIG_CONST uint kSortDigitBits = 6u;
HBIG_CONST uint kSortBins = 64u;
HBIG_CONST uint kSortPasses = 5u;
/// Sort block: kSortGroup invocations, each owning kSortItems consecutive
/// keys; the scatter's shared table is kSortBins * kSortGroup uints (8 KiB).
HBIG_CONST uint kSortGroup = 32u;
HBIG_CONST uint kSortItems = 64u;
HBIG_CONST uint kSortBlock = 2048u;  // kSortGroup * kSortItems
/// Invocations of the single-workgroup scan of the block counts.
HBIG_CONST uint kScanGroup = 128u;

/// Sweep bitmask kernel: one invocation per word column of one axis and
/// segment of at most kSweepSegment slabs. Bounding the slabs per invocation
/// keeps large R parallel and every loop far below lavapipe's limit of
/// 65535 iterations per loop (it silently ends longer ones).
HBIG_CONST uint kSweepGroup = 32u;
HBIG_CONST uint kSweepSegment = 1024u;
/// Paper bitmask kernel: 32 slabs x the 4 words of one sector.
HBIG_CONST uint kPaperSlabs = 32u;

/// A slab range packed as lo | hi << 16; lo > hi marks a culled entry.
HBIG_CONST uint kCulledRange = 0x0000ffffu;

/// Words of the centroid-bounds scratch buffer: ordered-uint min[3], max[3],
/// then the decoded C.lo[3] and Morton scale[3] as float bits.
HBIG_CONST uint kScratchWords = 12u;

/// Descriptor bindings, one table for every pipeline (set 0).
HBIG_CONST uint kBindBoxes = 0u;      ///< float[6 n]: lo.xyz, hi.xyz per entry
HBIG_CONST uint kBindKeysIn = 1u;     ///< uint[n]: Morton keys, sort input
HBIG_CONST uint kBindValuesIn = 2u;   ///< uint[n]: entry indices, sort input; `order` after the sort
HBIG_CONST uint kBindKeysOut = 3u;    ///< uint[n]: sort output
HBIG_CONST uint kBindValuesOut = 4u;  ///< uint[n]: sort output
HBIG_CONST uint kBindCounts = 5u;     ///< uint[kSortBins * blocks]: digit counts, then offsets
HBIG_CONST uint kBindScratch = 6u;    ///< uint[kScratchWords]: centroid bounds, Morton scale
HBIG_CONST uint kBindRanges = 7u;     ///< uint[3 n]: packed slab ranges, axis-major
HBIG_CONST uint kBindBitmask = 8u;    ///< uint[slab_count * 4 W]: slabs of one axis of the bitmask
HBIG_CONST uint kBindHierarchy = 9u;  ///< uint[slab_count * 4 ceil(W / 128)]: the same slabs' hierarchy
HBIG_CONST uint kBindingCount = 10u;

/// Every workgroup of a dispatch finds its linear index as
/// gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x (dispatches
/// larger than maxComputeWorkGroupCount[0] are folded into y).

/// Centroid bounds and Morton keys (centroid_bounds.comp, morton.comp).
struct MortonParams {
    uint entries;
    uint groups;
};

/// One radix-sort pass (sort_count.comp, sort_scan.comp, sort_scatter.comp).
struct SortParams {
    uint entries;
    uint shift;   ///< lowest bit of this pass's digit
    uint blocks;  ///< ceil(entries / kSortBlock)
    uint groups;
    uint flags;   ///< kSortFirstPass: values are the identity; kSortLastPass: keys are not kept
};
HBIG_CONST uint kSortFirstPass = 1u;
HBIG_CONST uint kSortLastPass = 2u;

/// Slab ranges (ranges.comp): the grid bounds and inv from the host.
struct RangesParams {
    uint entries;
    uint resolution;
    uint sorted;  ///< 0: order is the identity and is not read
    uint groups;
    float lo_x, lo_y, lo_z;
    float hi_x, hi_y, hi_z;
    float inv_x, inv_y, inv_z;
};

/// Bitmask and hierarchy of slabs [slab_begin, slab_begin + slab_count) of
/// one axis (bitmask_*.comp, hierarchy.comp). The bound kBindBitmask and
/// kBindHierarchy buffers hold exactly those slabs, starting at slab_begin:
/// the host splits an axis into such parts where it would exceed
/// maxStorageBufferRange, one dispatch per part.
struct AxisParams {
    uint entries;
    uint resolution;
    uint axis;
    uint sectors;     ///< W
    uint unit_words;  ///< words of one hierarchy row, 4 * ceil(W / 128)
    uint groups;
    uint slab_begin;
    uint slab_count;
};

/// Maps a float's bits to a uint whose unsigned order is the float order
/// (-0 sorts just below +0): the key of the atomicMin/atomicMax reductions.
HBIG_FN uint ordered_from_float_bits(uint b)
{
    return (b & 0x80000000u) != 0u ? ~b : (b | 0x80000000u);
}
HBIG_FN uint float_bits_from_ordered(uint o)
{
    return (o & 0x80000000u) != 0u ? (o & 0x7fffffffu) : ~o;
}

/// The float bits of 1024.0f / e, correctly rounded to nearest even, for the
/// float whose bits are e_bits, computed with 32-bit integers only (GPUs
/// may divide with 2.5 ULP error). Matches hbig::morton_scale: a result of
/// 0 when e is not positive (zero, negative, NaN) or infinite; +Inf when the
/// quotient overflows.
HBIG_FN uint morton_scale_bits(uint e_bits)
{
    const uint kInfBits = 0x7f800000u;
    if ((e_bits & 0x80000000u) != 0u) return 0u;  // negative or -0
    uint biased = e_bits >> 23u;
    uint m = e_bits & 0x007fffffu;
    if (biased == 255u) return 0u;  // Inf (1024 / Inf = 0) or NaN (not > 0)
    if (biased == 0u && m == 0u) return 0u;
    // e = M * 2^(ex - 23) with M in [2^23, 2^24): normalise denormals.
    int ex = int(biased) - 127;
    if (biased == 0u) {
        ex = -126;
        while ((m & 0x00800000u) == 0u) {
            m <<= 1u;
            ex -= 1;
        }
    } else {
        m |= 0x00800000u;
    }
    // 1024 / e = 2^(10 - ex) / (M / 2^23).
    int rex;  // exponent of the result
    uint q;   // 24-bit significand of the result, leading bit set
    uint guard = 0u, sticky = 0u;
    if (m == 0x00800000u) {
        q = 0x00800000u;
        rex = 10 - ex;
    } else {
        // 2 / (M / 2^23) = 2^24 / M lies in (1, 2): long division, one bit
        // at a time, 23 fraction bits then the guard bit.
        uint rem = 0x01000000u - m;  // 2^24 - M, the remainder after the leading 1
        q = 1u;
        for (uint i = 0u; i < 24u; ++i) {
            rem <<= 1u;
            uint bit = rem >= m ? 1u : 0u;
            if (bit != 0u) rem -= m;
            if (i < 23u)
                q = (q << 1u) | bit;
            else
                guard = bit;
        }
        sticky = rem != 0u ? 1u : 0u;
        rex = 9 - ex;
    }
    // Round to nearest, ties to even.
    if (guard != 0u && (sticky != 0u || (q & 1u) != 0u)) {
        q += 1u;
        if (q == 0x01000000u) {
            q = 0x00800000u;
            rex += 1;
        }
    }
    if (rex > 127) return kInfBits;
    // The smallest quotient, 1024 / FLT_MAX ~ 2^-118, is normal: no denormal results.
    return (uint(rex + 127) << 23u) | (q & 0x007fffffu);
}

#ifdef __cplusplus
}  // namespace hbig::gpu
#endif
#undef HBIG_CONST
#undef HBIG_FN
#endif  // HBIG_GPU_PARAMS_H
