#version 450
// hierarchy.comp - hierarchy word g of a slab: bit i set iff sector
// 32 g + i of that slab has any bit set (sectors past W give 0 bits).
// Dispatch: ceil(slab_count * unit_words / kLinearGroup) workgroups of
//   kLinearGroup, one (slab, hierarchy word) each, one part of one axis (the
//   bound buffers hold that part's slabs).
// Bindings: kBindBitmask (read), kBindHierarchy (written).
// Push constants: AxisParams.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kLinearGroup) in;
layout(push_constant) uniform Push { AxisParams p; };
layout(std430, binding = kBindBitmask) readonly buffer Bitmask { uint bitmask[]; };
layout(std430, binding = kBindHierarchy) writeonly buffer Hierarchy { uint hierarchy[]; };

void main()
{
    uint i = linear_group() * kLinearGroup + gl_LocalInvocationID.x;
    if (i >= p.slab_count * p.unit_words) return;
    uint slab = i / p.unit_words, g = i % p.unit_words;  // slab within the part
    uint row = slab * p.sectors * kWordsPerSector;
    uint bits = 0u;
    for (uint j = 0u; j < kWordBits; ++j) {
        uint sector = g * kWordBits + j;
        if (sector >= p.sectors) break;
        uint w = row + sector * kWordsPerSector;
        if ((bitmask[w] | bitmask[w + 1u] | bitmask[w + 2u] | bitmask[w + 3u]) != 0u) bits |= 1u << j;
    }
    hierarchy[i] = bits;
}
