#version 450
// bitmask_sweep.comp - the default bitmask kernel. Each invocation owns one
// word column (32 sorted entries) of one axis in one segment of at most
// kSweepSegment slabs and sweeps it in chunks: every entry toggles its bit
// at its first slab and again one past its last, so the running XOR of the
// toggles (started from the entries already open at the segment's first
// slab) is the word of each slab. Each word is written once, with ~2 entry
// tests per chunk instead of 32 per word; the toggles live in this
// invocation's own column of shared memory, so no barriers are needed.
// Dispatch: ceil(4 W / kSweepGroup) * ceil(slab_count / kSweepSegment)
//   workgroups of kSweepGroup, one part of one axis; workgroup g sweeps word
//   columns kSweepGroup (g % ceil(4 W / kSweepGroup)) .. + 31 of segment
//   g / ceil(4 W / kSweepGroup), counted from slab_begin.
// With a hierarchy the sweep sets its bits too: an invocation whose word is
// non-zero ORs its sector's bit into the slab's hierarchy word (the host
// zero-fills the hierarchy first), so no separate pass re-reads the bitmask.
// Bindings: kBindRanges (read), kBindBitmask (written: the part's
//   slab_count x 4 W words), kBindHierarchy (atomicOr, when unit_words > 0).
// Push constants: AxisParams. Specialisation constant 0: slabs per chunk.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kSweepGroup) in;
layout(constant_id = 0) const uint kChunkSlabs = 64u;
layout(push_constant) uniform Push { AxisParams p; };
layout(std430, binding = kBindRanges) readonly buffer Ranges { uint ranges[]; };
layout(std430, binding = kBindBitmask) writeonly buffer Bitmask { uint bitmask[]; };
layout(std430, binding = kBindHierarchy) buffer Hierarchy { uint hierarchy[]; };

shared uint toggles[kChunkSlabs * kSweepGroup];

/// XORs the toggles of this invocation's entries that fall in slabs
/// [c0, c1) into its column of shared memory.
void toggle_chunk(uint base, uint count, uint s_begin, uint c0, uint c1, uint lid)
{
    for (uint i = 0u; i < count; ++i) {
        uint r = ranges[base + i];
        uint lo = r & 0xffffu, end = (r >> 16u) + 1u;
        if (lo >= end) continue;  // culled
        if (lo >= c0 && lo < c1) toggles[(lo - c0) * kSweepGroup + lid] ^= 1u << i;
        // An entry ending just before the segment is not in `current`: no toggle.
        if (end > s_begin && end >= c0 && end < c1) toggles[(end - c0) * kSweepGroup + lid] ^= 1u << i;
    }
}

void main()
{
    uint lid = gl_LocalInvocationID.x;
    uint group = linear_group();
    if (group >= p.groups) return;  // no barriers below
    uint row_words = p.sectors * kWordsPerSector;
    uint column_groups = (row_words + kSweepGroup - 1u) / kSweepGroup;
    uint word = (group % column_groups) * kSweepGroup + lid;
    if (word >= row_words) return;
    uint s_begin = p.slab_begin + (group / column_groups) * kSweepSegment;
    uint s_end = min(p.slab_begin + p.slab_count, s_begin + kSweepSegment);
    for (uint s = 0u; s < kChunkSlabs; ++s) toggles[s * kSweepGroup + lid] = 0u;
    uint first = word * kWordBits;
    uint count = min(kWordBits, p.entries > first ? p.entries - first : 0u);
    uint base = p.axis * p.entries + first;
    // Hierarchy word `word / 128` of a slab holds bit (word / 4) % 32 for this sector.
    bool hierarchy_on = p.unit_words != 0u;
    uint unit = word / kSectorEntries, unit_bit = 1u << ((word / kWordsPerSector) % kWordBits);
    // Entries open at the segment's first slab (culled ones have lo > hi).
    uint current = 0u;
    for (uint i = 0u; i < count; ++i) {
        uint r = ranges[base + i];
        if ((r & 0xffffu) < s_begin && s_begin <= (r >> 16u)) current |= 1u << i;
    }
    for (uint c0 = s_begin; c0 < s_end; c0 += kChunkSlabs) {
        uint c1 = min(s_end, c0 + kChunkSlabs);
        toggle_chunk(base, count, s_begin, c0, c1, lid);
        for (uint s = c0; s < c1; ++s) {
            uint t = (s - c0) * kSweepGroup + lid;
            current ^= toggles[t];
            toggles[t] = 0u;  // cleared for the next chunk
            uint row = s - p.slab_begin;  // within the bound part
            bitmask[row * row_words + word] = current;
            if (hierarchy_on && current != 0u) atomicOr(hierarchy[row * p.unit_words + unit], unit_bit);
        }
    }
}
