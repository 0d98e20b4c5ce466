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
                                             const DielectricFresnel& dielectric, const BsdfLayers* layers)
    : frame_(n),
      base_(base_color),
      metallic_(metallic),
      alpha_(std::max(roughness * roughness, kMinAlpha)),
      f0_(dielectric.f0),
      f90_(dielectric.f90),
      p_specular_(metallic + (1.0f - metallic) * dielectric_specular_share(dielectric))
{
    if (!layers || !layers->any()) return;
    layered_ = true;
    layers_ = *layers;
    smooth_glass_ = layers->transmission > 0.0f && metallic < 1.0f && roughness * roughness < kMinAlpha;
    layers_.transmission = std::clamp(layers_.transmission, 0.0f, 1.0f);
    layers_.clearcoat = std::clamp(layers_.clearcoat, 0.0f, 1.0f);
    layers_.sheen_color = glm::clamp(layers_.sheen_color, glm::vec3(0.0f), glm::vec3(1.0f));
    // A volume of index 1 is no interface: it passes light straight, as a thin wall.
    if (!(std::fabs(layers_.eta - 1.0f) > 1e-3f) || !std::isfinite(layers_.eta)) layers_.thin = true;
    const glm::vec3 nc = layers_.clearcoat_normal;
    coat_frame_ = ShadingFrame(glm::dot(nc, nc) > 0.5f ? nc : n);
    coat_alpha_ = std::max(layers_.clearcoat_roughness * layers_.clearcoat_roughness, kMinAlpha);
    sheen_alpha_ = std::max(layers_.sheen_roughness * layers_.sheen_roughness, kMinAlpha);
    sheen_max_ = std::max(std::max(layers_.sheen_color.r, layers_.sheen_color.g), layers_.sheen_color.b);
    delta_only_ = smooth_glass_ && layers_.transmission >= 1.0f && metallic_ <= 0.0f && !(layers_.clearcoat > 0.0f) && !(sheen_max_ > 0.0f);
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
    return layered_ ? pdf_layered(wo, wi) : pdf_local(frame_.to_local(wo), frame_.to_local(wi));
}

std::optional<BsdfSample> MetallicRoughnessBsdf::sample(glm::vec3 wo_world, float u0, float u1, float u2) const
{
    if (layered_) return sample_layered(wo_world, u0, u1, u2);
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

// --- the layered material ------------------------------------------------------

namespace hbig {
namespace {

float ggx_d(float alpha, float cos_h)
{
    const float a2 = alpha * alpha;
    const float k = cos_h * cos_h * (a2 - 1.0f) + 1.0f;
    return a2 / (kPi * k * k);
}

float ggx_lambda(float alpha, float cos_t)
{
    const float c2 = cos_t * cos_t;
    const float tan2 = std::max(0.0f, 1.0f - c2) / std::max(c2, 1e-12f);
    return 0.5f * (-1.0f + std::sqrt(1.0f + alpha * alpha * tan2));
}

/// The GGX reflection lobe D G / (4 cos_o cos_i) (no Fresnel) of wo and wi
/// in a frame whose z is the normal; 0 unless both are above it.
float ggx_reflection(float alpha, glm::vec3 wo, glm::vec3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    const glm::vec3 h = glm::normalize(wo + wi);
    const float g = 1.0f / (1.0f + ggx_lambda(alpha, wo.z) + ggx_lambda(alpha, wi.z));
    return ggx_d(alpha, h.z) * g / (4.0f * wo.z * wi.z);
}

/// The density of wi reflected about a half vector drawn from D(h) cos(h).
float ggx_reflection_pdf(float alpha, glm::vec3 wo, glm::vec3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    const glm::vec3 h = glm::normalize(wo + wi);
    return ggx_d(alpha, h.z) * h.z / (4.0f * std::max(glm::dot(wo, h), 1e-12f));
}

/// A half vector drawn from D(h) cos(h) with two uniforms.
glm::vec3 ggx_half_vector(float alpha, float u1, float u2)
{
    const float tan2 = alpha * alpha * u1 / std::max(1.0f - u1, 1e-12f);
    const float cos_h = 1.0f / std::sqrt(1.0f + tan2);
    const float sin_h = std::sqrt(std::max(0.0f, 1.0f - cos_h * cos_h));
    const float phi = 2.0f * kPi * u2;
    return {sin_h * std::cos(phi), sin_h * std::sin(phi), cos_h};
}

glm::vec3 cosine_direction(float u1, float u2)
{
    const float r = std::sqrt(u1), phi = 2.0f * kPi * u2;
    return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u1))};
}

