// render/session.h - the tracer's one entry point (DESIGN.md §2): a
// RenderJob in, a RenderResult out. The CLI, the benchmarks and the tests
// all render through it; none of them wires loader, Embree scene, light
// set, decal set and integrator by hand.
//
//   load the scene (or take one loaded before) -> its Embree BVH ->
//   entry sets: lights, decals (lookup/entry_set.h) -> lookup builds ->
//   the integrator over every view -> RenderResult (image, AOVs, counters,
//   phase times, lookup statistics); output/ writes it (EXR, --stats JSON).
#pragma once

#include "decal/decal_set.h"
#include "embree/embree.h"
#include "lights/light.h"
#include "lights/sampler_registry.h"
#include "render/camera.h"
#include "render/environment.h"
#include "render/image.h"
#include "render/integrator.h"
#include "render/job.h"
#include "render/renderer.h"
#include "render/scene_geometry.h"
#include "scene/scene.h"

#include <hbig/stopwatch.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hbig {

/// A scene loaded once with its Embree BVH, for any number of renders.
class PreparedScene {
public:
    /// Loads file as reading says (throws SceneError) and builds its BVH with threads (0: all cores).
    static std::shared_ptr<const PreparedScene> load(const std::filesystem::path& file, unsigned threads = 0,
                                                     const SceneReading& reading = {});
    /// Takes a scene made in memory.
    PreparedScene(Scene scene, unsigned threads = 0);
    PreparedScene(const PreparedScene&) = delete;
    PreparedScene& operator=(const PreparedScene&) = delete;

    const Scene& scene() const { return scene_; }
    const SceneGeometry& geometry() const { return *geometry_; }
    double load_ms() const { return load_ms_; }  ///< 0 for a scene made in memory
    double bvh_ms() const { return bvh_ms_; }

    /// What update() did to the Embree scene.
    struct Update {
        std::size_t meshes_moved = 0;  ///< meshes whose vertices changed (their buffers updated in place)
        bool rebuilt = false;          ///< the topology changed: a new Embree scene
        double ms = 0;
    };
    /// Takes next, a pose of the same file (a sequence's next frame), as the
    /// scene: with the same meshes and triangles, only the vertex buffers of
    /// meshes that moved are rewritten and the BVH recommitted (nothing at
    /// all when none moved: lights, cameras and decals are not in it); else
    /// the Embree scene is built anew. keep_geometry: next was posed
    /// without meshes (GltfScene::scene_at, a pose that moves none): the
    /// meshes and bounds stay, and so does the Embree scene. Not while a
    /// render reads it.
    Update update(Scene next, bool keep_geometry = false);

private:
    PreparedScene(Scene scene, unsigned threads, double load_ms);

    Scene scene_;
    Stopwatch bvh_clock_;  ///< started before the device and geometry_ are made
    EmbreeDevice device_;
    std::unique_ptr<SceneGeometry> geometry_;
    double load_ms_ = 0, bvh_ms_ = 0;
};

/// What one entry set (lights or decals) cost and holds.
struct EntryReport {
    std::string strategy = "none";  ///< the spec, "none" when the scene has none of these items
    std::size_t entries = 0, culled = 0;
    double prepare_ms = 0;    ///< culling, cutting, ordering: the same for every strategy (the whole set: PhaseTimes)
    double structure_ms = 0;  ///< the lookup structure alone
    std::optional<LookupStats> stats;  ///< the structure's; none when nothing was built
};

/// Wall times of a render's phases, in milliseconds (lights, decals: the
/// whole entry set, preparation and structure).
struct PhaseTimes {
    double load = 0;  ///< the scene, and the environment image
    double bvh = 0, lights = 0, decals = 0, render = 0, total = 0;
    /// CPU time of the render phase, every thread's (getrusage of the
    /// process: user and system), where `render` is its wall time.
    double render_cpu = 0;
};

