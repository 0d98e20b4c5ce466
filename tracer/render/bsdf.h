// render/bsdf.h - the glTF metallic-roughness BSDF: Lambert diffuse plus a
// GGX microfacet lobe (height-correlated Smith masking) with Schlick's
// Fresnel, mixed by metallic as the glTF specification's appendix B does.
// KHR_materials_specular's factor scales the dielectric reflection, so
// specular = 0, metallic = 0 is a pure Lambertian (used by the furnace test).
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace hbig {

/// An orthonormal frame around a unit normal (not session.h's Frame, the
/// image's: two classes of one name would break the one-definition rule).
struct ShadingFrame {
    glm::vec3 t, b, n;
    explicit ShadingFrame(glm::vec3 normal);
    glm::vec3 to_local(glm::vec3 v) const { return {glm::dot(v, t), glm::dot(v, b), glm::dot(v, n)}; }
    glm::vec3 to_world(glm::vec3 v) const { return v.x * t + v.y * b + v.z * n; }
};

struct BsdfSample {
    glm::vec3 wi;  ///< world space, unit
    glm::vec3 f;   ///< BSDF value (no cosine)
    float pdf = 0; ///< solid-angle density of wi
};

class MetallicRoughnessBsdf {
public:
    /// n: unit shading normal on the side of wo.
    MetallicRoughnessBsdf(glm::vec3 n, glm::vec3 base_color, float metallic, float roughness, float specular);
    /// f(wo, wi), both world space, pointing away from the surface. Inline
    /// with its parts below: next-event estimation evaluates it for every
    /// light in range.
    glm::vec3 f(glm::vec3 wo, glm::vec3 wi) const { return f_local(frame_.to_local(wo), frame_.to_local(wi)); }
    float pdf(glm::vec3 wo, glm::vec3 wi) const;
    /// Samples wi with three uniforms; nullopt when the sample is below the surface.
    std::optional<BsdfSample> sample(glm::vec3 wo, float u0, float u1, float u2) const;

private:
    glm::vec3 f_local(glm::vec3 wo, glm::vec3 wi) const;
    float pdf_local(glm::vec3 wo, glm::vec3 wi) const;
    float d(float cos_h) const;
    float lambda(float cos_t) const;

    ShadingFrame frame_;
    glm::vec3 base_;
    float metallic_, alpha_, specular_;
    float p_specular_;  ///< probability of sampling the GGX lobe
};

namespace bsdf_detail {

inline constexpr float kPi = std::numbers::pi_v<float>;

/// Schlick's (1 - cos)^5, the argument clamped to [0, 1].
inline float schlick_weight(float cos_t)
{
    const float m = std::clamp(1.0f - cos_t, 0.0f, 1.0f);
    const float m2 = m * m;
    return m2 * m2 * m;
}

}  // namespace bsdf_detail

inline float MetallicRoughnessBsdf::d(float cos_h) const
{
    const float a2 = alpha_ * alpha_;
    const float k = cos_h * cos_h * (a2 - 1.0f) + 1.0f;
    return a2 / (bsdf_detail::kPi * k * k);
}

inline float MetallicRoughnessBsdf::lambda(float cos_t) const
{
    const float c2 = cos_t * cos_t;
    const float tan2 = std::max(0.0f, 1.0f - c2) / std::max(c2, 1e-12f);
    return 0.5f * (-1.0f + std::sqrt(1.0f + alpha_ * alpha_ * tan2));
}

inline glm::vec3 MetallicRoughnessBsdf::f_local(glm::vec3 wo, glm::vec3 wi) const
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return glm::vec3(0.0f);
    const glm::vec3 h = glm::normalize(wo + wi);
    const float w = bsdf_detail::schlick_weight(glm::dot(wo, h));
    const float f_dielectric = specular_ * (0.04f + 0.96f * w);
    const glm::vec3 f_metal = base_ + (glm::vec3(1.0f) - base_) * w;
    const glm::vec3 fresnel = glm::mix(glm::vec3(f_dielectric), f_metal, metallic_);
    const float g = 1.0f / (1.0f + lambda(wo.z) + lambda(wi.z));
    const glm::vec3 spec = fresnel * (d(h.z) * g / (4.0f * wo.z * wi.z));
    const glm::vec3 diffuse = base_ * ((1.0f - metallic_) * (1.0f - f_dielectric) / bsdf_detail::kPi);
    return diffuse + spec;
}

}  // namespace hbig