glm::vec3 mirrored(glm::vec3 w) { return {w.x, w.y, -w.z}; }

// KHR_materials_sheen: Conty and Kulla's Charlie distribution and visibility.
float charlie_d(float alpha, float cos_h)
{
    const float inv = 1.0f / alpha;
    const float sin2 = std::max(0.0f, 1.0f - cos_h * cos_h);
    return (2.0f + inv) * std::pow(sin2, 0.5f * inv) / (2.0f * kPi);
}

float charlie_l(float x, float alpha)
{
    const float t = (1.0f - alpha) * (1.0f - alpha);
    const auto mix = [t](float a, float b) { return a + (b - a) * t; };
    const float a = mix(21.5473f, 25.3245f), b = mix(3.82987f, 3.32435f), c = mix(0.19823f, 0.16801f);
    const float d = mix(-1.97760f, -1.27393f), e = mix(-4.32054f, -4.85967f);
    return a / (1.0f + b * std::pow(x, c)) + d * x + e;
}

float charlie_lambda(float cos_t, float alpha)
{
    const float c = std::fabs(cos_t);
    return c < 0.5f ? std::exp(charlie_l(c, alpha)) : std::exp(2.0f * charlie_l(0.5f, alpha) - charlie_l(1.0f - c, alpha));
}

/// The sheen lobe D V (colour 1) of wo and wi above the normal.
float charlie(float alpha, glm::vec3 wo, glm::vec3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    const glm::vec3 h = glm::normalize(wo + wi);
    const float v = 1.0f / ((1.0f + charlie_lambda(wo.z, alpha) + charlie_lambda(wi.z, alpha)) * (4.0f * wo.z * wi.z));
    return charlie_d(alpha, h.z) * v;
}

/// sheen_albedo's table: kSheenCos cosines by kSheenRough roughnesses.
constexpr int kSheenCos = 32, kSheenRough = 32;
struct SheenTable {
    float e[kSheenRough][kSheenCos];
    SheenTable()
    {
        // Midpoint quadrature over the hemisphere in (cos theta, phi): the
        // lobe is symmetric in phi about wo's plane, so phi in [0, pi], doubled.
        constexpr int kT = 128, kP = 64;
        for (int r = 0; r < kSheenRough; ++r) {
            const float rough = float(r) / float(kSheenRough - 1);
            const float alpha = std::max(rough * rough, kMinAlpha);
            for (int c = 0; c < kSheenCos; ++c) {
                const float mu = std::max(float(c) / float(kSheenCos - 1), 1e-3f);
                const glm::vec3 wo(std::sqrt(1.0f - mu * mu), 0.0f, mu);
                double sum = 0.0;
                for (int i = 0; i < kT; ++i) {
                    const float ct = (float(i) + 0.5f) / float(kT), st = std::sqrt(1.0f - ct * ct);
                    for (int j = 0; j < kP; ++j) {
                        const float phi = kPi * (float(j) + 0.5f) / float(kP);
                        const glm::vec3 wi(st * std::cos(phi), st * std::sin(phi), ct);
                        sum += double(charlie(alpha, wo, wi)) * double(ct);
                    }
                }
                e[r][c] = float(sum * 2.0 * double(kPi) / (double(kT) * double(kP)));
            }
        }
    }
};

}  // namespace

