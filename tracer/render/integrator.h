// render/integrator.h - unidirectional path tracing with next-event
// estimation to punctual lights in range (DESIGN.md §7).
//
// At every hit: emission (unweighted: emissive surfaces are only found by
// BSDF sampling), then NEE to every light in range (LightSampling::All, the
// paper's method) or to one light chosen in proportion to its estimated
// unshadowed contribution (LightSampling::One), or to lights drawn from the
// light BVH (LightSampling::Bvh, render/light_bvh.h: every light, lights
// without range uncut), a shadow ray only for a light
// in range with a non-zero contribution. Attenuation clamp(1-(d/r)^4,0,1)/d^2
// times the spot falloff. max_depth 0 is direct light at the first hit only.
// Russian roulette from the third bounce on.
//
// Directional lights and the environment are never lookup entries: at every
// hit, in both light-sampling modes, each directional light gets one shadow
// ray and the environment one importance-sampled direction, weighted by the
// power heuristic against BSDF sampling; a BSDF-sampled ray that leaves the
// scene adds the environment with the matching weight (a camera ray that
// misses sees it unweighted). At the last bounce (depth = max_depth) no BSDF
// ray follows, so the environment's sample has weight 1 there.
#pragma once

#include "decal/decal_set.h"
#include "render/environment.h"
#include "render/camera.h"
#include "render/light_bvh.h"
#include "render/light_set.h"
#include "render/rng.h"
#include "render/scene_geometry.h"

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace hbig {

/// Shadow rays end at this fraction of the way to the light (just short of it).
inline constexpr float kShadowEnd = 1.0f - 1e-4f;

/// Hybrid: every light the lookup finds in range exactly, as All but
/// without the cutoff's window (the light's own falloff), plus
/// light_samples drawn from the light BVH for the lights beyond it (a draw
/// of a light in range adds nothing: it was counted); unbiased for lights
/// without range.
enum class LightSampling { All, One, Bvh, Hybrid };
/// "all", "one", "bvh", "hybrid" (--light-sampling).
std::string_view light_sampling_name(LightSampling s);
/// The mode a --light-sampling name gives; none for an unknown name.
std::optional<LightSampling> parse_light_sampling(std::string_view name);

/// What the integrator looks up at every hit, lights and decals alike;
/// nullptr: none (no query).
struct SceneLookups {
    const LightSet* lights = nullptr;
    const DecalSet* decals = nullptr;
    /// LightSampling::Bvh's sampler (lights is then null).
    const LightBvh* light_bvh = nullptr;
    /// The environment light, sampled at every hit (not a lookup structure,
    /// carried with them); nullptr: black.
    const Environment* environment = nullptr;
};

struct IntegratorSettings {
    int max_depth = 5;
    LightSampling light_sampling = LightSampling::All;
    /// Lights drawn per shading point by LightSampling::One and Bvh (each
    /// weighted 1/N); All takes only 1.
    int light_samples = 1;
    /// false: no shadow rays, every light counts as visible (--shadows off,
    /// the paper's forward-rasterizer multi-view case).
    bool shadows = true;
    /// true: next-event estimation evaluates every candidate the lookup
    /// returns, not only the lights in range (--shade-candidates); a light out
    /// of range contributes exactly zero, so the image is the same and only
    /// the time shows the lookup's false positives.
    bool shade_candidates = false;
    /// true: time the parts of every path (FrameProfile), at the cost of a
    /// time-stamp read around each part (--profile).
    bool profile = false;
};

/// Where a frame's path tracing time went, in time-stamp ticks summed over
/// every thread (IntegratorSettings::profile). Shares of `total` are what
/// compare; `shading()` is the rest: materials, the BSDF, each light's
/// unshadowed term, sampling, and the timing's own cost.
struct FrameProfile {
    std::uint64_t total = 0;    ///< Integrator::trace, whole
    std::uint64_t rays = 0;     ///< camera and bounce rays (closest hit)
    std::uint64_t lookup = 0;   ///< the light lookup: candidates and the in-range test
    std::uint64_t decals = 0;   ///< the decal lookup and blending
    std::uint64_t shadows = 0;  ///< shadow rays (occlusion)
    std::uint64_t shading() const
    {
        const std::uint64_t parts = rays + lookup + decals + shadows;
        return total > parts ? total - parts : 0;
    }
    FrameProfile& operator+=(const FrameProfile& o)
    {
        total += o.total;
        rays += o.rays;
        lookup += o.lookup;
        decals += o.decals;
        shadows += o.shadows;
        return *this;
    }
};

/// A time stamp for FrameProfile: the CPU's time-stamp counter on x86-64,
/// else steady_clock's nanoseconds.
std::uint64_t profile_ticks();

class MetallicRoughnessBsdf;

/// A punctual light's unshadowed contribution at a hit (normals facing
/// wo): its intensity times the range window (none for an infinite
/// radius), the spot falloff, the BSDF and the cosine; zero behind the
/// surface.
glm::vec3 unshadowed(const ShadingLight& l, const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf);
/// unshadowed for every light, into out: four lights at a time in SSE2
/// lanes where the build targets SSE2 (every x86-64 build; elsewhere one
/// by one), each lane bit-identical to unshadowed (the same operations in
/// the same order; the early returns as masks).
void unshadowed_batch(std::span<const ShadingLight* const> lights, const SurfaceHit& hit, glm::vec3 wo, const MetallicRoughnessBsdf& bsdf,
                      glm::vec3* out);

/// What one camera sample found.
struct PathSample {
    glm::vec3 radiance{0.0f};
    bool hit = false;
    glm::vec3 albedo{0.0f}, normal{0.0f};  ///< first hit
    float depth = 0;                       ///< first hit's camera depth
    std::uint32_t candidates = 0, in_range = 0;  ///< at the first hit
    std::uint32_t decals = 0, decals_dropped = 0;  ///< at the first hit: decals applied, dropped by a lossy lookup
    /// The first hit's direct light from directional lights, and from the
    /// environment (or the environment itself when the camera ray misses).
    glm::vec3 sun{0.0f}, environment{0.0f};
};

/// Counters summed over samples (order-independent integers).
struct PathCounters {
    std::uint64_t shading_points = 0, candidates = 0, in_range = 0, shadow_rays = 0;
    std::uint64_t decal_candidates = 0, decals_applied = 0, decals_dropped = 0;
    /// Light lookups answered by the previous point's candidates (same cell).
    std::uint64_t lookups_reused = 0;
    FrameProfile profile;  ///< with IntegratorSettings::profile
};

/// Per-thread scratch space, reused across samples.
struct PathScratch {
    /// The light lookup's candidates, kept for the next point of their cell:
    /// one for camera hits (neighbouring pixels' hits share cells), one for
    /// the bounces (which would otherwise evict them every path).
    CandidateCache candidates[2];
    std::vector<std::uint32_t> in_range;
    CandidateCache decal_cells[2];  ///< the decal lookup's, as candidates[]
    std::vector<std::uint32_t> decal_candidates;  ///< the decals that apply at a point
    std::vector<glm::vec3> contributions;
    std::vector<const ShadingLight*> lights;  ///< the records unshadowed_batch reads (the light set's, or the light BVH's)
    std::vector<SceneGeometry::ShadowRay> shadow_rays;  ///< a point's shadow rays, traced as one batch
    std::vector<std::uint32_t> shadow_lights;           ///< each one's place in in_range
    std::vector<std::uint8_t> occluded;                 ///< and its answer
    std::vector<float> strata;              ///< the light BVH's stratified numbers
    std::vector<LightChoice> light_choices;  ///< and what they chose
};

class Integrator {
public:
    /// Throws Error when the settings ask for bvh or hybrid light sampling
    /// and lookups has no light BVH (it would be dereferenced at the first hit).
    Integrator(const Scene& scene, const SceneGeometry& geometry, const SceneLookups& lookups, const IntegratorSettings& settings);
    /// Traces one camera ray; rng streams are keyed by (seed, pixel, sample).
    PathSample trace(const Ray& camera_ray, const PerspectiveCamera& camera, std::uint64_t seed, std::uint64_t pixel,
                     std::uint32_t sample, PathScratch& scratch, PathCounters& counters) const;

private:
    /// NEE at a hit (normals already facing wo) to the lights in
    /// scratch.in_range (ascending). Returns the radiance; counts the lights
    /// in range among them into in_range (only for shade_candidates, where
    /// the list holds every candidate).
    glm::vec3 direct_light(const SurfaceHit& hit, glm::vec3 wo, const class MetallicRoughnessBsdf& bsdf, Rng& rng,
                           PathScratch& scratch, PathCounters& counters, std::uint32_t& in_range) const;
    /// NEE at a hit to settings_.light_samples lights drawn from the light
    /// BVH; a draw of a light in skip (ascending) adds nothing.
    glm::vec3 bvh_light(const SurfaceHit& hit, glm::vec3 wo, const class MetallicRoughnessBsdf& bsdf, Rng& rng, PathScratch& scratch,
                        PathCounters& counters, std::span<const std::uint32_t> skip) const;
    /// NEE at a hit as LightSampling::Hybrid: scratch.in_range (ascending)
    /// exactly, the BVH's draws beyond it.
    glm::vec3 hybrid_light(const SurfaceHit& hit, glm::vec3 wo, const class MetallicRoughnessBsdf& bsdf, Rng& rng,
                           PathScratch& scratch, PathCounters& counters) const;
    /// NEE at a hit to the directional lights (into sun) and the environment
    /// (into env); mis: weight the environment's sample against BSDF sampling.
    void infinite_lights(const SurfaceHit& hit, glm::vec3 wo, const class MetallicRoughnessBsdf& bsdf, Rng& rng, bool mis,
                         PathCounters& counters, glm::vec3& sun, glm::vec3& env) const;
    /// No occluder between the hit and target; alpha decisions keyed by key.
    bool visible(const SurfaceHit& hit, glm::vec3 target, RayKey key, PathCounters& counters) const;
    /// A batch of shadow rays in scratch (shadow_rays, shadow_lights,
    /// occluded): emptied; one more, from the hit to target (light's key,
    /// place: what the caller reads back in shadow_lights); all traced at
    /// once into occluded and counted (the answers visible() gives one by one).
    static void begin_shadow_batch(PathScratch& scratch);
    static void add_shadow_ray(const SurfaceHit& hit, glm::vec3 target, std::uint32_t light, std::uint32_t place, const Rng& rng,
                               PathScratch& scratch);
    void trace_shadow_batch(PathScratch& scratch, PathCounters& counters) const;
    /// True when a ray from the hit along the unit direction w leaves the scene.
    bool escapes(const SurfaceHit& hit, glm::vec3 w, RayKey key, PathCounters& counters) const;

    const Scene& scene_;
    const SceneGeometry& geometry_;
    SceneLookups lookups_;
    IntegratorSettings settings_;
};

}  // namespace hbig
