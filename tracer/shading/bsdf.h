// shading/bsdf.h - the glTF metallic-roughness BSDF: Lambert diffuse plus a
// GGX microfacet lobe (height-correlated Smith masking) with Schlick's
// Fresnel, mixed by metallic as the glTF specification's appendix B does.
// The dielectric Fresnel is KHR_materials_specular's with KHR_materials_ior's
// F0 (DielectricFresnel): F = f0 + (f90 - f0)(1 - cos)^5 per channel, the
// diffuse weighted by 1 - max(F); specular = 0, metallic = 0 is a pure
// Lambertian (used by the furnace test).
//
// BsdfLayers adds the lobes of glTF's material extensions (docs/gltf.md,
// "Materials"): KHR_materials_transmission's microfacet BTDF tinted by the
// base colour (thin-walled: the reflection lobe mirrored through the
// surface, straight through; with KHR_materials_volume: Walter et al.'s
// rough dielectric refraction with the exact Fresnel, total internal
// reflection included), KHR_materials_sheen's Charlie lobe over the base
// with albedo scaling, and KHR_materials_clearcoat's GGX coat over both
// (fresnel_coat with N.V, as the extension gives it). Glass whose roughness
// is below the GGX floor is specular (deltas, as in Cycles and pbrt): lights
// are not sampled through it. A material with none of them takes the plain
// path (f, f4, sample) with no cost but one branch.
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace hbig {

/// An orthonormal frame around a unit normal (not session.h's Frame, the
/// image's: two classes of one name would break the one-definition rule).
struct ShadingFrame {
    glm::vec3 t, b, n;
    explicit ShadingFrame(glm::vec3 normal);
    glm::vec3 to_local(glm::vec3 v) const { return {glm::dot(v, t), glm::dot(v, b), glm::dot(v, n)}; }
    glm::vec3 to_world(glm::vec3 v) const { return v.x * t + v.y * b + v.z * n; }
};

/// The dielectric lobe's Fresnel, F(cos) = f0 + (f90 - f0)(1 - cos)^5.
struct DielectricFresnel {
    glm::vec3 f0{0.04f};  ///< at normal incidence, per channel, in [0, 1]
    float f90 = 1.0f;     ///< at grazing incidence, in [0, 1]
    /// KHR_materials_specular (specular = specularFactor times its texture's
    /// alpha, color = specularColorFactor times its texture) with
    /// KHR_materials_ior: f0 = min(((ior - 1) / (ior + 1))^2 color, 1) specular,
    /// f90 = specular. glTF's defaults (1, white, 1.5) give f0 = 0.04, f90 = 1.
    static DielectricFresnel gltf(float specular, glm::vec3 color = glm::vec3(1.0f), float ior = 1.5f);
    /// ((ior - 1) / (ior + 1))^2, the reflectance at normal incidence from air (ior 0: 1).
    static float f0_of_ior(float ior);
};

struct BsdfSample {
    glm::vec3 wi;  ///< world space, unit
    glm::vec3 f;   ///< BSDF value (no cosine)
    float pdf = 0; ///< solid-angle density of wi
    /// A specular (delta) direction, smooth glass's: no density, f and pdf
    /// unused; weight is f |cos| / pdf, what the path's throughput takes.
    bool delta = false;
    glm::vec3 weight{0.0f};
};

/// The lobes beyond metallic-roughness (glTF's material extensions), their
/// textures applied. All zero: none (the plain BSDF).
struct BsdfLayers {
    /// KHR_materials_transmission: the share of the dielectric base that
    /// transmits, in [0, 1].
    float transmission = 0.0f;
    /// No KHR_materials_volume (or thicknessFactor 0): the surface is a thin
    /// wall light passes straight through, its transmission the reflection
    /// lobe mirrored. false: it bounds a volume and refracts.
    bool thin = true;
    /// Volume: the index of refraction beyond the surface over the one on
    /// wo's side (ior entering, 1 / ior leaving).
    float eta = 1.5f;
    float clearcoat = 0.0f;            ///< KHR_materials_clearcoat's weight, [0, 1]
    float clearcoat_roughness = 0.0f;  ///< perceptual: alpha is its square
    glm::vec3 clearcoat_normal{0.0f};  ///< unit, on wo's side; zero: the base's normal
    glm::vec3 sheen_color{0.0f};       ///< KHR_materials_sheen, linear, in [0, 1]
    float sheen_roughness = 0.0f;      ///< perceptual: alpha is its square
    bool any() const
    {
        return transmission > 0.0f || clearcoat > 0.0f || sheen_color.r > 0.0f || sheen_color.g > 0.0f || sheen_color.b > 0.0f;
    }
};

/// The directional albedo of KHR_materials_sheen's Charlie lobe (Charlie
/// distribution and visibility, sheen colour 1) at cos_o and perceptual
/// roughness: from a table integrated numerically on first use.
float sheen_albedo(float cos_o, float roughness);

/// The exact Fresnel reflectance of an unpolarised dielectric interface:
/// cos_i > 0 on the incident side, eta = n_t / n_i; 1 past the critical angle.
float fresnel_dielectric(float cos_i, float eta);

class MetallicRoughnessBsdf {
public:
    /// n: unit shading normal on the side of wo.
    /// layers: the extensions' lobes (null or none: the plain BSDF).
    MetallicRoughnessBsdf(glm::vec3 n, glm::vec3 base_color, float metallic, float roughness, const DielectricFresnel& dielectric,
                          const BsdfLayers* layers = nullptr);
    /// f(wo, wi), both world space, pointing away from the surface (wi below
    /// it only where the BSDF transmits). Inline with its parts below:
    /// next-event estimation evaluates it for every light in range.
    glm::vec3 f(glm::vec3 wo, glm::vec3 wi) const
    {
        return layered_ ? f_layered(wo, wi) : f_local(frame_.to_local(wo), frame_.to_local(wi));
    }
    float pdf(glm::vec3 wo, glm::vec3 wi) const;
    /// True where light also leaves through the surface (KHR_materials_transmission).
    bool transmits() const { return layered_ && layers_.transmission > 0.0f && metallic_ < 1.0f; }
    /// True where the extensions' lobes are evaluated (f4 then runs f per lane).
    bool layered() const { return layered_; }
    /// True when nothing but smooth glass scatters (a delta BSDF): f is 0 for
    /// every direction, so no light can be sampled through it.
    bool delta_only() const { return delta_only_; }
#if defined(__SSE2__)
    /// f(wo, wi) for four directions at once (wi's x, y and z, a lane each)
    /// into out's r, g and b: lane for lane bit-identical to f (the same
    /// operations in the same order; tests/tracer/render_test.cpp checks it).
    void f4(glm::vec3 wo, const __m128 wi[3], __m128 out[3]) const;
#endif
    /// Samples wi with three uniforms; nullopt when the sample is below the surface.
    std::optional<BsdfSample> sample(glm::vec3 wo, float u0, float u1, float u2) const;

private:
    glm::vec3 f_local(glm::vec3 wo, glm::vec3 wi) const;
    float pdf_local(glm::vec3 wo, glm::vec3 wi) const;
    float d(float cos_h) const;
    float lambda(float cos_t) const;
    // The layered material (bsdf.cpp).
    glm::vec3 f_layered(glm::vec3 wo, glm::vec3 wi) const;
    float pdf_layered(glm::vec3 wo, glm::vec3 wi) const;
    std::optional<BsdfSample> sample_layered(glm::vec3 wo, float u0, float u1, float u2) const;
    /// Smooth glass's deltas: wo local, its cosine to the coat, the glass's
    /// share of samples, u the uniform choosing reflection or transmission.
    std::optional<BsdfSample> sample_specular(glm::vec3 wo_world, glm::vec3 wo, float coat_cos, float p_glass, float u) const;
    /// The layered lobes' sampling probabilities at wo (local z wo_z, the coat's cosine coat_cos).
    struct LobeChoice {
        float coat, sheen, metal, opaque, glass;  ///< sum to 1
    };
    LobeChoice lobe_choice(float wo_z, float coat_cos) const;
    float coat_weight(float coat_cos) const;
    float thin_reflectance(float vh) const;

    ShadingFrame frame_;
    glm::vec3 base_;
    float metallic_, alpha_;
    glm::vec3 f0_;  ///< DielectricFresnel's
    float f90_;
    float p_specular_;  ///< probability of sampling the GGX lobe
    bool layered_ = false;
    /// Transmitting with roughness below the GGX floor (alpha under
    /// kMinAlpha): the glass is specular, reflection and transmission deltas.
    bool smooth_glass_ = false, delta_only_ = false;
    BsdfLayers layers_;  ///< layered_: the extensions' lobes
    ShadingFrame coat_frame_{glm::vec3(0.0f, 0.0f, 1.0f)};
    float coat_alpha_ = 0, sheen_alpha_ = 0, sheen_max_ = 0;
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

#if defined(__SSE2__)
namespace bsdf_detail {

/// a where mask is set, else b.
inline __m128 select(__m128 mask, __m128 a, __m128 b) { return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b)); }
/// std::clamp(x, 0, 1) lane by lane (NaN passes, as there).
inline __m128 clamp01(__m128 x)
{
    const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
    return select(_mm_cmplt_ps(x, zero), zero, select(_mm_cmplt_ps(one, x), one, x));
}
/// std::max(a, b) lane by lane: (a < b) ? b : a.
inline __m128 max_of(__m128 a, __m128 b) { return select(_mm_cmplt_ps(a, b), b, a); }
/// glm::dot of two vec3s lane by lane: (x x' + y y') + z z'.
inline __m128 dot3(__m128 ax, __m128 ay, __m128 az, __m128 bx, __m128 by, __m128 bz)
{
    return _mm_add_ps(_mm_add_ps(_mm_mul_ps(ax, bx), _mm_mul_ps(ay, by)), _mm_mul_ps(az, bz));
}

}  // namespace bsdf_detail

