#include "bench/render.h"

#include "shading/bsdf.h"
#include "render/renderer.h"
#include "shading/rng.h"

#include <hbig/stopwatch.h>
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "lights/light.h"
#include "scenegen/scenes.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hbig::bench {
namespace {

constexpr std::uint64_t kScatterSeed = 1;
constexpr float kReach = 24.0f;  // as `hbig scene scatter`

double per_point(std::uint64_t n, const RenderCounters& c)
{
    return double(n) / double(std::max<std::uint64_t>(c.paths.shading_points, 1));
}

}  // namespace

std::filesystem::path scattered_scene(const std::filesystem::path& work, const std::filesystem::path& base, std::uint32_t lights,
                                      std::uint32_t decals, bool ranged)
{
    std::filesystem::create_directories(work);
    std::filesystem::path from = base;
    if (from.empty()) {
        from = work / "atrium.glb";
        if (!std::filesystem::exists(from)) write_gltf_model(make_atrium(), from);
    }
    // "cd": its lights are written in candela (scene/scene.h LightUnits); a
    // file cached before that reading has another name and is not reused.
    const std::filesystem::path file = work / (from.stem().string() + "_l" + std::to_string(lights) + (ranged ? "r" : "") + "_d" +
                                               std::to_string(decals) + "_cd.glb");
    if (std::filesystem::exists(file)) return file;
    tinygltf::Model model = load_gltf_model(from);
    const Scene scene = load_scene(from);
    if (lights) scatter_lights(model, scene, lights, kScatterSeed, kReach, kDefaultLightCutoff, ranged);
    if (decals) scatter_decals(model, scene, decals, kScatterSeed);
    write_gltf_model(model, file);
    return file;
}

LoadedScene::LoadedScene(const std::filesystem::path& file, unsigned threads)
    : prepared(PreparedScene::load(file, threads)), scene(prepared->scene()), camera(choose_camera(scene, ""))
{
}

LoadedScene::LoadedScene(Scene loaded, unsigned threads)
    : prepared(std::make_shared<const PreparedScene>(std::move(loaded), threads)), scene(prepared->scene()),
      camera(choose_camera(scene, ""))
{
}

Scene translated(const Scene& s, float offset)
{
    Scene t = s;
    bool first = true;
    for (TriangleMesh& m : t.meshes)
        for (glm::vec3& p : m.positions) {
            p += glm::vec3(offset);
            for (int a = 0; a < 3; ++a) {
                t.bounds.lo[a] = first ? p[a] : std::min(t.bounds.lo[a], p[a]);
                t.bounds.hi[a] = first ? p[a] : std::max(t.bounds.hi[a], p[a]);
            }
            first = false;
        }
    for (PunctualLight& l : t.lights) l.position += glm::vec3(offset);
    for (Camera& c : t.cameras) c.camera_to_world[3] += glm::vec4(offset, offset, offset, 0.0f);
    return t;
}

Frame multiview_frame(int view_width, int view_height, int cols, int rows, unsigned threads)
{
    Frame f;
    f.width = view_width;
    f.height = view_height;
    f.cols = cols;
    f.rows = rows;
    f.threads = threads;
    f.integrator.max_depth = 0;
    f.integrator.shadows = false;
    f.light_sampling.shade_candidates = true;
    return f;
}

double RenderRun::candidates_per_point() const { return per_point(counters.paths.candidates, counters); }
double RenderRun::in_range_per_point() const { return per_point(counters.paths.in_range, counters); }
double RenderRun::decal_candidates_per_point() const { return per_point(counters.paths.decal_candidates, counters); }
double RenderRun::decals_applied_per_point() const { return per_point(counters.paths.decals_applied, counters); }

RenderRun render_with(const LoadedScene& s, const Strategies& st, const Frame& frame)
{
    RenderJob job;
    job.scene = s.prepared;
    job.frame.width = frame.width;
    job.frame.height = frame.height;
    job.frame.view_cols = frame.cols;
    job.frame.view_rows = frame.rows;
    job.frame.view_offset = frame.offset;
    job.frame.spp = frame.spp;
    job.frame.seed = frame.seed;
    job.integrator = frame.integrator;
    job.light_sampling = frame.light_sampling;
    job.threads = frame.threads;
    job.lookups = lookup_choice(st);
    // Builds: the median of build_repeats, then the one the render uses.
    std::vector<double> light_ms, decal_ms;
    EntrySets sets;
    for (int r = 0; r < std::max(1, st.build_repeats); ++r) {
        sets = build_entry_sets(s.scene, job.lookups, frame.threads, frame.light_sampling);
        light_ms.push_back(sets.lights_ms);
        if (sets.decals) decal_ms.push_back(sets.decals_ms);
    }
    std::sort(light_ms.begin(), light_ms.end());
    std::sort(decal_ms.begin(), decal_ms.end());
    RenderRun run;
    run.lights_build_ms = light_ms[light_ms.size() / 2];
    run.decals_build_ms = decal_ms.empty() ? 0.0 : decal_ms[decal_ms.size() / 2];
    const LightSet* set = sets.lights->light_set();
    const Lookup* lights = set ? set->entries().lookup() : nullptr;
    if (lights) run.lights_stats = lights->stats();
    if (!set && sets.lights->light_bvh()) run.lights_stats = sets.lights->light_bvh()->stats();
    if (sets.decals && sets.decals->entries().lookup()) run.decals_stats = sets.decals->entries().lookup()->stats();
    run.light_entries = set ? set->entries().size() : sets.lights->light_bvh() ? sets.lights->light_bvh()->lights() : 0;
    run.decal_entries = sets.decals ? sets.decals->entries().size() : 0;

    if (st.query_points && lights) {
        std::vector<std::uint32_t> out;
        std::size_t total = 0;
        Stopwatch clock;
        for (const glm::vec3& p : *st.query_points) {
            out.clear();
            lights->candidates(Vec3{p.x, p.y, p.z}, out);
            total += out.size();
        }
        run.query_ms = clock.ms();
        if (total == std::size_t(-1)) run.query_ms = 0;  // keeps the loop from being optimised away
    }

    RenderResult result = render(job, sets);
    run.image = std::move(result.image);
    run.counters = result.counters;
    run.render_ms = result.times.render;
    run.light_cutoff = result.light_cutoff;
    return run;
}