float sheen_albedo(float cos_o, float roughness)
{
    static const SheenTable table;
    const float x = std::clamp(cos_o, 0.0f, 1.0f) * float(kSheenCos - 1), y = std::clamp(roughness, 0.0f, 1.0f) * float(kSheenRough - 1);
    const int x0 = std::min(int(x), kSheenCos - 2), y0 = std::min(int(y), kSheenRough - 2);
    const float fx = x - float(x0), fy = y - float(y0);
    const auto row = [&](int r) { return table.e[r][x0] + (table.e[r][x0 + 1] - table.e[r][x0]) * fx; };
    return row(y0) + (row(y0 + 1) - row(y0)) * fy;
}

float fresnel_dielectric(float cos_i, float eta)
{
    cos_i = std::clamp(cos_i, 0.0f, 1.0f);
    const float sin2_t = (1.0f - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0f) return 1.0f;
    const float cos_t = std::sqrt(1.0f - sin2_t);
    const float parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    const float perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5f * (parallel * parallel + perpendicular * perpendicular);
}

/// KHR_materials_clearcoat's fresnel_coat weight: clearcoat times Schlick's
/// Fresnel at ior 1.5 of the view's cosine to the coat's normal.
float MetallicRoughnessBsdf::coat_weight(float coat_cos) const
{
    if (!(layers_.clearcoat > 0.0f)) return 0.0f;
    return layers_.clearcoat * (0.04f + 0.96f * bsdf_detail::schlick_weight(std::fabs(coat_cos)));
}

/// A thin wall's chance of reflecting at a microfacet: its dielectric
/// Schlick Fresnel's largest channel (1 minus it weights the transmission).
float MetallicRoughnessBsdf::thin_reflectance(float vh) const
{
    const glm::vec3 f = f0_ + (glm::vec3(f90_) - f0_) * bsdf_detail::schlick_weight(vh);
    return std::max(std::max(f.r, f.g), f.b);
}

std::optional<BsdfSample> MetallicRoughnessBsdf::sample_specular(glm::vec3 wo_world, glm::vec3 wo, float coat_cos, float p_glass,
                                                                  float u) const
{
    if (!(p_glass > 0.0f)) return std::nullopt;
    // What lies over the glass: the coat's and the sheen's scalings.
    const auto over = [&](float cos_i) {
        float k = (1.0f - metallic_) * layers_.transmission * (1.0f - coat_weight(coat_cos));
        if (sheen_max_ > 0.0f)
            k *= std::max(0.0f, 1.0f - sheen_max_ * std::max(sheen_albedo(wo.z, layers_.sheen_roughness),
                                                               sheen_albedo(std::fabs(cos_i), layers_.sheen_roughness)));
        return k / p_glass;
    };
    BsdfSample s;
    s.delta = true;
    s.pdf = 1.0f;
    const glm::vec3 mirror(-wo.x, -wo.y, wo.z);
    if (layers_.thin) {
        // Reflected with the Schlick Fresnel's largest channel, else straight through.
        const glm::vec3 f = f0_ + (glm::vec3(f90_) - f0_) * bsdf_detail::schlick_weight(wo.z);
        const float reflect = std::max(std::max(f.r, f.g), f.b);
        if (u < reflect) {
            s.wi = frame_.to_world(mirror);
            s.weight = f * (over(wo.z) / reflect);
        } else {
            s.wi = -wo_world;
            s.weight = base_ * over(wo.z);
        }
    } else {
        const float eta = layers_.eta;
        const float reflect = fresnel_dielectric(wo.z, eta);
        if (u < reflect) {
            s.wi = frame_.to_world(mirror);
            s.weight = glm::vec3(over(wo.z));
        } else {
            const float sin2_t = (1.0f - wo.z * wo.z) / (eta * eta);
            if (sin2_t >= 1.0f) return std::nullopt;
            const float cos_t = std::sqrt(1.0f - sin2_t);
            s.wi = frame_.to_world(glm::vec3(-wo.x / eta, -wo.y / eta, -cos_t));
            s.weight = base_ * (over(cos_t) / (eta * eta));  // radiance across the interface
        }
    }
    s.f = s.weight;
    const float len2 = glm::dot(s.wi, s.wi);
    if (!(len2 > 0.0f)) return std::nullopt;
    s.wi *= 1.0f / std::sqrt(len2);
    return s;
}

