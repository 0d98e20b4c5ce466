#include "lights/light.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hbig {
namespace {

/// Moves each face of b outwards by a few ulps of its coordinate.
Box round_outwards(Box b)
{
    for (int a = 0; a < 3; ++a) {
        const float pad = 4.0f * std::numeric_limits<float>::epsilon() *
                          std::max({std::fabs(b.lo[a]), std::fabs(b.hi[a]), 1e-30f});
        b.lo[a] -= pad;
        b.hi[a] += pad;
    }
    return b;
}

}  // namespace

float light_radius(const PunctualLight& light, float cutoff)
{
    if (light.range > 0.0f) return light.range;
    const float peak = std::max({light.intensity.r, light.intensity.g, light.intensity.b});
    if (!(peak > 0.0f)) return 0.0f;
    return cutoff > 0.0f ? std::sqrt(peak / cutoff) : std::numeric_limits<float>::infinity();
}

Box light_box(const PunctualLight& light, float radius)
{
    const glm::vec3 p = light.position;
    if (light.type == LightType::Point) {
        return round_outwards({{p.x - radius, p.y - radius, p.z - radius},
                               {p.x + radius, p.y + radius, p.z + radius}});
    }
    // Spherical sector of half-angle theta <= 90 degrees: its support along
    // +-e is r where e lies inside the cone, else the rim circle's extreme
    // r * cos(angle(e, d) - theta); the apex bounds the other side.
    const glm::vec3 d = light.direction;
    const float cos_t = std::clamp(light.cos_outer, 0.0f, 1.0f);
    const float sin_t = std::sqrt(std::max(0.0f, 1.0f - cos_t * cos_t));
    Box b{{p.x, p.y, p.z}, {p.x, p.y, p.z}};
    for (int a = 0; a < 3; ++a) {
        for (float sign : {1.0f, -1.0f}) {
            const float c = sign * d[a];  // cos(angle(sign * e_a, d))
            const float s = std::sqrt(std::max(0.0f, 1.0f - c * c));
            const float reach = c >= cos_t ? radius : std::max(0.0f, radius * (c * cos_t + s * sin_t));
            if (sign > 0)
                b.hi[a] = std::max(b.hi[a], p[a] + reach);
            else
                b.lo[a] = std::min(b.lo[a], p[a] - reach);
        }
    }
    return round_outwards(b);
}

float range_attenuation(float distance_squared, float radius)
{
    const float q = distance_squared / (radius * radius);
    const float window = std::clamp(1.0f - q * q, 0.0f, 1.0f);
    return window / distance_squared;
}

float spot_attenuation(const PunctualLight& light, float cos_angle)
{
    return light.type == LightType::Spot ? spot_attenuation(light.cos_inner, light.cos_outer, cos_angle) : 1.0f;
}

float spot_attenuation(float cos_inner, float cos_outer, float cos_angle)
{
    const float scale = 1.0f / std::max(0.001f, cos_inner - cos_outer);
    const float t = std::clamp((cos_angle - cos_outer) * scale, 0.0f, 1.0f);
    return t * t;
}

}  // namespace hbig