std::vector<glm::vec3> first_hits(const LoadedScene& s, const Frame& frame)
{
    std::vector<glm::vec3> points;
    const std::vector<PerspectiveCamera> views = quilt_cameras(s.camera, frame.width, frame.height, frame.cols, frame.rows, frame.offset);
    for (int r = 0; r < frame.rows; ++r)
        for (int y = 0; y < frame.height; ++y)
            for (int c = 0; c < frame.cols; ++c)
                for (int x = 0; x < frame.width; ++x) {
                    SurfaceHit hit;
                    // Key 0: the query points need not match any render's alpha decisions.
                    if (s.prepared->geometry().intersect(views[std::size_t(r * frame.cols + c)].generate(float(x) + 0.5f, float(y) + 0.5f), hit, 0))
                        points.push_back(hit.p);
                }
    return points;
}

LookupChoice lookup_choice(const Strategies& st)
{
    LookupChoice c;
    c.lights = st.lights;
    c.decals = st.decals.empty() ? std::nullopt : std::optional<Strategy>(st.decals);  // empty: no decal structure
    c.options.backend = st.backend;
    c.options.vk_device = st.vk_device;
    c.options.hbig = st.hbig;
    c.light_cutoff = st.cutoff;
    return c;
}

std::vector<glm::ivec2> tiled_pixels(int width, int height)
{
    std::vector<glm::ivec2> px;
    px.reserve(std::size_t(std::max(width, 0)) * std::size_t(std::max(height, 0)));
    for (int ty = 0; ty < height; ty += kRenderTile)
        for (int tx = 0; tx < width; tx += kRenderTile)
            for (int y = ty; y < std::min(height, ty + kRenderTile); ++y)
                for (int x = tx; x < std::min(width, tx + kRenderTile); ++x) px.push_back({x, y});
    return px;
}

std::vector<glm::vec3> renderer_points(const LoadedScene& s, const Frame& frame)
{
    const SceneGeometry& geometry = s.prepared->geometry();
    const PerspectiveCamera camera(s.camera, frame.width, frame.height);
    std::vector<glm::vec3> points;
    for (const glm::ivec2 px : tiled_pixels(frame.width, frame.height)) {
        const Ray ray = camera.generate(float(px.x) + 0.5f, float(px.y) + 0.5f);
        SurfaceHit hit;
        if (!geometry.intersect(ray, hit, 0)) continue;
        points.push_back(hit.p);
        const glm::vec3 n = glm::dot(hit.ng, ray.direction) > 0.0f ? -hit.ng : hit.ng;
        Rng rng(frame.seed, std::uint64_t(px.y) * std::uint64_t(frame.width) + std::uint64_t(px.x), 0, 1);
        const float u0 = rng.uniform(), u1 = rng.uniform();
        const float r = std::sqrt(u0), phi = 2.0f * std::numbers::pi_v<float> * u1;
        const glm::vec3 w = ShadingFrame(n).to_world({r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u0))});
        SurfaceHit bounce;
        if (geometry.intersect({offset_ray_origin(hit, w), w}, bounce, 0)) points.push_back(bounce.p);
    }
    return points;
}

ImageError image_error(const RenderImage& image, const RenderImage& reference)
{
    ImageError e;
    const std::size_t pixels = reference.rgba.size() / 4;
    if (image.rgba.size() != reference.rgba.size() || pixels == 0) {
        e.differing_fraction = 1;
        e.rmse = INFINITY;
        return e;
    }
    std::size_t differing = 0;
    double squares = 0;
    for (std::size_t i = 0; i < pixels; ++i) {
        bool differs = false;
        for (std::size_t c = 0; c < 3; ++c) {
            const double d = double(image.rgba[i * 4 + c]) - double(reference.rgba[i * 4 + c]);
            squares += d * d;
            differs = differs || image.rgba[i * 4 + c] != reference.rgba[i * 4 + c];
        }
        differing += differs ? 1 : 0;
    }
    e.differing_fraction = double(differing) / double(pixels);
    e.rmse = std::sqrt(squares / double(pixels * 3));
    e.identical = image.rgba == reference.rgba && image.albedo == reference.albedo && image.normal == reference.normal &&
                  image.depth == reference.depth && image.in_range == reference.in_range && image.decals == reference.decals;
    return e;
}

}  // namespace hbig::bench