MetallicRoughnessBsdf::LobeChoice MetallicRoughnessBsdf::lobe_choice(float wo_z, float coat_cos) const
{
    LobeChoice c{};
    // The coat: its weight, at least an eighth of its factor, at most half.
    c.coat = layers_.clearcoat > 0.0f ? std::clamp(coat_weight(coat_cos), 0.125f * layers_.clearcoat, 0.5f) : 0.0f;
    c.sheen = sheen_max_ > 0.0f ? (1.0f - c.coat) * std::clamp(sheen_max_ * sheen_albedo(wo_z, layers_.sheen_roughness), 0.05f, 0.5f) : 0.0f;
    const float rest = 1.0f - c.coat - c.sheen;
    const float t = transmits() ? layers_.transmission : 0.0f;
    c.metal = rest * metallic_;
    c.glass = rest * (1.0f - metallic_) * t;
    c.opaque = rest * (1.0f - metallic_) * (1.0f - t);
    return c;
}

glm::vec3 MetallicRoughnessBsdf::f_layered(glm::vec3 wo_world, glm::vec3 wi_world) const
{
    using bsdf_detail::schlick_weight;
    const glm::vec3 wo = frame_.to_local(wo_world), wi = frame_.to_local(wi_world);
    if (wo.z <= 0.0f || wi.z == 0.0f) return glm::vec3(0.0f);
    glm::vec3 base(0.0f);
    const float t = layers_.transmission;
    if (wi.z > 0.0f) {
        const glm::vec3 h = glm::normalize(wo + wi);
        const float vh = glm::dot(wo, h);
        const float s = ggx_reflection(alpha_, wo, wi);
        const float w = schlick_weight(vh);
        const glm::vec3 f_dielectric = f0_ + (glm::vec3(f90_) - f0_) * w;
        const float f_dielectric_max = std::max(std::max(f_dielectric.r, f_dielectric.g), f_dielectric.b);
        const glm::vec3 f_metal = base_ + (glm::vec3(1.0f) - base_) * w;
        const glm::vec3 opaque = f_dielectric * s + base_ * ((1.0f - f_dielectric_max) / kPi);
        // The transmitting part's reflection: a thin wall's Schlick (as the
        // opaque base's), a volume's exact Fresnel (which reflects totally past
        // the critical angle).
        const glm::vec3 glass = smooth_glass_ ? glm::vec3(0.0f)  // specular: sample_layered's deltas
                                : layers_.thin ? f_dielectric * s
                                               : glm::vec3(fresnel_dielectric(vh, layers_.eta) * s);
        const glm::vec3 dielectric = opaque * (1.0f - t) + glass * t;
        base = dielectric * (1.0f - metallic_) + f_metal * (s * metallic_);
    } else if (transmits() && !smooth_glass_) {
        if (layers_.thin) {
            // Straight through: the reflection lobe mirrored, weighted 1 - F.
            const glm::vec3 m = mirrored(wi);
            const float reflect = thin_reflectance(glm::dot(wo, glm::normalize(wo + m)));
            base = base_ * ((1.0f - metallic_) * t * (1.0f - reflect) * ggx_reflection(alpha_, wo, m));
        } else {
            // Walter et al. 2007: the generalized half vector, the radiance
            // scaled by 1 / eta^2 across the interface.
            const float eta = layers_.eta;
            glm::vec3 wm = wi * eta + wo;
            const float len2 = glm::dot(wm, wm);
            if (!(len2 > 0.0f)) return glm::vec3(0.0f);
            wm *= 1.0f / std::sqrt(len2);
            if (wm.z < 0.0f) wm = -wm;
            const float om = glm::dot(wo, wm), im = glm::dot(wi, wm);
            if (!(om > 0.0f) || !(im < 0.0f)) return glm::vec3(0.0f);
            const float f = fresnel_dielectric(om, eta);
            const float denom = (im + om / eta) * (im + om / eta);
            const float g = 1.0f / (1.0f + ggx_lambda(alpha_, wo.z) + ggx_lambda(alpha_, -wi.z));
            const float ft = ggx_d(alpha_, wm.z) * g * (1.0f - f) * std::fabs(im * om / (wi.z * wo.z * denom)) / (eta * eta);
            base = base_ * ((1.0f - metallic_) * t * ft);
        }
    }
    if (sheen_max_ > 0.0f) {
        // Albedo scaling by the larger of the two directions' sheen albedos
        // (the extension's min of the two scalings): reciprocal, and energy
        // the sheen lobe takes is taken from the base.
        const float e = std::max(sheen_albedo(wo.z, layers_.sheen_roughness), sheen_albedo(std::fabs(wi.z), layers_.sheen_roughness));
        base *= std::max(0.0f, 1.0f - sheen_max_ * e);
        if (wi.z > 0.0f) base += layers_.sheen_color * charlie(sheen_alpha_, wo, wi);
    }
    if (layers_.clearcoat > 0.0f) {
        const glm::vec3 co = coat_frame_.to_local(wo_world), ci = coat_frame_.to_local(wi_world);
        const float w = coat_weight(co.z);
        base = base * (1.0f - w) + glm::vec3(w * ggx_reflection(coat_alpha_, co, ci));
    }
    return base;
}

