#include "render/integrator.h"

#include "lights/light_eval.h"
#include "shading/bsdf.h"
#include "util/profile.h"

#include <algorithm>
#include <cstddef>
#include <limits>

namespace hbig {
namespace {

constexpr int kRouletteDepth = 2;        // bounces before Russian roulette starts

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
    float metallic, roughness;
    DielectricFresnel dielectric;
    /// The extensions' lobes (Material::layered; eta and the coat's normal
    /// are the trace's to set).
    bool layered = false;
    BsdfLayers layers;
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
    ShadingValues v{glm::vec3(m.base_color) * glm::vec3(hit.color), m.emissive, m.metallic, m.roughness, {}, false, {}};
    if (m.base_color_texture.valid()) v.base_color *= glm::vec3(sample(scene, m.base_color_texture, hit));
    if (m.metallic_roughness_texture.valid()) {
        const glm::vec4 t = sample(scene, m.metallic_roughness_texture, hit);
        v.roughness *= t.g;
        v.metallic *= t.b;
    }
    float specular = m.specular;
    glm::vec3 specular_color = m.specular_color;
    if (m.specular_texture.valid()) specular *= sample(scene, m.specular_texture, hit).a;
    if (m.specular_color_texture.valid()) specular_color *= glm::vec3(sample(scene, m.specular_color_texture, hit));
    if (m.specular_glossiness_texture.valid()) {
        const glm::vec4 t = sample(scene, m.specular_glossiness_texture, hit);
        specular_color *= glm::vec3(t);
        v.roughness = 1.0f - m.glossiness * t.a;
    }
    v.dielectric = DielectricFresnel::gltf(specular, specular_color, m.ior);
    if (m.emissive_texture.valid()) v.emission *= glm::vec3(sample(scene, m.emissive_texture, hit));
    if (m.layered()) {
        v.layered = true;
        BsdfLayers& l = v.layers;
        l.transmission = m.transmission;
        if (m.transmission_texture.valid()) l.transmission *= sample(scene, m.transmission_texture, hit).r;
        l.thin = !m.volume;
        l.clearcoat = m.clearcoat;
        if (m.clearcoat_texture.valid()) l.clearcoat *= sample(scene, m.clearcoat_texture, hit).r;
        l.clearcoat_roughness = m.clearcoat_roughness;
        if (m.clearcoat_roughness_texture.valid()) l.clearcoat_roughness *= sample(scene, m.clearcoat_roughness_texture, hit).g;
        l.sheen_color = m.sheen_color;
        if (m.sheen_color_texture.valid()) l.sheen_color *= glm::vec3(sample(scene, m.sheen_color_texture, hit));
        l.sheen_roughness = m.sheen_roughness;
        if (m.sheen_roughness_texture.valid()) l.sheen_roughness *= sample(scene, m.sheen_roughness_texture, hit).a;
    }
    return v;
}

/// Beer-Lambert transmittance exp(-sigma d) per channel (an infinite
/// coefficient, an opaque colour, gives 0; a zero one 1 at any distance).
glm::vec3 transmittance(glm::vec3 sigma, float d)
{
    glm::vec3 t;
    for (int k = 0; k < 3; ++k) t[k] = sigma[k] > 0.0f && d > 0.0f ? std::exp(-sigma[k] * d) : 1.0f;
    return t;
}

/// |cos| of w to the shading normal where w may light the point: on the
/// geometric normal's side (which faces wo) and the shading normal's, or
/// with both_sides (a transmitting BSDF) on the far side of both; else 0.
float lit_cosine(const SurfaceHit& hit, glm::vec3 w, bool both_sides)
{
    const float cos_s = glm::dot(hit.ns, w), cos_g = glm::dot(hit.ng, w);
    if (cos_g > 0.0f && cos_s > 0.0f) return cos_s;
    if (both_sides && cos_g < 0.0f && cos_s < 0.0f) return -cos_s;
    return 0.0f;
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


}  // namespace

Integrator::Integrator(const Scene& scene, const SceneGeometry& geometry, const ShadingSources& sources, const IntegratorSettings& settings)
    : scene_(scene), geometry_(geometry), sources_(sources), settings_(settings)
{
}

void Integrator::begin_shadow_batch(PathScratch& s)
{
    s.shadow_rays.clear();
    s.shadow_lights.clear();
}

void Integrator::add_shadow_ray(const SurfaceHit& hit, glm::vec3 target, std::uint32_t light, std::uint32_t place, const Rng& rng,
                                PathScratch& s)
{
    // Offset from the surface towards the light, ending just short of it.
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
    const bool both_sides = bsdf.transmits();
    for (std::size_t k = 0; k < scene_.directional_lights.size(); ++k) {
        const DirectionalLight& l = scene_.directional_lights[k];
        const glm::vec3 wi = -l.direction;
        const float cos_s = lit_cosine(hit, wi, both_sides);
        if (!(cos_s > 0.0f)) continue;
        const glm::vec3 c = bsdf.f(wo, wi) * l.irradiance * cos_s;
        if (!(channel_sum(c) > 0.0f)) continue;
        if (settings_.shadows) {
            ++counters.shadow_rays;
            if (!escapes(hit, wi, rng.ray_key(kSunRays + k), counters)) continue;
        }
        sun += c;
    }
    const Environment* e = sources_.environment;
    if (!e || e->black()) return;
    const float u0 = rng.uniform(), u1 = rng.uniform();
    const EnvironmentSample s = e->sample(u0, u1);
    if (!(s.pdf > 0.0f)) return;
    const float cos_s = lit_cosine(hit, s.wi, both_sides);
    if (!(cos_s > 0.0f)) return;
    const glm::vec3 c = bsdf.f(wo, s.wi) * s.radiance * cos_s;
    if (!(channel_sum(c) > 0.0f)) return;
    if (settings_.shadows) {
        ++counters.shadow_rays;
        if (!escapes(hit, s.wi, rng.ray_key(kEnvironmentRay), counters)) return;
    }
    const float w = mis ? power_heuristic(s.pdf, bsdf.pdf(wo, s.wi)) : 1.0f;
    env += c * (w / s.pdf);
}

glm::vec3 Integrator::next_event(const ShadingPoint& at, Rng& rng, PathScratch& s, PathCounters& counters, LightLookupCount& found,
                                 const glm::vec3* medium, const glm::vec3* far_medium) const
{
    LightDraws& d = s.draws;
    d.clear();
    found = sources_.lights->sample(at, rng, s.lights, d);
    if (d.empty()) return glm::vec3(0.0f);
    const std::size_t n = d.size();
    // Consecutive draws of one light are one run: one evaluation, one shadow
    // ray. Where every group takes each light once (all), the draws are the runs.
    const bool identity = std::all_of(d.groups().begin(), d.groups().end(), [](const LightDraws::Group& g) { return g.sure; });
    std::size_t runs = n;
    if (!identity) {
        s.run_records.resize(n);
        s.run_of.resize(n);
        runs = 0;
        for (std::size_t j = 0; j < n; ++j) {
            if (j == 0 || d.records()[j] != d.records()[j - 1]) s.run_records[runs++] = d.records()[j];
            s.run_of[j] = std::uint32_t(runs - 1);
        }
        s.run_records.resize(runs);
    }
    const std::vector<const ShadingLight*>& records = identity ? d.records() : s.run_records;
    // Four lights at a time (unshadowed_batch), then one batch of shadow rays
    // for the runs that contribute. A run that adds nothing (no positive
    // contribution, or occluded) is set to exact zeros: adding them changes
    // no bit of a sum that starts at +0.
    s.run_values.resize(runs);
    unshadowed_batch(records, at.hit, at.wo, at.bsdf, s.run_values.data());
    if (medium || far_medium) {
        // Absorbing volumes: a light on wo's side is seen through the one the
        // path is in, one beyond a transmitting surface through the one there.
        for (std::size_t r = 0; r < runs; ++r) {
            const glm::vec3 v = records[r]->position - at.hit.p;
            const glm::vec3* through = glm::dot(v, at.hit.ng) > 0.0f ? medium : far_medium;
            if (through) s.run_values[r] *= transmittance(*through, glm::length(v));
        }
    }
    if (settings_.shadows) {
        begin_shadow_batch(s);
        for (std::size_t r = 0; r < runs; ++r) {
            if (channel_sum(s.run_values[r]) > 0.0f)
                add_shadow_ray(at.hit, records[r]->position, records[r]->light, std::uint32_t(r), rng, s);
            else
                s.run_values[r] = glm::vec3(0.0f);
        }
        if (!s.shadow_rays.empty()) trace_shadow_batch(s, counters);
        for (std::size_t j = 0; j < s.shadow_rays.size(); ++j)
            if (s.occluded[j]) s.run_values[s.shadow_lights[j]] = glm::vec3(0.0f);
    } else {
        for (std::size_t r = 0; r < runs; ++r)
            if (!(channel_sum(s.run_values[r]) > 0.0f)) s.run_values[r] = glm::vec3(0.0f);
    }
    // Each group's sum of f / pmf over its draws, divided by its samples (a
    // group of lights taken for sure is neither: the same bits).
    glm::vec3 total(0.0f);
    std::size_t j = 0;
    for (const LightDraws::Group& g : d.groups()) {
        glm::vec3 sum(0.0f);
        if (g.sure) {
            for (; j < g.end; ++j) sum += s.run_values[identity ? j : s.run_of[j]];
            total += sum;
            continue;
        }
        for (; j < g.end; ++j) sum += s.run_values[identity ? j : s.run_of[j]] / d.pmf(j);
        total += sum / float(g.samples);
    }
    return total;
}

PathSample Integrator::trace(const Ray& camera_ray, const PerspectiveCamera& camera, const PathKey& key, PathScratch& scratch,
                             PathCounters& counters) const
{
    const ProfileScope timed(settings_.profile ? &counters.profile.total : nullptr);
    FrameProfile* const profile = settings_.profile ? &counters.profile : nullptr;
    PathSample out;
    Ray ray = camera_ray;
    glm::vec3 beta(1.0f);
    float bsdf_pdf = 0.0f;  // density of the BSDF sample that made ray; 0 for the camera ray
    // The absorbing volume the ray travels in (KHR_materials_volume), or null:
    // one at a time (a volume inside another is left for the outer one).
    const glm::vec3* medium = nullptr;
    for (int depth = 0;; ++depth) {
        Rng rng(key.seed, key.pixel, key.sample, std::uint32_t(depth) + 1);  // stream 0 is the camera's
        SurfaceHit hit;
        bool found = false;
        {
            const ProfileScope timed_ray(profile ? &profile->rays : nullptr);
            found = geometry_.intersect(ray, hit, rng.ray_key(kPathRay));
        }
        if (medium) {
            // Beer-Lambert along the segment (none reaches the environment).
            beta *= found ? transmittance(*medium, hit.t) : glm::vec3(0.0f);
            if (!(channel_sum(beta) > 0.0f)) break;
        }
        if (!found) {
            if (const Environment* e = sources_.environment) {
                const glm::vec3 L = e->radiance(ray.direction);
                const float w = bsdf_pdf > 0.0f ? power_heuristic(bsdf_pdf, e->pdf(ray.direction)) : 1.0f;
                out.radiance += beta * L * w;
                if (depth == 0) out.environment = L;
            }
            break;
        }
        const glm::vec3 wo = -ray.direction;
        // Shade the side the ray arrived from (front: the counter-clockwise one, a volume's outside).
        const bool front = glm::dot(hit.ng, wo) >= 0.0f;
        if (!front) hit.ng = -hit.ng;
        if (glm::dot(hit.ns, hit.ng) < 0.0f) hit.ns = -hit.ns;
        if (glm::dot(hit.nc, hit.ng) < 0.0f) hit.nc = -hit.nc;
        ShadingValues v = shade(scene_, hit);
        DecalQuery decals;
        if (sources_.decals) {
            const ProfileScope timed_decals(profile ? &profile->decals : nullptr);
            decals = apply_decals(*sources_.decals, hit, v, scratch, counters, depth == 0);
        }

        if (scene_.materials[hit.material].unlit) {
            // KHR_materials_unlit: the camera sees the base colour as is;
            // every other ray only its emission. It lights nothing: the path ends.
            if (depth == 0) {
                out.hit = true;
                out.albedo = v.base_color;
                out.normal = hit.ns;
                out.depth = camera.depth(hit.p);
                out.decals = decals.applied;
                out.decals_dropped = decals.dropped;
                out.radiance += v.base_color;
            }
            out.radiance += beta * v.emission;
            break;
        }
        const Material& material = scene_.materials[hit.material];
        if (v.layered) {
            // ior 0 is the specular-glossiness conversion's F0 of 1, not an
            // index to refract with: such glass refracts at glTF's 1.5.
            const float ior = material.ior >= 1.0f ? material.ior : 1.5f;
            v.layers.eta = front ? ior : 1.0f / ior;
            v.layers.clearcoat_normal = hit.nc;
            // The coat lies over the emission (KHR_materials_clearcoat).
            if (v.layers.clearcoat > 0.0f)
                v.emission *= 1.0f - v.layers.clearcoat * (0.04f + 0.96f * bsdf_detail::schlick_weight(std::fabs(glm::dot(hit.nc, wo))));
        }
        const MetallicRoughnessBsdf bsdf(hit.ns, v.base_color, v.metallic, v.roughness, v.dielectric, v.layered ? &v.layers : nullptr);
        LightLookupCount looked_up;
        glm::vec3 direct(0.0f);
        // Nothing but smooth glass: no light can be sampled through it.
        const bool lit = !bsdf.delta_only();
        if (sources_.lights && lit) {
            const ShadingPoint at{hit, wo, bsdf, depth == 0, profile ? &profile->lookup : nullptr, key.pixel, key.pass};
            // Beyond a transmitting surface: the volume it bounds when the
            // path is outside it, none when leaving it, else the path's own.
            const glm::vec3* far = !bsdf.transmits() ? nullptr
                                   : material.volume ? (front && channel_sum(material.attenuation) > 0.0f ? &material.attenuation : nullptr)
                                                     : medium;
            direct = next_event(at, rng, scratch, counters, looked_up, medium, far);
        }
        const std::size_t candidates = looked_up.candidates;
        const std::uint32_t in_range = looked_up.in_range;
        glm::vec3 sun(0.0f), env(0.0f);
        if (lit && (!scene_.directional_lights.empty() || sources_.environment))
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
        if (!s) break;
        const float cos_s = lit_cosine(hit, s->wi, bsdf.transmits());
        if (!(cos_s > 0.0f)) break;
        // A specular bounce (smooth glass) has no density: what it finds is
        // taken unweighted, as a camera ray's is.
        beta *= s->delta ? s->weight : s->f * (cos_s / s->pdf);
        bsdf_pdf = s->delta ? 0.0f : s->pdf;
        // Through a volume's surface: into it from the front, out of it from the back.
        if (material.volume && glm::dot(s->wi, hit.ng) < 0.0f) medium = front ? &material.attenuation : nullptr;
        if (medium && !(channel_sum(*medium) > 0.0f)) medium = nullptr;
        if (depth >= kRouletteDepth) {
            const float q = std::min(1.0f, std::max({beta.r, beta.g, beta.b}));
            if (!(rng.uniform() < q)) break;
            beta /= q;
        }
        if (!(channel_sum(beta) > 0.0f)) break;
        ray = {offset_ray_origin(hit, s->wi), s->wi};
    }
    return out;
}

}  // namespace hbig
