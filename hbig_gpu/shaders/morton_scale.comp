#version 450
// morton_scale.comp - decodes the centroid bounds C and computes the Morton
// scale 1024 / (C.hi - C.lo) per axis with the integer-exact division of
// params.h (bit-identical to hbig::morton_scale on the CPU).
// Dispatch: one workgroup of one invocation.
// Bindings: kBindScratch (reads words 0..5, writes C.lo.xyz to 6..8 and the
//   scale.xyz to 9..11, as float bits).
// Push constants: none.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = 1) in;
layout(std430, binding = kBindScratch) buffer Scratch { uint scratch[]; };

void main()
{
    for (uint a = 0u; a < 3u; ++a) {
        float lo = uintBitsToFloat(float_bits_from_ordered(scratch[a]));
        float hi = uintBitsToFloat(float_bits_from_ordered(scratch[3u + a]));
        precise float e = hi - lo;
        scratch[6u + a] = floatBitsToUint(lo);
        scratch[9u + a] = morton_scale_bits(floatBitsToUint(e));
    }
}
