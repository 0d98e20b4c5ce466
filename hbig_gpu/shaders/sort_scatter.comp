#version 450
// sort_scatter.comp - radix-sort pass, step 3: stable scatter. Keys of one
// digit keep their order: by block (offsets from sort_scan), then by
// invocation within the block (a scan of per-invocation counts in shared
// memory), then by position within the invocation's kSortItems.
// Dispatch: `blocks` workgroups of kSortGroup, each invocation kSortItems keys.
// Bindings: kBindKeysIn, kBindValuesIn (read; not the values on the first
//   pass, which are the identity), kBindCounts (read: offsets), kBindKeysOut
//   (written except on the last pass), kBindValuesOut (written).
// Push constants: SortParams.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kSortGroup) in;
layout(push_constant) uniform Push { SortParams p; };
layout(std430, binding = kBindKeysIn) readonly buffer KeysIn { uint keys_in[]; };
layout(std430, binding = kBindValuesIn) readonly buffer ValuesIn { uint values_in[]; };
layout(std430, binding = kBindKeysOut) writeonly buffer KeysOut { uint keys_out[]; };
layout(std430, binding = kBindValuesOut) writeonly buffer ValuesOut { uint values_out[]; };
layout(std430, binding = kBindCounts) readonly buffer Counts { uint counts[]; };

// position[digit * kSortGroup + invocation]: count, then next output position.
shared uint position[kSortBins * kSortGroup];

void main()
{
    uint block = linear_group();
    uint lid = gl_LocalInvocationID.x;
    if (block >= p.blocks) return;  // uniform across the workgroup
    for (uint d = 0u; d < kSortBins; ++d) position[d * kSortGroup + lid] = 0u;
    uint first = block * kSortBlock + lid * kSortItems;
    for (uint j = 0u; j < kSortItems; ++j) {
        uint i = first + j;
        if (i < p.entries) position[((keys_in[i] >> p.shift) & (kSortBins - 1u)) * kSortGroup + lid] += 1u;
    }
    barrier();
    // One invocation per digit turns its row of counts into output positions.
    for (uint d = lid; d < kSortBins; d += kSortGroup) {
        uint acc = counts[d * p.blocks + block];
        for (uint t = 0u; t < kSortGroup; ++t) {
            uint v = position[d * kSortGroup + t];
            position[d * kSortGroup + t] = acc;
            acc += v;
        }
    }
    barrier();
    for (uint j = 0u; j < kSortItems; ++j) {
        uint i = first + j;
        if (i < p.entries) {
            uint key = keys_in[i];
            uint slot = ((key >> p.shift) & (kSortBins - 1u)) * kSortGroup + lid;
            uint dst = position[slot];
            position[slot] = dst + 1u;
            if ((p.flags & kSortLastPass) == 0u) keys_out[dst] = key;
            values_out[dst] = (p.flags & kSortFirstPass) != 0u ? i : values_in[i];
        }
    }
}
