#version 450
// bitmask_sweep.comp - the default bitmask kernel. Each invocation owns one
// word column (32 sorted entries) of one axis in one segment of at most
// kSweepSegment slabs and sweeps it in chunks: every entry toggles its bit
// at its first slab and again one past its last, so the running XOR of the
// toggles (started from the entries already open at the segment's first
// slab) is the word of each slab. Each word is written once, with ~2 entry
// tests per chunk instead of 32 per word; the toggles live in this
// invocation's own column of shared memory, so no barriers are needed.
// Dispatch: ceil(4 W / kSweepGroup) * ceil(R / kSweepSegment) workgroups of
//   kSweepGroup, one axis; workgroup g sweeps word columns
//   kSweepGroup (g % ceil(4 W / kSweepGroup)) .. + 31 of segment
//   g / ceil(4 W / kSweepGroup).
// Bindings: kBindRanges (read), kBindBitmask (written: the axis's R x 4 W words).
// Push constants: AxisParams. Specialisation constant 0: slabs per chunk.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kSweepGroup) in;
layout(constant_id = 0) const uint kChunkSlabs = 64u;
layout(push_constant) uniform Push { AxisParams p; };
layout(std430, binding = kBindRanges) readonly buffer Ranges { uint ranges[]; };
layout(std430, binding = kBindBitmask) writeonly buffer Bitmask { uint bitmask[]; };

shared uint toggles[kChunkSlabs * kSweepGroup];

void main()
{
    uint lid = gl_LocalInvocationID.x;
    uint group = linear_group();
    if (group >= p.groups) return;  // no barriers below
    uint row_words = p.sectors * kWordsPerSector;
    uint column_groups = (row_words + kSweepGroup - 1u) / kSweepGroup;
    uint word = (group % column_groups) * kSweepGroup + lid;
    if (word >= row_words) return;
    uint s_begin = (group / column_groups) * kSweepSegment;
    uint s_end = min(p.resolution, s_begin + kSweepSegment);
    for (uint s = 0u; s < kChunkSlabs; ++s) toggles[s * kSweepGroup + lid] = 0u;
    uint first = word * kWordBits;
    uint count = min(kWordBits, p.entries > first ? p.entries - first : 0u);
    uint base = p.axis * p.entries + first;
    // Entries open at the segment's first slab (culled ones have lo > hi).
    uint current = 0u;
    for (uint i = 0u; i < count; ++i) {
        uint r = ranges[base + i];
        if ((r & 0xffffu) < s_begin && s_begin <= (r >> 16u)) current |= 1u << i;
    }
    for (uint c0 = s_begin; c0 < s_end; c0 += kChunkSlabs) {
        uint c1 = min(s_end, c0 + kChunkSlabs);
        for (uint i = 0u; i < count; ++i) {
            uint r = ranges[base + i];
            uint lo = r & 0xffffu, end = (r >> 16u) + 1u;
            if (lo >= end) continue;  // culled
            if (lo >= c0 && lo < c1) toggles[(lo - c0) * kSweepGroup + lid] ^= 1u << i;
            // An entry ending just before the segment is not in `current`: skip its toggle.
            if (end > s_begin && end >= c0 && end < c1) toggles[(end - c0) * kSweepGroup + lid] ^= 1u << i;
        }
        for (uint s = c0; s < c1; ++s) {
            uint t = (s - c0) * kSweepGroup + lid;
            current ^= toggles[t];
            toggles[t] = 0u;
            bitmask[s * row_words + word] = current;
        }
    }
}