float MetallicRoughnessBsdf::pdf_layered(glm::vec3 wo_world, glm::vec3 wi_world) const
{
    const glm::vec3 wo = frame_.to_local(wo_world), wi = frame_.to_local(wi_world);
    if (wo.z <= 0.0f || wi.z == 0.0f) return 0.0f;
    const glm::vec3 co = coat_frame_.to_local(wo_world);
    const LobeChoice c = lobe_choice(wo.z, co.z);
    float p = 0.0f;
    if (c.coat > 0.0f) p += c.coat * ggx_reflection_pdf(coat_alpha_, co, coat_frame_.to_local(wi_world));
    if (wi.z > 0.0f) {
        const float spec = ggx_reflection_pdf(alpha_, wo, wi);
        if (c.sheen > 0.0f) p += c.sheen * wi.z / kPi;
        p += c.metal * spec;
        const float share = metallic_ < 1.0f ? (p_specular_ - metallic_) / (1.0f - metallic_) : 1.0f;
        p += c.opaque * (share * spec + (1.0f - share) * wi.z / kPi);
        if (c.glass > 0.0f && !smooth_glass_) {
            const float vh = glm::dot(wo, glm::normalize(wo + wi));
            p += c.glass * (layers_.thin ? thin_reflectance(vh) : fresnel_dielectric(vh, layers_.eta)) * spec;
        }
    } else if (c.glass > 0.0f && !smooth_glass_) {
        if (layers_.thin) {
            const glm::vec3 m = mirrored(wi);
            p += c.glass * (1.0f - thin_reflectance(glm::dot(wo, glm::normalize(wo + m)))) * ggx_reflection_pdf(alpha_, wo, m);
        } else {
            const float eta = layers_.eta;
            glm::vec3 wm = wi * eta + wo;
            const float len2 = glm::dot(wm, wm);
            if (len2 > 0.0f) {
                wm *= 1.0f / std::sqrt(len2);
                if (wm.z < 0.0f) wm = -wm;
                const float om = glm::dot(wo, wm), im = glm::dot(wi, wm);
                if (om > 0.0f && im < 0.0f) {
                    const float denom = (im + om / eta) * (im + om / eta);
                    p += c.glass * (1.0f - fresnel_dielectric(om, eta)) * ggx_d(alpha_, wm.z) * wm.z * std::fabs(im) / denom;
                }
            }
        }
    }
    return p;
}