inline void MetallicRoughnessBsdf::f4(glm::vec3 wo_world, const __m128 wi_world[3], __m128 out[3]) const
{
    using namespace bsdf_detail;
    if (layered_) {
        // The extensions' lobes: f lane by lane.
        alignas(16) float x[4], y[4], z[4], r[4], g[4], b[4];
        _mm_store_ps(x, wi_world[0]);
        _mm_store_ps(y, wi_world[1]);
        _mm_store_ps(z, wi_world[2]);
        for (int j = 0; j < 4; ++j) {
            const glm::vec3 v = f_layered(wo_world, {x[j], y[j], z[j]});
            r[j] = v.r;
            g[j] = v.g;
            b[j] = v.b;
        }
        out[0] = _mm_load_ps(r);
        out[1] = _mm_load_ps(g);
        out[2] = _mm_load_ps(b);
        return;
    }
    const glm::vec3 wo = frame_.to_local(wo_world);
    const auto set = [](float x) { return _mm_set1_ps(x); };
    // to_local: (dot(v, t), dot(v, b), dot(v, n)), v's components times the frame's.
    const __m128 wx = dot3(wi_world[0], wi_world[1], wi_world[2], set(frame_.t.x), set(frame_.t.y), set(frame_.t.z));
    const __m128 wy = dot3(wi_world[0], wi_world[1], wi_world[2], set(frame_.b.x), set(frame_.b.y), set(frame_.b.z));
    const __m128 wz = dot3(wi_world[0], wi_world[1], wi_world[2], set(frame_.n.x), set(frame_.n.y), set(frame_.n.z));
    // f_local's early return (wo.z <= 0 || wi.z <= 0) as a mask.
    const __m128 valid = _mm_and_ps(_mm_cmpnle_ps(set(wo.z), _mm_setzero_ps()), _mm_cmpnle_ps(wz, _mm_setzero_ps()));
    // h = normalize(wo + wi) = (wo + wi) * (1 / sqrt(dot)).
    const __m128 sx = _mm_add_ps(set(wo.x), wx), sy = _mm_add_ps(set(wo.y), wy), sz = _mm_add_ps(set(wo.z), wz);
    const __m128 inv = _mm_div_ps(set(1.0f), _mm_sqrt_ps(dot3(sx, sy, sz, sx, sy, sz)));
    const __m128 hx = _mm_mul_ps(sx, inv), hy = _mm_mul_ps(sy, inv), hz = _mm_mul_ps(sz, inv);
    // schlick_weight(dot(wo, h)).
    const __m128 m = clamp01(_mm_sub_ps(set(1.0f), dot3(set(wo.x), set(wo.y), set(wo.z), hx, hy, hz)));
    const __m128 m2 = _mm_mul_ps(m, m);
    const __m128 w = _mm_mul_ps(_mm_mul_ps(m2, m2), m);
    // f_dielectric = f0 + (f90 - f0) w per channel, and its largest channel.
    __m128 f_dielectric[3];
    for (int c = 0; c < 3; ++c) f_dielectric[c] = _mm_add_ps(set(f0_[c]), _mm_mul_ps(set(f90_ - f0_[c]), w));
    const __m128 f_dielectric_max = max_of(max_of(f_dielectric[0], f_dielectric[1]), f_dielectric[2]);
    // lambda(wi.z) (wo's is one number).
    const __m128 c2 = _mm_mul_ps(wz, wz);
    const __m128 tan2 = _mm_div_ps(max_of(_mm_setzero_ps(), _mm_sub_ps(set(1.0f), c2)), max_of(c2, set(1e-12f)));
    const __m128 lambda_i =
        _mm_mul_ps(set(0.5f), _mm_add_ps(set(-1.0f), _mm_sqrt_ps(_mm_add_ps(set(1.0f), _mm_mul_ps(set(alpha_ * alpha_), tan2)))));
    const __m128 g = _mm_div_ps(set(1.0f), _mm_add_ps(set(1.0f + lambda(wo.z)), lambda_i));
    // d(h.z) = a2 / ((pi k) k), k = (h.z h.z)(a2 - 1) + 1.
    const float a2 = alpha_ * alpha_;
    const __m128 k = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(hz, hz), set(a2 - 1.0f)), set(1.0f));
    const __m128 d = _mm_div_ps(set(a2), _mm_mul_ps(_mm_mul_ps(set(kPi), k), k));
    const __m128 spec_scale = _mm_div_ps(_mm_mul_ps(d, g), _mm_mul_ps(_mm_mul_ps(set(4.0f), set(wo.z)), wz));
    const __m128 diffuse_scale =
        _mm_div_ps(_mm_mul_ps(set(1.0f - metallic_), _mm_sub_ps(set(1.0f), f_dielectric_max)), set(kPi));
    for (int c = 0; c < 3; ++c) {
        const float base = base_[c];
        // f_metal = base + (1 - base) w; fresnel = mix(f_dielectric, f_metal, metallic).
        const __m128 f_metal = _mm_add_ps(set(base), _mm_mul_ps(set(1.0f - base), w));
        const __m128 fd_mixed = _mm_mul_ps(f_dielectric[c], set(1.0f - metallic_));
        const __m128 fresnel = _mm_add_ps(fd_mixed, _mm_mul_ps(f_metal, set(metallic_)));
        const __m128 value = _mm_add_ps(_mm_mul_ps(set(base), diffuse_scale), _mm_mul_ps(fresnel, spec_scale));
        out[c] = _mm_and_ps(valid, value);
    }
}
#endif

inline glm::vec3 MetallicRoughnessBsdf::f_local(glm::vec3 wo, glm::vec3 wi) const
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return glm::vec3(0.0f);
    const glm::vec3 h = glm::normalize(wo + wi);
    const float w = bsdf_detail::schlick_weight(glm::dot(wo, h));
    const glm::vec3 f_dielectric = f0_ + (glm::vec3(f90_) - f0_) * w;
    const float f_dielectric_max = std::max(std::max(f_dielectric.r, f_dielectric.g), f_dielectric.b);
    const glm::vec3 f_metal = base_ + (glm::vec3(1.0f) - base_) * w;
    const glm::vec3 fresnel = glm::mix(f_dielectric, f_metal, metallic_);
    const float g = 1.0f / (1.0f + lambda(wo.z) + lambda(wi.z));
    const glm::vec3 spec = fresnel * (d(h.z) * g / (4.0f * wo.z * wi.z));
    const glm::vec3 diffuse = base_ * ((1.0f - metallic_) * (1.0f - f_dielectric_max) / bsdf_detail::kPi);
    return diffuse + spec;
}

}  // namespace hbig
