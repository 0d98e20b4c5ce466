#version 450
// sort_scan.comp - radix-sort pass, step 2: exclusive prefix sum of the
// digit-major block counts in place, giving each (digit, block) the first
// output position of its keys.
// Dispatch: one workgroup of kScanGroup; each invocation scans a contiguous
//   run of the kSortBins * blocks counts.
// Bindings: kBindCounts (read and written).
// Push constants: SortParams.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
layout(local_size_x = kScanGroup) in;
layout(push_constant) uniform Push { SortParams p; };
layout(std430, binding = kBindCounts) buffer Counts { uint counts[]; };

shared uint run_total[kScanGroup];

void main()
{
    uint lid = gl_LocalInvocationID.x;
    uint total = kSortBins * p.blocks;
    uint per = (total + kScanGroup - 1u) / kScanGroup;
    uint first = min(total, lid * per), last = min(total, first + per);
    uint sum = 0u;
    for (uint i = first; i < last; ++i) sum += counts[i];
    run_total[lid] = sum;
    barrier();
    if (lid == 0u) {
        uint acc = 0u;
        for (uint t = 0u; t < kScanGroup; ++t) {
            uint v = run_total[t];
            run_total[t] = acc;
            acc += v;
        }
    }
    barrier();
    uint acc = run_total[lid];
    for (uint i = first; i < last; ++i) {
        uint v = counts[i];
        counts[i] = acc;
        acc += v;
    }
}