std::optional<BsdfSample> MetallicRoughnessBsdf::sample_layered(glm::vec3 wo_world, float u0, float u1, float u2) const
{
    const glm::vec3 wo = frame_.to_local(wo_world);
    if (wo.z <= 0.0f) return std::nullopt;
    const glm::vec3 co = coat_frame_.to_local(wo_world);
    const LobeChoice c = lobe_choice(wo.z, co.z);
    glm::vec3 wi_world;
    float u = u0;
    if (u < c.coat) {
        if (co.z <= 0.0f) return std::nullopt;
        const glm::vec3 h = ggx_half_vector(coat_alpha_, u1, u2);
        const glm::vec3 ci = 2.0f * glm::dot(co, h) * h - co;
        if (ci.z <= 0.0f) return std::nullopt;
        wi_world = coat_frame_.to_world(ci);
    } else if ((u -= c.coat) < c.sheen) {
        wi_world = frame_.to_world(cosine_direction(u1, u2));
    } else if ((u -= c.sheen) < c.metal) {
        const glm::vec3 h = ggx_half_vector(alpha_, u1, u2);
        const glm::vec3 wi = 2.0f * glm::dot(wo, h) * h - wo;
        if (wi.z <= 0.0f) return std::nullopt;
        wi_world = frame_.to_world(wi);
    } else if ((u -= c.metal) < c.opaque) {
        const float share = (p_specular_ - metallic_) / (1.0f - metallic_);
        if (u < c.opaque * share) {
            const glm::vec3 h = ggx_half_vector(alpha_, u1, u2);
            const glm::vec3 wi = 2.0f * glm::dot(wo, h) * h - wo;
            if (wi.z <= 0.0f) return std::nullopt;
            wi_world = frame_.to_world(wi);
        } else {
            wi_world = frame_.to_world(cosine_direction(u1, u2));
        }
    } else {
        // The glass: a half vector, then reflection with the Fresnel's
        // probability, else transmission; u (rescaled to [0, 1)) decides.
        u = c.glass > 0.0f ? std::clamp((u - c.opaque) / c.glass, 0.0f, 1.0f) : 1.0f;
        if (smooth_glass_) return sample_specular(wo_world, wo, co.z, c.glass, u);
        const glm::vec3 h = ggx_half_vector(alpha_, u1, u2);
        const float vh = glm::dot(wo, h);
        if (!(vh > 0.0f)) return std::nullopt;
        // Each way keeps only the side its density in pdf_layered counts.
        const glm::vec3 r = 2.0f * vh * h - wo;
        if (layers_.thin) {
            // Both ways need the reflection above (the transmission is its mirror).
            if (r.z <= 0.0f) return std::nullopt;
            wi_world = frame_.to_world(u < thin_reflectance(vh) ? r : mirrored(r));
        } else {
            const float eta = layers_.eta;
            if (u < fresnel_dielectric(vh, eta)) {
                if (r.z <= 0.0f) return std::nullopt;
                wi_world = frame_.to_world(r);
            } else {
                const float sin2_t = (1.0f - vh * vh) / (eta * eta);
                if (sin2_t >= 1.0f) return std::nullopt;
                const float cos_t = std::sqrt(1.0f - sin2_t);
                const glm::vec3 t = -wo / eta + (vh / eta - cos_t) * h;
                if (t.z >= 0.0f) return std::nullopt;
                wi_world = frame_.to_world(t);
            }
        }
    }
    const float len2 = glm::dot(wi_world, wi_world);
    if (!(len2 > 0.0f)) return std::nullopt;
    BsdfSample s;
    s.wi = wi_world * (1.0f / std::sqrt(len2));
    s.pdf = pdf_layered(wo_world, s.wi);
    if (!(s.pdf > 0.0f)) return std::nullopt;
    s.f = f_layered(wo_world, s.wi);
    return s;
}

}  // namespace hbig
