#include "render/session.h"

#include "lookup/registry.h"
#include "scene/gltf_loader.h"

#include <hbig/stopwatch.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sys/resource.h>
#include <unistd.h>

namespace hbig {

namespace {

constexpr int kMaxFrame = 65536;  ///< pixels across a whole quilt, each way
/// Cameras within kMaxCoordinate (the loader's bound) plus a quilt of at most
/// this extent start every ray inside the +-1.8e18 Embree traces.
constexpr float kMaxQuiltExtent = 5e17f, kMaxRayOrigin = 1.5e18f;

/// Refuses a window whose image layers (about 64 bytes a pixel, twice over
/// while the EXR is written) the machine cannot hold, before any work.
void check_image_memory(const PixelBounds& b)
{
    // The image's layers (about 60 bytes a pixel), a per-pass light
    // sampler's sums kept between passes (about 110), and room for the
    // output's copy.
    constexpr double kBytesPerPixel = 3 * 64;
    const double need = double(b.width()) * double(b.height()) * kBytesPerPixel;
    const double have = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
    if (have > 0 && need > have)
        throw RunError("a " + std::to_string(b.width()) + "x" + std::to_string(b.height()) + " window needs about " +
                       std::to_string(int(need / double(1 << 30))) + " GiB; this machine has " +
                       std::to_string(int(have / double(1 << 30))) + " GiB");
}

PixelBounds window_of(const Frame& f)
{
    return f.window.width() > 0 ? f.window : PixelBounds{0, f.full_width(), 0, f.full_height()};
}

bool positive(glm::vec3 c) { return c.r > 0.0f || c.g > 0.0f || c.b > 0.0f; }

/// True when something in scene gives light: a punctual or directional
/// light with some intensity, or a mesh whose material emits.
bool emits_light(const Scene& scene)
{
    for (const PunctualLight& l : scene.lights)
        if (positive(l.intensity)) return true;
    for (const DirectionalLight& l : scene.directional_lights)
        if (positive(l.irradiance)) return true;
    for (const TriangleMesh& m : scene.meshes) {
        if (positive(scene.materials[m.material].emissive)) return true;
    }
    return false;
}

EntryReport report(const EntrySet& set, const Strategy& strategy, double prepare_ms)
{
    EntryReport r;
    r.strategy = strategy.spec();
    r.entries = set.size();
    r.culled = set.culled();
    r.prepare_ms = prepare_ms;
    r.structure_ms = set.build_ms();
    if (set.lookup()) r.stats = set.lookup()->stats();
    return r;
}

/// The light BVH's report: its lights (point and spot, uncut), the ones it
/// left out, its build.
EntryReport report(const LightBvh& bvh)
{
    EntryReport r;
    r.strategy = kLightBvhName;
    r.entries = bvh.lights();
    r.culled = bvh.culled();
    r.prepare_ms = bvh.prepare_ms();
    r.structure_ms = bvh.build_ms();
    r.stats = bvh.stats();
    return r;
}

/// Fills r.unbiased and r.bias (RenderResult) for job's render of scene by
/// sampler row, and warns once for a biased one.
void judge_bias(const Scene& scene, const RenderJob& job, const LightSamplerRow& row, RenderResult& r)
{
    std::size_t unranged = 0;
    for (const PunctualLight& l : scene.lights) unranged += !(l.range > 0.0f) && positive(l.intensity);
    std::vector<std::string> why;
    if (unranged > 0 && !row.unbiased_without_range && r.light_cutoff > 0.0f)
        why.push_back("--light-sampling " + std::string(row.name) + " cuts the " + std::to_string(unranged) +
                      " lights without range off at their --light-cutoff radius (darker; the default " +
                      std::string(kDefaultLightSampler) + " is unbiased)");
    if (!job.integrator.shadows) why.push_back("--shadows off counts every light as visible");
    if (job.lookups.decals && !scene.decals.empty() && !job.lookups.decals->info->exact)
        why.push_back("--decals " + job.lookups.decals->spec() + " may drop decals");
    r.unbiased = why.empty();
    for (const std::string& w : why) r.bias += (r.bias.empty() ? "" : "; ") + w;
    if (!r.unbiased) r.warnings.push_back(scene.source + ": the image is biased: " + r.bias);
}

}  // namespace

std::shared_ptr<const PreparedScene> PreparedScene::load(const std::filesystem::path& file, unsigned threads,
                                                         const SceneReading& reading)
{
    Stopwatch clock;
    Scene scene = load_scene(file, reading);
    const double ms = clock.ms();
    return std::shared_ptr<const PreparedScene>(new PreparedScene(std::move(scene), threads, ms));
}

PreparedScene::PreparedScene(Scene scene, unsigned threads) : PreparedScene(std::move(scene), threads, 0.0) {}

PreparedScene::PreparedScene(Scene scene, unsigned threads, double load_ms)
    : scene_(std::move(scene)),
      device_(threads),
      geometry_(std::make_unique<SceneGeometry>(scene_, device_)),
      load_ms_(load_ms),
      bvh_ms_(bvh_clock_.ms())
{
}

namespace {

/// Same meshes, triangles and materials in the same order: only vertex
/// attributes may differ (two poses of one file always are).
bool same_topology(const Scene& a, const Scene& b)
{
    if (a.meshes.size() != b.meshes.size() || a.materials.size() != b.materials.size()) return false;
    for (std::size_t m = 0; m < a.meshes.size(); ++m) {
        const TriangleMesh &x = a.meshes[m], &y = b.meshes[m];
        if (x.material != y.material || x.positions.size() != y.positions.size() || x.triangles != y.triangles ||
            a.materials[x.material].alpha_tested() != b.materials[y.material].alpha_tested())
            return false;
    }
    return true;
}

}  // namespace

PreparedScene::Update PreparedScene::update(Scene next, bool keep_geometry)
{
    Stopwatch clock;
    Update u;
    if (keep_geometry) {
        next.meshes = std::move(scene_.meshes);
        next.bounds = scene_.bounds;
        scene_ = std::move(next);  // the object stays: SceneGeometry and its filters point at it
    } else if (!same_topology(scene_, next)) {
        geometry_.reset();
        scene_ = std::move(next);
        geometry_ = std::make_unique<SceneGeometry>(scene_, device_);
        u.rebuilt = true;
        u.meshes_moved = scene_.meshes.size();
    } else {
        std::vector<std::uint32_t> moved;
        for (std::size_t m = 0; m < scene_.meshes.size(); ++m)
            if (scene_.meshes[m].positions != next.meshes[m].positions) moved.push_back(std::uint32_t(m));
        scene_ = std::move(next);  // the object stays: SceneGeometry and its filters point at it
        geometry_->update_positions(moved);
        u.meshes_moved = moved.size();
    }
    u.ms = clock.ms();
    return u;
}

double RenderResult::per_shading_point(std::uint64_t n) const
{
    const std::uint64_t points = counters.paths.shading_points;
    return points ? double(n) / double(points) : 0.0;
}

void validate(const RenderJob& job)
{
    require_use(job.lookups.lights, EntryUse::Lights, "--lights");
    if (job.lookups.decals) require_use(*job.lookups.decals, EntryUse::Decals, "--decals");
    const Frame& f = job.frame;
    if (f.width < 1 || f.height < 1 || f.view_cols < 1 || f.view_rows < 1 || f.full_width() > kMaxFrame || f.full_height() > kMaxFrame)
        throw Error("--views " + std::to_string(f.view_cols) + "x" + std::to_string(f.view_rows) + " of --res " + std::to_string(f.width) +
                    "x" + std::to_string(f.height) + ": the quilt (" + std::to_string(f.full_width()) + "x" +
                    std::to_string(f.full_height()) + ") must be 1.." + std::to_string(kMaxFrame) + " pixels wide and high");
    if (!std::isfinite(f.view_offset)) throw Error("--view-offset: expected a finite number");
    if (std::fabs(f.view_offset) * float(std::max(f.view_cols, f.view_rows)) > kMaxQuiltExtent)
        throw Error("--view-offset " + std::to_string(f.view_offset) + ": the quilt's cameras would spread beyond +-" +
                    std::to_string(kMaxQuiltExtent) + " around the camera (rays must start within Embree's +-1.8e18)");
    if (f.spp < 1) throw Error("samples per pixel: expected at least 1");
    const PixelBounds w = window_of(f);
    if (!(w.x0 >= 0 && w.x0 < w.x1 && w.x1 <= f.full_width() && w.y0 >= 0 && w.y0 < w.y1 && w.y1 <= f.full_height()))
        throw Error("window [" + std::to_string(w.x0) + "," + std::to_string(w.x1) + ") x [" + std::to_string(w.y0) + "," +
                    std::to_string(w.y1) + ") is not inside the " + std::to_string(f.full_width()) + "x" +
                    std::to_string(f.full_height()) + " frame");
    if (const std::optional<float>& c = job.lookups.light_cutoff; c && (!(*c >= 0.0f) || !std::isfinite(*c)))
        throw Error("light cutoff: expected a finite number, 0 (no cutoff) or more");
    check_light_sampling(job.light_sampling);
    if (job.integrator.max_depth < 0) throw Error("max depth: expected at least 0");
    const EnvironmentChoice& env = job.environment;
    if (!env.file.empty() && env.color) throw Error("--env and --env-color: give one environment, not both");
    if (env.color && !(std::isfinite(env.color->r) && std::isfinite(env.color->g) && std::isfinite(env.color->b) &&
                       env.color->r >= 0 && env.color->g >= 0 && env.color->b >= 0))
        throw Error("--env-color: expected three finite non-negative numbers");
    if (!std::isfinite(env.intensity) || env.intensity < 0) throw Error("--env-intensity: expected a finite non-negative number");
    check_image_memory(w);
}

Camera choose_camera(const Scene& scene, const std::string& wanted)
{
    if (wanted.empty()) return scene.cameras.empty() ? default_camera(scene.bounds) : scene.cameras[0];
    for (const Camera& c : scene.cameras)
        if (c.name == wanted) return c;
    std::size_t index = 0;
    const auto [end, ec] = std::from_chars(wanted.data(), wanted.data() + wanted.size(), index);
    if (ec == std::errc() && end == wanted.data() + wanted.size() && index < scene.cameras.size()) return scene.cameras[index];
    std::string names;
    for (const Camera& c : scene.cameras) names += (names.empty() ? "" : ", ") + c.name;
    throw Error(scene.source + ": no camera '" + wanted + "' (cameras: " + (names.empty() ? "none" : names) + ")");
}

std::shared_ptr<const Environment> make_environment(const EnvironmentChoice& choice, std::vector<std::string>* warnings)
{
    if (choice.loaded) return choice.loaded;
    if (!choice.file.empty()) return Environment::load(choice.file, choice.intensity, warnings);
    if (choice.color) return Environment::constant(*choice.color * choice.intensity);
    return nullptr;
}

EntrySets build_entry_sets(const Scene& scene, const LookupChoice& choice, unsigned threads, const LightSamplingChoice& sampling)
{
    LookupOptions options = choice.options;
    options.hbig.threads = threads;
    EntrySets sets;
    Stopwatch clock;
    sets.lights = make_light_sampler(scene, {sampling, choice.lights, options, choice.light_cutoff, threads});
    sets.lights_ms = clock.ms();
    sets.lights_in_place = false;
    clock.restart();
    if (choice.decals) sets.decals = make_decal_set(scene, *choice.decals, options);  // none without decals
    sets.decals_ms = clock.ms();
    return sets;
}

void rebuild_entry_sets(EntrySets& sets, const Scene& scene, const LookupChoice& choice, unsigned threads,
                        const LightSamplingChoice& sampling)
{
    LookupOptions options = choice.options;
    options.hbig.threads = threads;
    const LightSamplerInputs in{sampling, choice.lights, options, choice.light_cutoff, threads};
    Stopwatch clock;
    sets.lights_in_place = sets.lights && sets.lights->update(scene, in);
    if (!sets.lights_in_place) {
        sets.lights.reset();  // before the new one is built: not two at once
        sets.lights = make_light_sampler(scene, in);
    }
    sets.lights_ms = clock.ms();
    clock.restart();
    if (!choice.decals || scene.decals.empty()) {
        sets.decals.reset();
    } else if (sets.decals) {
        sets.decals->rebuild(scene, *choice.decals, options);
    } else {
        sets.decals = make_decal_set(scene, *choice.decals, options);
    }
    sets.decals_ms = clock.ms();
}

namespace {

/// User and system CPU time of this process so far, every thread's.
double process_cpu_ms()
{
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const auto ms = [](const timeval& t) { return double(t.tv_sec) * 1e3 + double(t.tv_usec) * 1e-3; };
    return ms(u.ru_utime) + ms(u.ru_stime);
}

/// render(job, sets) after validation.
RenderResult render_validated(const RenderJob& job, const EntrySets& sets);

}  // namespace

RenderResult render(const RenderJob& job)
{
    Stopwatch total;
    validate(job);
    RenderJob loaded = job;
    if (!loaded.scene) loaded.scene = PreparedScene::load(job.scene_file, job.threads, job.reading);
    const EntrySets sets = build_entry_sets(loaded.scene->scene(), job.lookups, job.threads, job.light_sampling);
    RenderResult r = render_validated(loaded, sets);
    if (!job.scene) {
        r.times.load += loaded.scene->load_ms();
        r.times.bvh = loaded.scene->bvh_ms();
    }
    r.times.total = total.ms();
    return r;
}

RenderResult render(const RenderJob& job, const EntrySets& sets)
{
    validate(job);
    if (!job.scene) throw Error("render: the job has no loaded scene for its prebuilt entry sets");
    return render_validated(job, sets);
}

namespace {

RenderResult render_validated(const RenderJob& job, const EntrySets& sets)
{
    Stopwatch total;
    const Scene& scene = job.scene->scene();
    const Frame& f = job.frame;
    const Camera camera = choose_camera(scene, job.camera);
    const glm::vec3 eye(camera.camera_to_world[3]);
    const float spread = std::fabs(f.view_offset) * float(std::max(f.view_cols, f.view_rows));
    for (int a = 0; a < 3; ++a)
        if (!(std::fabs(eye[a]) + spread <= kMaxRayOrigin))
            throw Error(scene.source + ": camera '" + camera.name + "' would trace rays from beyond +-" + std::to_string(kMaxRayOrigin) +
                        (camera.name == "default" ? " (the scene is too large for the default camera; give the file a camera)" : ""));

    RenderResult r;
    r.scene = scene.source;
    r.light_units = scene.light_units;
    r.camera = camera.name;
    r.triangles = scene.triangle_count();
    r.lights_in_scene = scene.lights.size();
    r.decals_in_scene = scene.decals.size();
    r.warnings = scene.warnings;
    r.directional_lights = scene.directional_lights.size();
    Stopwatch env_clock;
    const std::shared_ptr<const Environment> env = make_environment(job.environment, &r.warnings);
    if (!job.environment.loaded && !job.environment.file.empty()) r.times.load += env_clock.ms();  // an image read now
    if (env) r.environment = env->description();
    if (!emits_light(scene) && (!env || env->black()))
        r.warnings.push_back(scene.source +
                             ": nothing emits light (no light with intensity, no emissive material, no environment): the image is black");
    r.times.lights = sets.lights_ms;
    r.times.decals = sets.decals_ms;
    if (sets.lights) {
        const LightSamplerRow& row = sets.lights->row();
        r.light_sampling = row.name;
        r.light_samples = row.samples(job.light_sampling);
        r.light_cutoff = sets.lights->cutoff();
        judge_bias(scene, job, row, r);
        // A sampler with a lookup reports it (times.lights holds every build), one with only a light BVH the BVH.
        if (const LightSet* set = sets.lights->light_set())
            r.lights = report(set->entries(), job.lookups.lights, set->entries().prepare_ms());
        else if (const LightBvh* bvh = sets.lights->light_bvh())
            r.lights = report(*bvh);
    }
    if (sets.decals) r.decals = report(sets.decals->entries(), *job.lookups.decals, sets.decals->prepare_ms());

    // One camera, or the quilt's; every view shares the entry sets.
    const std::vector<PerspectiveCamera> views = quilt_cameras(camera, f.width, f.height, f.view_cols, f.view_rows, f.view_offset);
    const PerspectiveCamera unshifted(camera, f.width, f.height);
    r.world_to_camera = unshifted.world_to_camera();
    r.world_to_ndc = unshifted.world_to_ndc();
    Stopwatch clock;
    const double cpu0 = process_cpu_ms();
    ShadingSources sources = sets.sources();
    sources.environment = env.get();
    r.image = render_image(scene, job.scene->geometry(), sources, views, job, r.counters);
    if (sets.lights && sets.lights->pass_lights() > 0) {
        // Stochastic culling's lookups, rebuilt every pass: their lights
        // count as entries (not as the set built once culled them), their
        // build as the structure's.
        const std::size_t pass = sets.lights->pass_lights();
        r.lights.entries += pass;
        r.lights.culled -= std::min(r.lights.culled, pass);
        if (!r.lights.stats) r.lights.stats = r.counters.light_pass_stats;
    }
    r.times.render = clock.ms();
    r.times.render_cpu = process_cpu_ms() - cpu0;
    r.times.total = total.ms();
    return r;
}

}  // namespace

}  // namespace hbig
