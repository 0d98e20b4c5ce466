// lights/light.h - the cutoff radius and the box (the lookup entry) of a
// punctual light (DESIGN.md §6), and the glTF attenuation.
#pragma once

#include "scene/scene.h"

namespace hbig {

/// The paper's default cutoff: a light reaches as far as its intensity / d^2
/// stays above 5/256.
inline constexpr float kDefaultLightCutoff = 5.0f / 256.0f;

/// The light's radius: its range when it has one, otherwise
/// sqrt(max(color * intensity) / cutoff), +inf for cutoff 0 (no cutoff: the
/// range window is then 1 everywhere). Zero for a black light.
float light_radius(const PunctualLight& light, float cutoff);

/// The closed box of everything the light can reach within radius: the
/// sphere's box for a point light, the tighter box of the spherical sector
/// (cone capped by the sphere) for a spot light. Rounded outwards by a few
/// ulps so that every point the in-range test accepts lies inside. An
/// infinite radius (no cutoff) gives a box unbounded where the light reaches.
Box light_box(const PunctualLight& light, float radius);

/// glTF's range window clamp(1 - (d/r)^4, 0, 1) / d^2, d^2 given.
float range_attenuation(float distance_squared, float radius);

/// glTF's spot falloff (smooth between the outer and inner cone) for the
/// cosine between the spot axis and the direction to the point; 1 for points.
float spot_attenuation(const PunctualLight& light, float cos_angle);
/// The same for a spot cone given by its cosines (light.type == Spot).
float spot_attenuation(float cos_inner, float cos_outer, float cos_angle);

}  // namespace hbig
