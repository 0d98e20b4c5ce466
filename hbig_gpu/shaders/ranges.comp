#version 450
// ranges.comp - the slab range [s(lo), s(hi)] of every sorted entry on each
// axis (hbig::slab_of of layout.h, with inv from the host), packed as
// lo | hi << 16; entries whose closed box misses the grid bounds get
// kCulledRange (lo > hi) and set no bits.
// Dispatch: ceil(n / kLinearGroup) workgroups of kLinearGroup, one sorted entry each.
// Bindings: kBindBoxes (read), kBindValuesIn (read: order, when sorted),
//   kBindRanges (written: ranges[axis * n + k]).
// Push constants: RangesParams.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kLinearGroup) in;
layout(push_constant) uniform Push { RangesParams p; };
layout(std430, binding = kBindBoxes) readonly buffer Boxes { float boxes[]; };
layout(std430, binding = kBindValuesIn) readonly buffer Order { uint order[]; };
layout(std430, binding = kBindRanges) writeonly buffer Ranges { uint ranges[]; };

void main()
{
    uint k = linear_group() * kLinearGroup + gl_LocalInvocationID.x;
    if (k >= p.entries) return;
    uint e = p.sorted != 0u ? order[k] : k;
    float lo[3] = float[3](boxes[6u * e], boxes[6u * e + 1u], boxes[6u * e + 2u]);
    float hi[3] = float[3](boxes[6u * e + 3u], boxes[6u * e + 4u], boxes[6u * e + 5u]);
    float blo[3] = float[3](p.lo_x, p.lo_y, p.lo_z);
    float bhi[3] = float[3](p.hi_x, p.hi_y, p.hi_z);
    float inv[3] = float[3](p.inv_x, p.inv_y, p.inv_z);
    // Closed-box overlap with the grid bounds, as hbig::Box::overlaps.
    bool culled = false;
    for (uint a = 0u; a < 3u; ++a)
        culled = culled || !(lo[a] <= bhi[a] && hi[a] >= blo[a]);
    for (uint a = 0u; a < 3u; ++a) {
        uint s0 = slab_of(lo[a], blo[a], inv[a], p.resolution);
        uint s1 = slab_of(hi[a], blo[a], inv[a], p.resolution);
        ranges[a * p.entries + k] = culled ? kCulledRange : (s0 | (s1 << 16u));
    }
}
