#version 450
// morton.comp - the 30-bit Morton code of each entry's centroid, quantised
// in C (hbig::morton_cell / morton_code of layout.h). The values the sort
// carries start as the identity, which its first pass makes up itself.
// Dispatch: ceil(n / kLinearGroup) workgroups of kLinearGroup, one entry each.
// Bindings: kBindBoxes (read), kBindScratch (read: C.lo, scale),
//   kBindKeysIn (written).
// Push constants: MortonParams.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kLinearGroup) in;
layout(push_constant) uniform Push { MortonParams p; };
layout(std430, binding = kBindBoxes) readonly buffer Boxes { float boxes[]; };
layout(std430, binding = kBindScratch) readonly buffer Scratch { uint scratch[]; };
layout(std430, binding = kBindKeysIn) writeonly buffer Keys { uint keys[]; };

void main()
{
    uint i = linear_group() * kLinearGroup + gl_LocalInvocationID.x;
    if (i >= p.entries) return;
    uint q[3];
    for (uint a = 0u; a < 3u; ++a) {
        precise float c = (boxes[6u * i + a] + boxes[6u * i + 3u + a]) * 0.5f;
        q[a] = morton_cell(c, uintBitsToFloat(scratch[6u + a]), uintBitsToFloat(scratch[9u + a]));
    }
    keys[i] = morton_code(q[0], q[1], q[2]);
}
