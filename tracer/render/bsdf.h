// render/bsdf.h - the glTF metallic-roughness BSDF: Lambert diffuse plus a
// GGX microfacet lobe (height-correlated Smith masking) with Schlick's
// Fresnel, mixed by metallic as the glTF specification's appendix B does.
// KHR_materials_specular's factor scales the dielectric reflection, so
// specular = 0, metallic = 0 is a pure Lambertian (used by the furnace test).
#pragma once

#include <glm/glm.hpp>

#include <optional>

namespace hbig {

/// An orthonormal frame around a unit normal.
struct Frame {
    glm::vec3 t, b, n;
    explicit Frame(glm::vec3 normal);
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
    /// f(wo, wi), both world space, pointing away from the surface.
    glm::vec3 f(glm::vec3 wo, glm::vec3 wi) const;
    float pdf(glm::vec3 wo, glm::vec3 wi) const;
    /// Samples wi with three uniforms; nullopt when the sample is below the surface.
    std::optional<BsdfSample> sample(glm::vec3 wo, float u0, float u1, float u2) const;

private:
    glm::vec3 f_local(glm::vec3 wo, glm::vec3 wi) const;
    float pdf_local(glm::vec3 wo, glm::vec3 wi) const;
    float d(float cos_h) const;
    float lambda(float cos_t) const;

    Frame frame_;
    glm::vec3 base_;
    float metallic_, alpha_, specular_;
    float p_specular_;  ///< probability of sampling the GGX lobe
};

}  // namespace hbig
