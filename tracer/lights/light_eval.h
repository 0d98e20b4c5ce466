// lights/light_eval.h - a punctual light's unshadowed contribution at a
// shading point (DESIGN.md §6's attenuation, the spot falloff, the BSDF and
// the cosine), one light at a time or four at a time in SSE2 lanes.
#pragma once

#include "lights/light_set.h"
#include "shading/bsdf.h"
#include "shading/surface_hit.h"

#include <glm/glm.hpp>

#include <span>

namespace hbig {

/// The sum of a colour's channels: what the samplers compare colours by
/// (a contribution is zero exactly when this is not positive).
inline float channel_sum(glm::vec3 c) { return c.r + c.g + c.b; }

/// A punctual light's unshadowed contribution at a hit (normals facing
/// wo): its intensity times the range window (none for an infinite
/// radius), the spot falloff, the BSDF and the cosine; zero behind the
/// surface.
glm::vec3 unshadowed(const ShadingLight& l, const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf);
/// unshadowed for every light, into out: four lights at a time in SSE2
/// lanes where the build targets SSE2 (every x86-64 build; elsewhere one
/// by one), each lane bit-identical to unshadowed (the same operations in
/// the same order; the early returns as masks).
void unshadowed_batch(std::span<const ShadingLight* const> lights, const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf,
                      glm::vec3* out);

}  // namespace hbig
