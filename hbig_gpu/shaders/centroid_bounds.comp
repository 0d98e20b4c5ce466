#version 450
// centroid_bounds.comp - the box C of all entry centroids (lo + hi) * 0.5,
// reduced with atomicMin/atomicMax on order-preserving uint keys (exact: min
// and max need no rounding).
// Dispatch: ceil(n / (kLinearGroup * kBoundsItems)) workgroups of
//   kLinearGroup; each invocation reduces kBoundsItems entries in registers
//   first, so the (serialising) atomics run once per invocation.
// Bindings: kBindBoxes (read), kBindScratch (words 0..5: min.xyz, max.xyz as
//   ordered keys; the host fills them with 0xffffffff and 0 first).
// Push constants: MortonParams.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kLinearGroup) in;
layout(push_constant) uniform Push { MortonParams p; };
layout(std430, binding = kBindBoxes) readonly buffer Boxes { float boxes[]; };
layout(std430, binding = kBindScratch) buffer Scratch { uint scratch[]; };

shared uint group_min[3];
shared uint group_max[3];

void main()
{
    uint group = linear_group();
    uint lid = gl_LocalInvocationID.x;
    if (group >= p.groups) return;  // uniform across the workgroup
    if (lid < 3u) {
        group_min[lid] = 0xffffffffu;
        group_max[lid] = 0u;
    }
    barrier();
    uint lo_key[3] = uint[3](0xffffffffu, 0xffffffffu, 0xffffffffu);
    uint hi_key[3] = uint[3](0u, 0u, 0u);
    uint first = (group * kLinearGroup + lid) * kBoundsItems;
    for (uint j = 0u; j < kBoundsItems; ++j) {
        uint i = first + j;
        if (i >= p.entries) break;
        for (uint a = 0u; a < 3u; ++a) {
            precise float c = (boxes[6u * i + a] + boxes[6u * i + 3u + a]) * 0.5f;
            uint key = ordered_from_float_bits(floatBitsToUint(c));
            lo_key[a] = min(lo_key[a], key);
            hi_key[a] = max(hi_key[a], key);
        }
    }
    for (uint a = 0u; a < 3u; ++a) {
        atomicMin(group_min[a], lo_key[a]);
        atomicMax(group_max[a], hi_key[a]);
    }
    barrier();
    if (lid < 3u) {
        atomicMin(scratch[lid], group_min[lid]);
        atomicMax(scratch[3u + lid], group_max[lid]);
    }
}
