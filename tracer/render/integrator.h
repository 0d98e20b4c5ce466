// render/integrator.h - unidirectional path tracing with next-event
// estimation (DESIGN.md §7).
//
// At every hit: emission (unweighted: emissive surfaces are only found by
// BSDF sampling), then next-event estimation to punctual lights through the
// render's light sampler (lights/light_sampler.h): its draws are evaluated
// four at a time (lights/light_eval.h), their shadow rays traced as one
// batch, a shadow ray only for a draw with a non-zero contribution.
// max_depth 0 is direct light at the first hit only. Russian roulette from
// the third bounce on.
//
// Directional lights and the environment are never lookup entries: at every
// hit each directional light gets one shadow ray and the environment one
// importance-sampled direction, weighted by the power heuristic against
// BSDF sampling; a BSDF-sampled ray that leaves the scene adds the
// environment with the matching weight (a camera ray that misses sees it
// unweighted). At the last bounce (depth = max_depth) no BSDF ray follows,
// so the environment's sample has weight 1 there.
#pragma once

#include "decal/decal_set.h"
#include "lights/light_sampler.h"
#include "render/camera.h"
#include "render/environment.h"
#include "render/scene_geometry.h"
#include "shading/rng.h"

#include <cstdint>
#include <vector>

namespace hbig {

/// Shadow rays end at this fraction of the way to the light (just short of it).
inline constexpr float kShadowEnd = 1.0f - 1e-4f;

/// What the integrator consults at every hit besides the geometry;
/// nullptr: none (no query, no light of that kind).
struct ShadingSources {
    const LightSampler* lights = nullptr;  ///< the punctual lights' sampler
    const DecalSet* decals = nullptr;
    const Environment* environment = nullptr;  ///< the environment light; nullptr: black
};

struct IntegratorSettings {
    int max_depth = 5;
    /// false: no shadow rays, every light counts as visible (--shadows off,
    /// the paper's forward-rasterizer multi-view case).
    bool shadows = true;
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
    PathCounters& operator+=(const PathCounters& o)
    {
        shading_points += o.shading_points;
        candidates += o.candidates;
        in_range += o.in_range;
        shadow_rays += o.shadow_rays;
        decal_candidates += o.decal_candidates;
        decals_applied += o.decals_applied;
        decals_dropped += o.decals_dropped;
        lookups_reused += o.lookups_reused;
        profile += o.profile;
        return *this;
    }
};

/// Which camera sample a path is: its random streams' key (Rng's seed,
/// pixel, sample) and its pass's light-sampler state (null but for a
/// per-pass sampler: LightSampler::make_pass).
struct PathKey {
    std::uint64_t seed = 0;
    std::uint64_t pixel = 0;
    std::uint32_t sample = 0;
    const LightPass* pass = nullptr;
};

/// Per-thread scratch space, reused across samples.
struct PathScratch {
    LightScratch lights;  ///< the light sampler's
    LightDraws draws;     ///< its draws at the current point
    /// Runs of draws of one light: each run's record and each draw's run;
    /// the runs' unshadowed contributions (zero where unseen).
    std::vector<const ShadingLight*> run_records;
    std::vector<std::uint32_t> run_of;
    std::vector<glm::vec3> run_values;
    CandidateCache decal_cells[2];  ///< the decal lookup's, as LightScratch::candidates
    std::vector<std::uint32_t> decal_candidates;  ///< the decals that apply at a point
    std::vector<SceneGeometry::ShadowRay> shadow_rays;  ///< a point's shadow rays, traced as one batch
    std::vector<std::uint32_t> shadow_lights;           ///< each one's run
    std::vector<std::uint8_t> occluded;                 ///< and its answer
};

class Integrator {
public:
    Integrator(const Scene& scene, const SceneGeometry& geometry, const ShadingSources& sources, const IntegratorSettings& settings);
    /// Traces one camera ray; rng streams are keyed by key's (seed, pixel, sample).
    PathSample trace(const Ray& camera_ray, const PerspectiveCamera& camera, const PathKey& key, PathScratch& scratch,
                     PathCounters& counters) const;

private:
    /// Next-event estimation at a point to the light sampler's draws (the
    /// sum of lights/light_sampler.h); found: what its lookup found.
    /// medium: the absorbing volume's coefficient where the point is inside
    /// one (else null), for lights on wo's side; far_medium: the one lights
    /// beyond a transmitting surface are seen through.
    glm::vec3 next_event(const ShadingPoint& at, Rng& rng, PathScratch& scratch, PathCounters& counters, LightLookupCount& found,
                         const glm::vec3* medium, const glm::vec3* far_medium) const;
    /// NEE at a hit to the directional lights (into sun) and the environment
    /// (into env); mis: weight the environment's sample against BSDF sampling.
    void infinite_lights(const SurfaceHit& hit, glm::vec3 wo, const class MetallicRoughnessBsdf& bsdf, Rng& rng, bool mis,
                         PathCounters& counters, glm::vec3& sun, glm::vec3& env) const;
    /// A batch of shadow rays in scratch (shadow_rays, shadow_lights,
    /// occluded): emptied; one more, from the hit to target (light's key,
    /// place: what the caller reads back in shadow_lights); all traced at
    /// once into occluded and counted.
    static void begin_shadow_batch(PathScratch& scratch);
    static void add_shadow_ray(const SurfaceHit& hit, glm::vec3 target, std::uint32_t light, std::uint32_t place, const Rng& rng,
                               PathScratch& scratch);
    void trace_shadow_batch(PathScratch& scratch, PathCounters& counters) const;
    /// True when a ray from the hit along the unit direction w leaves the scene.
    bool escapes(const SurfaceHit& hit, glm::vec3 w, RayKey key, PathCounters& counters) const;

    const Scene& scene_;
    const SceneGeometry& geometry_;
    ShadingSources sources_;
    IntegratorSettings settings_;
};

}  // namespace hbig
