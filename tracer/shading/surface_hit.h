// shading/surface_hit.h - the surface a ray hits (render/scene_geometry.h
// finds it), with the float error bound of the hit point used to spawn rays
// robustly (pbrt's offset along the normal), and the key of a ray's alpha
// decisions.
#pragma once

#include <glm/glm.hpp>

#include <bit>
#include <cmath>
#include <cstdint>

namespace hbig {

/// A ray's alpha decisions are keyed by this (render/scene_geometry.h); rays
/// that must agree with nothing else (tools, scene generation) may pass 0.
using RayKey = std::uint64_t;

struct SurfaceHit {
    glm::vec3 p;        ///< recomputed from barycentrics
    glm::vec3 p_error;  ///< bound on |p - exact| per axis
    glm::vec3 ng;       ///< unit geometric normal
    glm::vec3 ns;       ///< unit shading normal (interpolated, or ng; normal map applied)
    /// KHR_materials_clearcoat's normal: the interpolated one with the coat's
    /// own normal map applied (not the base's); zero for a material without a coat.
    glm::vec3 nc{0.0f};
    glm::vec2 uv{0.0f};   ///< TEXCOORD_0
    glm::vec2 uv1{0.0f};  ///< TEXCOORD_1
    glm::vec4 color{1.0f};  ///< COLOR_0 (white without one)
    std::uint32_t material = 0;
    float t = 0;
};

/// The origin of a ray leaving the hit in direction w: moved along the
/// geometric normal, to w's side, past the hit point's float error bound
/// and the intersector's (see the definition).
inline glm::vec3 offset_ray_origin(const SurfaceHit& hit, glm::vec3 w)
{
    // Past the hit point's own error bound (pbrt), then past the intersector's:
    // Embree's hit distance is not bounded tightly enough for a bare
    // ulp-rounded origin, so step 256 ulps along n (Wächter and Binder,
    // Ray Tracing Gems ch. 6), or 2^-16 absolute near the origin.
    const glm::vec3 n = glm::dot(w, hit.ng) < 0.0f ? -hit.ng : hit.ng;
    const glm::vec3 p = hit.p + glm::dot(glm::abs(n), hit.p_error) * n;
    constexpr float kOrigin = 1.0f / 32.0f, kFloatScale = 1.0f / 65536.0f, kIntScale = 256.0f;
    glm::vec3 po;
    for (int a = 0; a < 3; ++a) {
        const std::int32_t step = std::int32_t(kIntScale * n[a]);
        const std::int32_t bits = std::bit_cast<std::int32_t>(p[a]) + (p[a] < 0.0f ? -step : step);
        po[a] = std::fabs(p[a]) < kOrigin ? p[a] + kFloatScale * n[a] : std::bit_cast<float>(bits);
    }
    return po;
}

}  // namespace hbig