struct RenderResult {
    RenderImage image;  ///< beauty and AOVs of the window
    RenderCounters counters;
    PhaseTimes times;
    /// lights: the light sampler's lookup, or its light BVH ("light-bvh").
    EntryReport lights, decals;
    std::string light_sampling;  ///< the light sampler's name
    int light_samples = 1;       ///< its draws per point (--light-samples, or the sampler's default)
    float light_cutoff = 0;      ///< --light-cutoff, or the sampler's default (for samplers with a lookup)
    /// The estimator converges to the physically correct image (DESIGN.md
    /// §7): its sampler is unbiased for the scene's lights (or they all have
    /// a range, or there is no cutoff), shadows are traced and decals are
    /// looked up exactly. bias says why not (empty when unbiased).
    bool unbiased = true;
    std::string bias;
    std::string scene;   ///< the scene's source
    LightUnits light_units = LightUnits::Photometric;  ///< how the scene's light intensities were read
    std::string camera;  ///< the chosen camera's name
    /// Of the unshifted camera on one view's frame (EXR worldToCamera, worldToNDC).
    glm::mat4 world_to_camera{1.0f}, world_to_ndc{1.0f};
    std::size_t triangles = 0, lights_in_scene = 0, decals_in_scene = 0;
    std::size_t directional_lights = 0;
    std::string environment;  ///< Environment::description(); empty: none
    /// The scene loader's, and one when nothing in the scene emits light.
    std::vector<std::string> warnings;
    /// n per shading point (0 without shading points).
    double per_shading_point(std::uint64_t n) const;
};

/// The entry sets of a render, built from a scene by a job's choice: the
/// light sampler (with the light set and or light BVH it needs), and the
/// decal set, null for a scene without decals (no structure, no query).
struct EntrySets {
    std::unique_ptr<LightSampler> lights;
    std::unique_ptr<DecalSet> decals;
    double lights_ms = 0, decals_ms = 0;  ///< lights: the sampler's builds, all of them
    /// The last rebuild_entry_sets rebuilt the light sampler into its memory
    /// (LightSampler::update) rather than making a new one.
    bool lights_in_place = false;
    ShadingSources sources() const { return {lights.get(), decals.get(), nullptr}; }
};

/// The light-strategy name of a render whose sampler has no lookup, only a
/// light BVH (EntryReport::strategy).
inline constexpr const char* kLightBvhName = "light-bvh";

/// Throws Error for a job that cannot render: a strategy that is unknown
/// or does not serve its items, a frame or window out of range (messages
/// name the hbig render options: --views, --res, --view-offset); RunError
/// when the window's image would not fit in this machine's memory. Runs
/// before anything is loaded.
void validate(const RenderJob& job);

/// The camera named by wanted (a name or an index; empty: the first, or one
/// framing the scene). Throws Error naming the scene's cameras.
Camera choose_camera(const Scene& scene, const std::string& wanted);

/// Builds the job's entry sets over scene with threads: the light sampler
/// (what it needs of a light set and a light BVH) and the decal set.
EntrySets build_entry_sets(const Scene& scene, const LookupChoice& choice, unsigned threads,
                           const LightSamplingChoice& sampling = {});

/// The same as sets = build_entry_sets(scene, ...), into the memory sets
/// hold: scene is a new pose of the scene they were built for (a
/// sequence's next frame), the arguments those they were built with. The
/// light sampler rebuilds in place where it can (LightSampler::update;
/// otherwise a new one replaces it), the decal set always
/// (DecalSet::rebuild). The renders are those of fresh sets, bit for bit.
void rebuild_entry_sets(EntrySets& sets, const Scene& scene, const LookupChoice& choice, unsigned threads,
                        const LightSamplingChoice& sampling = {});

/// The job's environment: choice.loaded, or loaded from its file (throws
/// Error naming it), or the constant colour; nullptr for none.
std::shared_ptr<const Environment> make_environment(const EnvironmentChoice& choice, std::vector<std::string>* warnings);

/// Validates, loads (or takes job.scene), builds the entry sets and renders.
/// Throws Error for bad input, RunError when the run fails.
RenderResult render(const RenderJob& job);

/// Renders job.scene (which must be set) with entry sets built before by
/// build_entry_sets (benchmarks time the builds apart).
RenderResult render(const RenderJob& job, const EntrySets& sets);

}  // namespace hbig
