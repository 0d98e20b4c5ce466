// hbig/layout.h - the HBIG layout and formulas of DESIGN.md §3, written once
// for C++ and GLSL. hbig_cpu, hbig_gpu and every shader include this file, so
// the CPU mirror and the GPU builder cannot drift apart.
//
// Rules for this file: plain scalars only (uint, int, float), functions that
// are valid C++ and valid GLSL alike, no fused multiply-add (C++ is compiled
// with -ffp-contract=off, GLSL marks the arithmetic `precise`).
#ifndef HBIG_LAYOUT_H
#define HBIG_LAYOUT_H

#ifdef __cplusplus
#include <cstdint>
namespace hbig {
using uint = std::uint32_t;
#define HBIG_CONST inline constexpr
#define HBIG_FN inline
#define HBIG_PRECISE
#else
#define HBIG_CONST const
#define HBIG_FN
#define HBIG_PRECISE precise
#endif

/// Bits in one bitmask word.
HBIG_CONST uint kWordBits = 32u;
/// Words in one sector (and in one hierarchy unit).
HBIG_CONST uint kWordsPerSector = 4u;
/// Entries in one sector: one hierarchy bit stands for this many entries.
HBIG_CONST uint kSectorEntries = 128u;
/// Sectors summarised by one hierarchy unit of four words.
HBIG_CONST uint kUnitSectors = 128u;
/// Number of axes.
HBIG_CONST uint kAxes = 3u;
/// Sorting and the hierarchy are on by default from this many entries.
HBIG_CONST uint kAutoThreshold = 1024u;
/// Largest resolution (slabs per axis); slab indices fit 16 bits.
HBIG_CONST uint kMaxResolution = 65536u;
/// Default resolution.
HBIG_CONST uint kDefaultResolution = 512u;
/// Morton quantisation: 10 bits per axis, 30-bit codes.
HBIG_CONST uint kMortonBits = 10u;
HBIG_CONST uint kMortonMaxCell = 1023u;
HBIG_CONST float kMortonCells = 1024.0f;

/// W: sectors per slab for n entries, ceil(n / 128).
HBIG_FN uint sectors_for(uint n) { return (n + (kSectorEntries - 1u)) / kSectorEntries; }
/// Hierarchy units per slab for W sectors, ceil(W / 128).
HBIG_FN uint units_for(uint sectors) { return (sectors + (kUnitSectors - 1u)) / kUnitSectors; }

/// Clamps t to [0, hi]; NaN becomes 0 because both comparisons are false.
HBIG_FN float clamp_to_cells(float t, float hi)
{
    t = t > 0.0f ? t : 0.0f;
    return t < hi ? t : hi;
}

/// The slab of coordinate x on an axis whose bounds start at lo, with
/// inv = float(R) / (hi - lo) computed once in float32 (DESIGN.md §3):
/// int(clamp(floor((x - lo) * inv), 0, R - 1)), clamped while still a float.
/// Computed as the truncation of the clamped value, which equals it for every
/// float (NaN and infinities included): clamping commutes with floor at the
/// integer limits, and truncating a non-negative value is its floor. This
/// needs no floor instruction (x86-64 has none before SSE4.1).
HBIG_FN uint slab_of(float x, float lo, float inv, uint resolution)
{
    HBIG_PRECISE float d = x - lo;
    HBIG_PRECISE float t = d * inv;
    return uint(clamp_to_cells(t, float(resolution - 1u)));
}

/// One Morton coordinate: min(1023, floor((c - lo) * scale)) with
/// scale = 1024 / (C.hi - C.lo), or 0 on a degenerate axis; truncation of
/// the clamped value as in slab_of.
HBIG_FN uint morton_cell(float c, float lo, float scale)
{
    HBIG_PRECISE float d = c - lo;
    HBIG_PRECISE float t = d * scale;
    return uint(clamp_to_cells(t, float(kMortonMaxCell)));
}

/// Spreads the low 10 bits of v so that bit i lands on bit 3i.
HBIG_FN uint morton_spread(uint v)
{
    v &= 0x3ffu;
    v = (v | (v << 16u)) & 0x030000ffu;
    v = (v | (v << 8u)) & 0x0300f00fu;
    v = (v | (v << 4u)) & 0x030c30c3u;
    v = (v | (v << 2u)) & 0x09249249u;
    return v;
}

/// The 30-bit Morton code, x in the lowest bit of each triple.
HBIG_FN uint morton_code(uint qx, uint qy, uint qz)
{
    return morton_spread(qx) | (morton_spread(qy) << 1u) | (morton_spread(qz) << 2u);
}

#ifdef __cplusplus
}  // namespace hbig
#endif
#undef HBIG_CONST
#undef HBIG_FN
#undef HBIG_PRECISE
#endif  // HBIG_LAYOUT_H
