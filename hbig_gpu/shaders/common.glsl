// common.glsl - included first by every shader of the GPU builder: the shared
// layout formulas (hbig/layout.h), the push-constant structs and bindings
// (params.h), and the linear workgroup index of folded dispatches.
#include "hbig/layout.h"
#include "params.h"

/// The linear index of this workgroup (dispatches wider than
/// maxComputeWorkGroupCount[0] are folded into y by the host).
uint linear_group() { return gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x; }

/// Bit k % 32 of a word.
uint bit_of(uint k) { return 1u << (k % kWordBits); }
