#version 450
// sort_count.comp - radix-sort pass, step 1: how many keys of each block of
// kSortBlock keys have each digit (bits shift .. shift + 4).
// Dispatch: `blocks` workgroups of kSortGroup, each invocation kSortItems keys.
// Bindings: kBindKeysIn (read), kBindCounts (written: counts[digit * blocks + block]).
// Push constants: SortParams.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kSortGroup) in;
layout(push_constant) uniform Push { SortParams p; };
layout(std430, binding = kBindKeysIn) readonly buffer Keys { uint keys[]; };
layout(std430, binding = kBindCounts) writeonly buffer Counts { uint counts[]; };

shared uint histogram[kSortBins];

void main()
{
    uint block = linear_group();
    uint lid = gl_LocalInvocationID.x;
    if (block >= p.blocks) return;  // uniform across the workgroup
    for (uint d = lid; d < kSortBins; d += kSortGroup) histogram[d] = 0u;
    barrier();
    uint first = block * kSortBlock + lid * kSortItems;
    for (uint j = 0u; j < kSortItems; ++j) {
        uint i = first + j;
        if (i < p.entries) atomicAdd(histogram[(keys[i] >> p.shift) & (kSortBins - 1u)], 1u);
    }
    barrier();
    for (uint d = lid; d < kSortBins; d += kSortGroup) counts[d * p.blocks + block] = histogram[d];
}
