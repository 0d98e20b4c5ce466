#include "render/integrator.h"

#include "render/bsdf.h"
#include "scene/light.h"

#include <algorithm>
#include <cstddef>
#include <chrono>
#include <limits>

#if defined(__x86_64__)
#include <x86intrin.h>
#endif

namespace hbig {
namespace {

constexpr int kRouletteDepth = 2;        // bounces before Russian roulette starts

float weight(glm::vec3 c) { return c.r + c.g + c.b; }

/// Veach's power heuristic (beta = 2) for the strategy with density a against b.
float power_heuristic(float a, float b)
{
    const float a2 = a * a, b2 = b * b;
    return a2 > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

/// Ray keys of a bounce's stream (Rng::ray_key) for alpha decisions: the
/// ray that finds the bounce's hit, then one per shadow ray by the light's
/// index in the light set plus 1 (the same light gets the same key whatever
/// the strategy or the list's order; other shadow rays can take indices
/// past the light set's).
constexpr std::uint64_t kPathRay = 0;
RayKey shadow_key(const Rng& rng, std::uint32_t light) { return rng.ray_key(std::uint64_t(light) + 1); }
/// Keys past any light set's: directional light k's shadow ray, the environment's.
constexpr std::uint64_t kSunRays = std::uint64_t(1) << 32, kEnvironmentRay = std::uint64_t(1) << 33;

/// The material's values at a hit, textures applied.
struct ShadingValues {
    glm::vec3 base_color, emission;
    float metallic, roughness, specular;
};

/// Texture ref sampled at the hit (its UV set and transform).
glm::vec4 sample(const Scene& scene, const TextureRef& ref, const SurfaceHit& hit)
{
    return scene.textures[std::size_t(ref.texture)].sample(ref.uv(hit.uv, hit.uv1));
}

/// The material at the hit. COLOR_0 multiplies the base colour; alpha was
/// the ray's business (an alpha-tested hit that got here is opaque).
ShadingValues shade(const Scene& scene, const SurfaceHit& hit)
{
    const Material& m = scene.materials[hit.material];
    ShadingValues v{glm::vec3(m.base_color) * glm::vec3(hit.color), m.emissive, m.metallic, m.roughness, m.specular};
    if (m.base_color_texture.valid()) v.base_color *= glm::vec3(sample(scene, m.base_color_texture, hit));
    if (m.metallic_roughness_texture.valid()) {
        const glm::vec4 t = sample(scene, m.metallic_roughness_texture, hit);
        v.roughness *= t.g;
        v.metallic *= t.b;
    }
    if (m.emissive_texture.valid()) v.emission *= glm::vec3(sample(scene, m.emissive_texture, hit));
    return v;
}

/// Blends the decals at the hit into v (DESIGN.md §6) and counts them.
DecalQuery apply_decals(const DecalSet& decals, const SurfaceHit& hit, ShadingValues& v, PathScratch& s, PathCounters& counters,
                        bool camera_hit)
{
    DecalSurface surface{v.base_color, v.roughness, v.metallic};
    const DecalQuery q = decals.apply(hit.p, hit.ng, s.decal_cells[camera_hit ? 0 : 1], s.decal_candidates, surface);
    v.base_color = surface.base_color;
    v.roughness = surface.roughness;
    v.metallic = surface.metallic;
    counters.decal_candidates += q.candidates;
    counters.decals_applied += q.applied;
    counters.decals_dropped += q.dropped;
    return q;
}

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
    const float cos_s = glm::dot(hit.ns, wi);
    if (!(glm::dot(hit.ng, wi) > 0.0f && cos_s > 0.0f)) return glm::vec3(0.0f);
    const float spot = l.spot ? spot_attenuation(l.cos_inner, l.cos_outer, -glm::dot(l.direction, wi)) : 1.0f;
    const float atten = range_attenuation(d2, l.radius) * spot;
    return bsdf.f(wo, wi) * l.intensity * (atten * cos_s);
}

void unshadowed_batch(std::span<const ShadingLight* const> lights, const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf,
                      glm::vec3* out)
{
    std::size_t k = 0;
#if defined(__SSE2__)
    for (; k + 4 <= lights.size(); k += 4) unshadowed4(lights.data() + k, hit, wo, bsdf, out + k);
#endif
    for (; k < lights.size(); ++k) out[k] = unshadowed(*lights[k], hit, wo, bsdf);
}

std::string_view light_sampling_name(LightSampling s)
{
    switch (s) {
    case LightSampling::One: return "one";
    case LightSampling::Bvh: return "bvh";
    case LightSampling::Hybrid: return "hybrid";
    case LightSampling::All: break;
    }
    return "all";
}

std::optional<LightSampling> parse_light_sampling(std::string_view name)
{
    for (LightSampling s : {LightSampling::All, LightSampling::One, LightSampling::Bvh, LightSampling::Hybrid})
        if (light_sampling_name(s) == name) return s;
    return std::nullopt;
}

Integrator::Integrator(const Scene& scene, const SceneGeometry& geometry, const SceneLookups& lookups, const IntegratorSettings& settings)
    : scene_(scene), geometry_(geometry), lookups_(lookups), settings_(settings)
{
    const bool needs_bvh = settings.light_sampling == LightSampling::Bvh || settings.light_sampling == LightSampling::Hybrid;
    if (needs_bvh && !lookups.light_bvh)
        throw Error(std::string("--light-sampling ") + std::string(light_sampling_name(settings.light_sampling)) +
                    " needs a light BVH, and the scene's lookups have none (SceneLookups::light_bvh)");
}

std::uint64_t profile_ticks()
{
#if defined(__x86_64__)
    return __rdtsc();
#else
    return std::uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
#endif
}

/// Adds the ticks from construction to destruction to *into (nothing when into is null).
class ProfileScope {
public:
    explicit ProfileScope(std::uint64_t* into) : into_(into), t0_(into ? profile_ticks() : 0) {}
    ~ProfileScope()
    {
        if (into_) *into_ += profile_ticks() - t0_;
    }
    ProfileScope(const ProfileScope&) = delete;
    ProfileScope& operator=(const ProfileScope&) = delete;

private:
    std::uint64_t* into_;
    std::uint64_t t0_;
};

bool Integrator::visible(const SurfaceHit& hit, glm::vec3 target, RayKey key, PathCounters& counters) const
{
    const ProfileScope timed(settings_.profile ? &counters.profile.shadows : nullptr);
    const glm::vec3 o = offset_ray_origin(hit, target - hit.p);
    return !geometry_.occluded(o, target - o, kShadowEnd, key);
}

void Integrator::begin_shadow_batch(PathScratch& s)
{
    s.shadow_rays.clear();
    s.shadow_lights.clear();
}

void Integrator::add_shadow_ray(const SurfaceHit& hit, glm::vec3 target, std::uint32_t light, std::uint32_t place, const Rng& rng,
                                PathScratch& s)
{
    // As visible(): the same origin, direction, end and key.
    const glm::vec3 o = offset_ray_origin(hit, target - hit.p);
    // Field by field into the batch: a ray built aside and copied in whole
    // reads back its own fresh partial stores (a store-forwarding stall a ray).
    SceneGeometry::ShadowRay& r = s.shadow_rays.emplace_back();
    r.origin = o;
    r.d = target - o;
    r.tfar = kShadowEnd;
    r.key = shadow_key(rng, light);
    s.shadow_lights.push_back(place);
}

void Integrator::trace_shadow_batch(PathScratch& s, PathCounters& counters) const
{
    counters.shadow_rays += s.shadow_rays.size();
    s.occluded.resize(s.shadow_rays.size());
    const ProfileScope timed(settings_.profile ? &counters.profile.shadows : nullptr);
    geometry_.occluded(s.shadow_rays, s.occluded.data());
}

bool Integrator::escapes(const SurfaceHit& hit, glm::vec3 w, RayKey key, PathCounters& counters) const
{
    const ProfileScope timed(settings_.profile ? &counters.profile.shadows : nullptr);
    return !geometry_.occluded(offset_ray_origin(hit, w), w, std::numeric_limits<float>::infinity(), key);
}

void Integrator::infinite_lights(const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf, Rng& rng, bool mis,
                                 PathCounters& counters, glm::vec3& sun, glm::vec3& env) const
{
    for (std::size_t k = 0; k < scene_.directional_lights.size(); ++k) {
        const DirectionalLight& l = scene_.directional_lights[k];
        const glm::vec3 wi = -l.direction;
        const float cos_s = glm::dot(hit.ns, wi);
        if (!(glm::dot(hit.ng, wi) > 0.0f && cos_s > 0.0f)) continue;
        const glm::vec3 c = bsdf.f(wo, wi) * l.irradiance * cos_s;
        if (!(weight(c) > 0.0f)) continue;
        if (settings_.shadows) {
            ++counters.shadow_rays;
            if (!escapes(hit, wi, rng.ray_key(kSunRays + k), counters)) continue;
        }
        sun += c;
    }
    const Environment* e = lookups_.environment;
    if (!e || e->black()) return;
    const float u0 = rng.uniform(), u1 = rng.uniform();
    const EnvironmentSample s = e->sample(u0, u1);
    if (!(s.pdf > 0.0f)) return;
    const float cos_s = glm::dot(hit.ns, s.wi);
    if (!(glm::dot(hit.ng, s.wi) > 0.0f && cos_s > 0.0f)) return;
    const glm::vec3 c = bsdf.f(wo, s.wi) * s.radiance * cos_s;
    if (!(weight(c) > 0.0f)) return;
    if (settings_.shadows) {
        ++counters.shadow_rays;
        if (!escapes(hit, s.wi, rng.ray_key(kEnvironmentRay), counters)) return;
    }
    const float w = mis ? power_heuristic(s.pdf, bsdf.pdf(wo, s.wi)) : 1.0f;
    env += c * (w / s.pdf);
}

glm::vec3 Integrator::direct_light(const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf, Rng& rng,
                                   PathScratch& s, PathCounters& counters, std::uint32_t& in_range) const
{
    // Unshadowed contribution of every light in the list, in ascending light
    // order. With shade_candidates the list holds lights out of range too:
    // their attenuation window is exactly 0, so they add exact zeros.
    s.contributions.resize(s.in_range.size());
    if (settings_.shade_candidates)
        for (const std::uint32_t i : s.in_range) {
            const ShadingLight& l = lookups_.lights->shading(i);
            const glm::vec3 v = l.position - hit.p;
            const float d2 = glm::dot(v, v);
            in_range += d2 < l.radius * l.radius && (!l.spot || -glm::dot(l.direction, v) >= l.cos_outer * std::sqrt(d2));
        }
    // Four lights at a time (unshadowed_batch), summed one by one in order.
    s.lights.clear();
    for (const std::uint32_t i : s.in_range) s.lights.push_back(&lookups_.lights->shading(i));
    unshadowed_batch(s.lights, hit, wo, bsdf, s.contributions.data());
    float total = 0.0f;
    for (const glm::vec3& c : s.contributions) total += weight(c);
    glm::vec3 sum(0.0f);
    if (!(total > 0.0f)) return sum;
    if (settings_.light_sampling == LightSampling::All) {
        if (!settings_.shadows) {
            for (std::size_t k = 0; k < s.in_range.size(); ++k)
                if (weight(s.contributions[k]) > 0.0f) sum += s.contributions[k];
            return sum;
        }
        // One shadow ray per light that contributes, traced as one batch.
        begin_shadow_batch(s);
        for (std::size_t k = 0; k < s.in_range.size(); ++k)
            if (weight(s.contributions[k]) > 0.0f)
                add_shadow_ray(hit, lookups_.lights->shading(s.in_range[k]).position, s.in_range[k], std::uint32_t(k), rng, s);
        trace_shadow_batch(s, counters);
        for (std::size_t j = 0; j < s.shadow_rays.size(); ++j)
            if (!s.occluded[j]) sum += s.contributions[s.shadow_lights[j]];
        return sum;
    }
    // light_samples lights, each chosen in proportion to its unshadowed contribution.
    for (int j = 0; j < settings_.light_samples; ++j) {
        const float u = rng.uniform() * total;
        float run = 0.0f;
        std::size_t chosen = s.in_range.size();
        for (std::size_t k = 0; k < s.in_range.size(); ++k) {
            const float w = weight(s.contributions[k]);
            if (w <= 0.0f) continue;
            chosen = k;
            run += w;
            if (u < run) break;
        }
        if (chosen == s.in_range.size()) continue;
        const float pmf = weight(s.contributions[chosen]) / total;
        if (settings_.shadows) ++counters.shadow_rays;
        if (!settings_.shadows || visible(hit, lookups_.lights->shading(s.in_range[chosen]).position, shadow_key(rng, s.in_range[chosen]), counters))
            sum += s.contributions[chosen] / pmf;
    }
    return sum / float(settings_.light_samples);
}

glm::vec3 Integrator::bvh_light(const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf, Rng& rng, PathScratch& scratch,
                                PathCounters& counters, std::span<const std::uint32_t> skip) const
{
    // The samples stratify one random number over [0, 1): unbiased, and
    // their descents share the nodes they pass through.
    const LightBvh& bvh = *lookups_.light_bvh;
    const std::size_t count = std::size_t(settings_.light_samples);
    scratch.strata.resize(count);
    scratch.light_choices.resize(count);
    const std::size_t found = bvh.sample_stratified(hit.p, hit.ns, rng.uniform(), count, scratch.strata.data(), scratch.light_choices.data());
    glm::vec3 sum(0.0f), last(0.0f);  // last: the previous choice's term (strata that chose one light are adjacent)
    for (std::size_t j = 0; j < found; ++j) {
        const LightChoice& choice = scratch.light_choices[j];
        if (j == 0 || choice.light != scratch.light_choices[j - 1].light) {
            last = glm::vec3(0.0f);
            if (!std::binary_search(skip.begin(), skip.end(), choice.light)) {
                const ShadingLight& l = bvh.shading(choice.light);
                last = unshadowed(l, hit, wo, bsdf);
                if (weight(last) > 0.0f && settings_.shadows) {
                    ++counters.shadow_rays;
                    if (!visible(hit, l.position, shadow_key(rng, choice.light), counters)) last = glm::vec3(0.0f);
                }
                if (!(weight(last) > 0.0f)) last = glm::vec3(0.0f);
            }
        }
        sum += last / choice.pmf;  // one light, one path: the same pmf
    }
    return sum / float(settings_.light_samples);
}

glm::vec3 Integrator::hybrid_light(const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf, Rng& rng,
                                   PathScratch& scratch, PathCounters& counters) const
{
    // Near: every light in range, with its own falloff (the BVH's record:
    // range or none), not the cutoff's window.
    const LightBvh& bvh = *lookups_.light_bvh;
    glm::vec3 near(0.0f);
    scratch.contributions.resize(scratch.in_range.size());
    scratch.lights.clear();
    for (const std::uint32_t i : scratch.in_range) scratch.lights.push_back(&bvh.shading(i));
    unshadowed_batch(scratch.lights, hit, wo, bsdf, scratch.contributions.data());
    begin_shadow_batch(scratch);
    for (std::size_t k = 0; k < scratch.in_range.size(); ++k) {
        const std::uint32_t i = scratch.in_range[k];
        const ShadingLight& l = bvh.shading(i);
        const glm::vec3 c = scratch.contributions[k];
        if (!(weight(c) > 0.0f)) continue;
        if (settings_.shadows)
            add_shadow_ray(hit, l.position, i, std::uint32_t(k), rng, scratch);
        else
            near += c;
    }
    if (settings_.shadows) {
        trace_shadow_batch(scratch, counters);
        for (std::size_t j = 0; j < scratch.shadow_rays.size(); ++j)
            if (!scratch.occluded[j]) near += scratch.contributions[scratch.shadow_lights[j]];
    }
    // Far: the BVH's draws, those in range dropped (counted above).
    return near + bvh_light(hit, wo, bsdf, rng, scratch, counters, scratch.in_range);
}

PathSample Integrator::trace(const Ray& camera_ray, const PerspectiveCamera& camera, std::uint64_t seed, std::uint64_t pixel,
                             std::uint32_t sample, PathScratch& scratch, PathCounters& counters) const
{
    const ProfileScope timed(settings_.profile ? &counters.profile.total : nullptr);
    FrameProfile* const profile = settings_.profile ? &counters.profile : nullptr;
    PathSample out;
    Ray ray = camera_ray;
    glm::vec3 beta(1.0f);
    float bsdf_pdf = 0.0f;  // density of the BSDF sample that made ray; 0 for the camera ray
    for (int depth = 0;; ++depth) {
        Rng rng(seed, pixel, sample, std::uint32_t(depth) + 1);  // stream 0 is the camera's
        SurfaceHit hit;
        bool found = false;
        {
            const ProfileScope timed_ray(profile ? &profile->rays : nullptr);
            found = geometry_.intersect(ray, hit, rng.ray_key(kPathRay));
        }
        if (!found) {
            if (const Environment* e = lookups_.environment) {
                const glm::vec3 L = e->radiance(ray.direction);
                const float w = bsdf_pdf > 0.0f ? power_heuristic(bsdf_pdf, e->pdf(ray.direction)) : 1.0f;
                out.radiance += beta * L * w;
                if (depth == 0) out.environment = L;
            }
            break;
        }
        const glm::vec3 wo = -ray.direction;
        // Shade the side the ray arrived from.
        if (glm::dot(hit.ng, wo) < 0.0f) hit.ng = -hit.ng;
        if (glm::dot(hit.ns, hit.ng) < 0.0f) hit.ns = -hit.ns;
        ShadingValues v = shade(scene_, hit);
        DecalQuery decals;
        if (lookups_.decals) {
            const ProfileScope timed_decals(profile ? &profile->decals : nullptr);
            decals = apply_decals(*lookups_.decals, hit, v, scratch, counters, depth == 0);
        }

        scratch.in_range.clear();
        std::size_t candidates = 0;
        if (lookups_.lights) {
            const ProfileScope timed_lookup(profile ? &profile->lookup : nullptr);
            candidates = settings_.shade_candidates ? lookups_.lights->candidates(hit.p, scratch.in_range)
                                                    : lookups_.lights->in_range(hit.p, scratch.candidates[depth == 0 ? 0 : 1], scratch.in_range);
        }
        const MetallicRoughnessBsdf bsdf(hit.ns, v.base_color, v.metallic, v.roughness, v.specular);
        std::uint32_t in_range = settings_.shade_candidates ? 0u : std::uint32_t(scratch.in_range.size());
        glm::vec3 direct = settings_.light_sampling == LightSampling::Hybrid ? hybrid_light(hit, wo, bsdf, rng, scratch, counters)
                           : lookups_.light_bvh                               ? bvh_light(hit, wo, bsdf, rng, scratch, counters, {})
                                                                              : direct_light(hit, wo, bsdf, rng, scratch, counters, in_range);
        glm::vec3 sun(0.0f), env(0.0f);
        if (!scene_.directional_lights.empty() || lookups_.environment)
            infinite_lights(hit, wo, bsdf, rng, depth < settings_.max_depth, counters, sun, env);
        direct += sun + env;
        ++counters.shading_points;
        counters.candidates += candidates;
        counters.in_range += in_range;
        if (depth == 0) {
            out.hit = true;
            out.albedo = v.base_color;
            out.normal = hit.ns;
            out.depth = camera.depth(hit.p);
            out.candidates = std::uint32_t(candidates);
            out.in_range = in_range;
            out.decals = decals.applied;
            out.decals_dropped = decals.dropped;
            out.sun = sun;
            out.environment = env;
        }
        out.radiance += beta * v.emission;
        out.radiance += beta * direct;
        if (depth >= settings_.max_depth) break;

        const float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
        const std::optional<BsdfSample> s = bsdf.sample(wo, u0, u1, u2);
        if (!s || glm::dot(s->wi, hit.ng) <= 0.0f) break;
        beta *= s->f * (glm::dot(s->wi, hit.ns) / s->pdf);
        bsdf_pdf = s->pdf;
        if (depth >= kRouletteDepth) {
            const float q = std::min(1.0f, std::max({beta.r, beta.g, beta.b}));
            if (!(rng.uniform() < q)) break;
            beta /= q;
        }
        if (!(weight(beta) > 0.0f)) break;
        ray = {offset_ray_origin(hit, s->wi), s->wi};
    }
    return out;
}

}  // namespace hbig
