#include "lights/light_eval.h"

#include "lights/light.h"

#include <cstddef>

#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif

namespace hbig {
namespace {

#if defined(__SSE2__)
static_assert(offsetof(ShadingLight, radius) == 12 && offsetof(ShadingLight, cos_outer) == 28 && offsetof(ShadingLight, cos_inner) == 44,
              "unshadowed4 reads a ShadingLight as three rows of four floats");

/// unshadowed for four lights at once, lane for lane bit-identical to it
/// (the same operations in the same order, the early returns as masks).
void unshadowed4(const ShadingLight* const lights[4], const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf,
                 glm::vec3 out[4])
{
    using namespace bsdf_detail;
    // Three rows of each record, transposed: position and radius,
    // intensity and cos_outer, direction and cos_inner.
    __m128 rows[3][4];
    for (int r = 0; r < 3; ++r) {
        for (int j = 0; j < 4; ++j) rows[r][j] = _mm_load_ps(reinterpret_cast<const float*>(lights[j]) + 4 * r);
        _MM_TRANSPOSE4_PS(rows[r][0], rows[r][1], rows[r][2], rows[r][3]);
    }
    const auto set = [](float x) { return _mm_set1_ps(x); };
    const __m128 zero = _mm_setzero_ps();
    const __m128 vx = _mm_sub_ps(rows[0][0], set(hit.p.x)), vy = _mm_sub_ps(rows[0][1], set(hit.p.y)),
                 vz = _mm_sub_ps(rows[0][2], set(hit.p.z));
    const __m128 radius = rows[0][3], cos_outer = rows[1][3], cos_inner = rows[2][3];
    const __m128 d2 = dot3(vx, vy, vz, vx, vy, vz);
    const __m128 len = _mm_sqrt_ps(d2);
    __m128 wi[3] = {_mm_div_ps(vx, len), _mm_div_ps(vy, len), _mm_div_ps(vz, len)};
    const __m128 cos_s = dot3(set(hit.ns.x), set(hit.ns.y), set(hit.ns.z), wi[0], wi[1], wi[2]);
    const __m128 cos_g = dot3(set(hit.ng.x), set(hit.ng.y), set(hit.ng.z), wi[0], wi[1], wi[2]);
    const __m128 valid = _mm_and_ps(_mm_cmpgt_ps(d2, zero), _mm_and_ps(_mm_cmpgt_ps(cos_g, zero), _mm_cmpgt_ps(cos_s, zero)));
    // spot_attenuation(cos_inner, cos_outer, -dot(direction, wi)), 1 for point lights.
    const __m128 cos_angle = _mm_xor_ps(set(-0.0f), dot3(rows[2][0], rows[2][1], rows[2][2], wi[0], wi[1], wi[2]));  // negated: the sign bit
    const __m128 scale = _mm_div_ps(set(1.0f), max_of(set(0.001f), _mm_sub_ps(cos_inner, cos_outer)));
    const __m128 t = clamp01(_mm_mul_ps(_mm_sub_ps(cos_angle, cos_outer), scale));
    const __m128 is_spot = _mm_castsi128_ps(_mm_set_epi32(lights[3]->spot ? -1 : 0, lights[2]->spot ? -1 : 0, lights[1]->spot ? -1 : 0,
                                                          lights[0]->spot ? -1 : 0));
    const __m128 spot = select(is_spot, _mm_mul_ps(t, t), set(1.0f));
    // range_attenuation(d2, radius) * spot.
    const __m128 q = _mm_div_ps(d2, _mm_mul_ps(radius, radius));
    const __m128 window = clamp01(_mm_sub_ps(set(1.0f), _mm_mul_ps(q, q)));
    const __m128 atten = _mm_mul_ps(_mm_div_ps(window, d2), spot);
    __m128 f[3];
    bsdf.f4(wo, wi, f);
    const __m128 s = _mm_mul_ps(atten, cos_s);
    alignas(16) float c[3][4];
    for (int k = 0; k < 3; ++k) _mm_store_ps(c[k], _mm_and_ps(valid, _mm_mul_ps(_mm_mul_ps(f[k], rows[1][k]), s)));
    for (int j = 0; j < 4; ++j) out[j] = {c[0][j], c[1][j], c[2][j]};
}
#endif

}  // namespace

glm::vec3 unshadowed(const ShadingLight& l, const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf)
{
    const glm::vec3 v = l.position - hit.p;
    const float d2 = glm::dot(v, v);
    if (!(d2 > 0.0f)) return glm::vec3(0.0f);
    const glm::vec3 wi = v / std::sqrt(d2);
    float cos_s = glm::dot(hit.ns, wi);
    const float cos_g = glm::dot(hit.ng, wi);
    if (!(cos_g > 0.0f && cos_s > 0.0f)) {
        // A transmitting BSDF is lit from beyond its surface too.
        if (!(bsdf.transmits() && cos_g < 0.0f && cos_s < 0.0f)) return glm::vec3(0.0f);
        cos_s = -cos_s;
    }
    const float spot = l.spot ? spot_attenuation(l.cos_inner, l.cos_outer, -glm::dot(l.direction, wi)) : 1.0f;
    const float atten = range_attenuation(d2, l.radius) * spot;
    return bsdf.f(wo, wi) * l.intensity * (atten * cos_s);
}

void unshadowed_batch(std::span<const ShadingLight* const> lights, const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf,
                      glm::vec3* out)
{
    std::size_t k = 0;
#if defined(__SSE2__)
    // The extensions' lobes are evaluated one light at a time.
    if (!bsdf.layered())
        for (; k + 4 <= lights.size(); k += 4) unshadowed4(lights.data() + k, hit, wo, bsdf, out + k);
#endif
    for (; k < lights.size(); ++k) out[k] = unshadowed(*lights[k], hit, wo, bsdf);
}

}  // namespace hbig
