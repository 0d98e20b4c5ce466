#version 450
// bitmask_paper.comp - the paper's bitmask kernel, kept as a variant: a
// workgroup of 32 slabs x the 4 words of one sector stages the sector's 128
// ranges of one axis in shared memory; each invocation tests the 32 ranges
// of its word against its slab.
// Dispatch: ceil(slab_count / 32) * W workgroups of 32 x 4, one part of one
//   axis; workgroup g covers slabs slab_begin + 32 (g % ceil(slab_count / 32))
//   .. + 31 of sector g / ceil(slab_count / 32).
// Bindings: kBindRanges (read), kBindBitmask (written).
// Push constants: AxisParams.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kPaperSlabs, local_size_y = kWordsPerSector) in;
layout(push_constant) uniform Push { AxisParams p; };
layout(std430, binding = kBindRanges) readonly buffer Ranges { uint ranges[]; };
layout(std430, binding = kBindBitmask) writeonly buffer Bitmask { uint bitmask[]; };

shared uint staged[kSectorEntries];

void main()
{
    uint group = linear_group();
    if (group >= p.groups) return;  // uniform across the workgroup
    uint slab_blocks = (p.slab_count + kPaperSlabs - 1u) / kPaperSlabs;
    uint sector = group / slab_blocks;
    uint row = (group % slab_blocks) * kPaperSlabs + gl_LocalInvocationID.x;  // within the part
    uint slab = p.slab_begin + row;
    uint word = gl_LocalInvocationID.y;
    uint lid = gl_LocalInvocationID.y * kPaperSlabs + gl_LocalInvocationID.x;
    uint k = sector * kSectorEntries + lid;
    staged[lid] = k < p.entries ? ranges[p.axis * p.entries + k] : kCulledRange;
    barrier();
    if (row >= p.slab_count) return;
    uint bits = 0u;
    for (uint i = 0u; i < kWordBits; ++i) {
        uint r = staged[word * kWordBits + i];
        if ((r & 0xffffu) <= slab && slab <= (r >> 16u)) bits |= 1u << i;
    }
    bitmask[row * p.sectors * kWordsPerSector + sector * kWordsPerSector + word] = bits;
}
