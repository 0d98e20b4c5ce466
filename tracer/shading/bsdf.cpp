#include "shading/bsdf.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hbig {
namespace {

using bsdf_detail::kPi;
constexpr float kMinAlpha = 1e-3f;  // keeps the GGX lobe a density (no delta)

}  // namespace

ShadingFrame::ShadingFrame(glm::vec3 normal) : n(normal)
{
    // Duff et al. 2017, "Building an orthonormal basis, revisited".
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b0 = n.x * n.y * a;
    t = {1.0f + sign * n.x * n.x * a, sign * b0, -sign * n.x};
    b = {b0, sign + n.y * n.y * a, -n.y};
}

float DielectricFresnel::f0_of_ior(float ior)
{
    // In double: glTF's 1.5 gives 0.04f exactly, as the constant it replaces.
    const double r = (double(ior) - 1.0) / (double(ior) + 1.0);
    return float(r * r);
}

DielectricFresnel DielectricFresnel::gltf(float specular, glm::vec3 color, float ior)
{
    return {glm::min(f0_of_ior(ior) * color, glm::vec3(1.0f)) * specular, specular};
}

namespace {

/// The GGX lobe's share of a dielectric's BSDF samples: a quarter for glTF's
/// F0 of 0.04 at f90 (the plain material), less for a weaker F0 (none for
/// f0 = 0, whose grazing reflection the cosine lobe still reaches), more for
/// a stronger one, at most three quarters.
float dielectric_specular_share(const DielectricFresnel& d)
{
    const float f0 = std::max(std::max(d.f0.r, d.f0.g), d.f0.b);
    if (!(d.f90 > 0.0f) || !(f0 > 0.0f)) return 0.0f;
    return std::min(0.25f * d.f90 * (f0 / (0.04f * d.f90)), 0.75f);
}

}  // namespace

MetallicRoughnessBsdf::MetallicRoughnessBsdf(glm::vec3 n, glm::vec3 base_color, float metallic, float roughness,
                                             const DielectricFresnel& dielectric)
    : frame_(n),
      base_(base_color),
      metallic_(metallic),
      alpha_(std::max(roughness * roughness, kMinAlpha)),
      f0_(dielectric.f0),
      f90_(dielectric.f90),
      p_specular_(metallic + (1.0f - metallic) * dielectric_specular_share(dielectric))
{
}

float MetallicRoughnessBsdf::pdf_local(glm::vec3 wo, glm::vec3 wi) const
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    const glm::vec3 h = glm::normalize(wo + wi);
    const float spec = d(h.z) * h.z / (4.0f * std::max(glm::dot(wo, h), 1e-12f));
    return p_specular_ * spec + (1.0f - p_specular_) * wi.z / kPi;
}

float MetallicRoughnessBsdf::pdf(glm::vec3 wo, glm::vec3 wi) const
{
    return pdf_local(frame_.to_local(wo), frame_.to_local(wi));
}

std::optional<BsdfSample> MetallicRoughnessBsdf::sample(glm::vec3 wo_world, float u0, float u1, float u2) const
{
    const glm::vec3 wo = frame_.to_local(wo_world);
    if (wo.z <= 0.0f) return std::nullopt;
    glm::vec3 wi;
    const float phi = 2.0f * kPi * u2;
    if (u0 < p_specular_) {
        // Half vector from D(h) cos(h): tan^2 = alpha^2 u / (1 - u).
        const float tan2 = alpha_ * alpha_ * u1 / std::max(1.0f - u1, 1e-12f);
        const float cos_h = 1.0f / std::sqrt(1.0f + tan2);
        const float sin_h = std::sqrt(std::max(0.0f, 1.0f - cos_h * cos_h));
        const glm::vec3 h(sin_h * std::cos(phi), sin_h * std::sin(phi), cos_h);
        wi = 2.0f * glm::dot(wo, h) * h - wo;
    } else {
        // Cosine-weighted hemisphere.
        const float r = std::sqrt(u1);
        wi = {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u1))};
    }
    if (wi.z <= 0.0f) return std::nullopt;
    BsdfSample s;
    s.pdf = pdf_local(wo, wi);
    if (!(s.pdf > 0.0f)) return std::nullopt;
    s.f = f_local(wo, wi);
    s.wi = frame_.to_world(wi);
    return s;
}

}  // namespace hbig
