// hbig bench sampling: run time against error for HBIG-culled next-event
// estimation and the offline field's light BVH sampler (issue 12, DESIGN.md
// §7), on the atrium with scattered lights, ranged and not.
//
// For each light count and each kind (ranged: every light carries its radius
// as glTF range, so the cutoff is part of the light and `all` is exact;
// unranged: the cutoff is a choice and a bias):
//   - the structures: the light BVH's build (median of 5, 1 and all threads)
//     and one sample's time at the frame's first hits (one thread), against
//     the HBIG's build and in-range query there;
//   - a converged reference with its own noise stated: ranged, `all` (exact)
//     at --reference-spp; unranged, `bvh` with 32 light samples (unbiased) at
//     --reference-spp; two independent halves give the noise (the RMSE of
//     their mean against the truth is RMSE(A, B) / 2); cached in --work by
//     what they are a function of (the scene file, this program, the frame,
//     the strategy and cutoff), so a rerun does not render them again;
//   - curves of relative RMSE (RMSE over the reference's mean) against render
//     time for HBIG `all` (unranged: the default cutoff, 4x and 1/4 of it),
//     HBIG `one`, `bvh` at 1, 2, 4, 8, 16 light samples and (unranged)
//     `hybrid` at 1, 4, 16 (the lights in range exactly, the BVH's draws
//     for the rest), each at
//     1, 2, 4, 8, 16 spp; each method's error^2 = bias^2 + variance / spp
//     fitted over its spp (the reference's own noise taken out of the bias);
//   - the time HBIG `all` needs to reach the error `bvh` with 16 samples has
//     at its most spp, over that time; unranged, the default cutoff's bias
//     and the cutoff at which HBIG's bias equals bvh 16's error at the same
//     render time, and the time `hybrid` 16 needs to reach that error.
// Writes PREFIX.csv, PREFIX.json (sections "structures", "fits",
// "headline") and one PREFIX_<lights>[_ranged].png per scene.
#include "bench/frames.h"

#include "lights/light_bvh.h"
#include "lights/light.h"

#include <hbig/stopwatch.h>

#include "scene/gltf_model.h"
#include "scenegen/scenes.h"
#include "util/atomic_file.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

namespace hbig::bench {
namespace {

/// FNV-1a, 64 bits: the reference cache's key of its description.
std::uint64_t fnv1a(std::string_view text)
{
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (const unsigned char c : text) h = (h ^ c) * 0x100000001b3ull;
    return h;
}

/// A file's identity for the cache: path, size and modification time.
std::string file_identity(const std::filesystem::path& file)
{
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    const auto time = std::filesystem::last_write_time(file, ec).time_since_epoch().count();
    return file.string() + ":" + std::to_string(ec ? 0 : size) + ":" + std::to_string(ec ? 0 : time);
}

constexpr char kReferenceMagic[8] = {'h', 'b', 'i', 'g', 'r', 'e', 'f', '1'};

/// A cached half: magic, the description's length and text, the pixel
/// count, then the RGBA floats. nullopt when missing or not this description's.
std::optional<std::vector<float>> read_reference(const std::filesystem::path& file, const std::string& description, std::size_t floats)
{
    std::ifstream in(file, std::ios::binary);
    char magic[8];
    std::uint64_t length = 0, count = 0;
    if (!in.read(magic, 8) || std::memcmp(magic, kReferenceMagic, 8) != 0) return std::nullopt;
    if (!in.read(reinterpret_cast<char*>(&length), 8) || length != description.size()) return std::nullopt;
    std::string text(length, '\0');
    if (!in.read(text.data(), std::streamsize(length)) || text != description) return std::nullopt;
    if (!in.read(reinterpret_cast<char*>(&count), 8) || count != floats) return std::nullopt;
    std::vector<float> rgba(floats);
    if (!in.read(reinterpret_cast<char*>(rgba.data()), std::streamsize(floats * sizeof(float)))) return std::nullopt;
    if (in.peek() != std::char_traits<char>::eof()) return std::nullopt;
    return rgba;
}

void write_reference(const std::filesystem::path& file, const std::string& description, const std::vector<float>& rgba)
{
    std::string bytes(kReferenceMagic, 8);
    const std::uint64_t length = description.size(), count = rgba.size();
    bytes.append(reinterpret_cast<const char*>(&length), 8);
    bytes += description;
    bytes.append(reinterpret_cast<const char*>(&count), 8);
    bytes.append(reinterpret_cast<const char*>(rgba.data()), rgba.size() * sizeof(float));
    write_file_atomically(file.string(), bytes);
}

struct SamplingOptions : RenderStudyOptions {
    std::vector<std::uint32_t> counts{4096, 65536};
    int reference_spp = 64;
};

constexpr int kReferenceLightSamples = 32;

/// RMSE over the reference's mean (RGB).
double relative_rmse(const RenderImage& image, const RenderImage& reference)
{
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < reference.rgba.size(); ++i)
        if (i % 4 != 3) {
            sum += reference.rgba[i];
            ++n;
        }
    const double mean = n ? sum / double(n) : 0.0;
    return mean > 0 ? image_error(image, reference).rmse / mean : INFINITY;
}

/// The mean of image's RGB over the reference's.
double mean_ratio(const RenderImage& image, const RenderImage& reference)
{
    double a = 0, b = 0;
    for (std::size_t i = 0; i < reference.rgba.size(); ++i)
        if (i % 4 != 3) {
            a += image.rgba[i];
            b += reference.rgba[i];
        }
    return b > 0 ? a / b : INFINITY;
}

/// The relative RMSE of the two images' 8 x 8-pixel block means (whole
/// blocks): what correlated noise (neighbouring pixels wrong together, as
/// one set of random radii shared by many pixels makes it) keeps and
/// independent noise averages away (1/8 of the per-pixel error).
double block_relative_rmse(const RenderImage& image, const RenderImage& reference)
{
    constexpr int kBlock = 8;
    const int w = reference.bounds.width(), h = reference.bounds.height();
    double sum = 0, mean = 0;
    std::size_t n = 0;
    for (int by = 0; by + kBlock <= h; by += kBlock)
        for (int bx = 0; bx + kBlock <= w; bx += kBlock)
            for (int c = 0; c < 3; ++c) {
                double a = 0, b = 0;
                for (int y = by; y < by + kBlock; ++y)
                    for (int x = bx; x < bx + kBlock; ++x) {
                        const std::size_t i = (std::size_t(y) * std::size_t(w) + std::size_t(x)) * 4 + std::size_t(c);
                        a += image.rgba[i];
                        b += reference.rgba[i];
                    }
                const double d = (a - b) / (kBlock * kBlock);
                sum += d * d;
                mean += b / (kBlock * kBlock);
                ++n;
            }
    return n && mean > 0 ? std::sqrt(sum / double(n)) / (mean / double(n)) : INFINITY;
}

/// (a + b) / 2, pixel by pixel (beauty only).
RenderImage average(const RenderImage& a, const RenderImage& b)
{
    RenderImage out = a;
    for (std::size_t i = 0; i < out.rgba.size(); ++i) out.rgba[i] = 0.5f * (a.rgba[i] + b.rgba[i]);
    return out;
}

/// The least-squares fit of error^2 = bias^2 + variance / spp.
struct Fit {
    double bias = 0, variance = 0;
};
Fit fit(const std::vector<std::pair<int, double>>& spp_error, double reference_noise)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = double(spp_error.size());
    for (const auto& [spp, e] : spp_error) {
        const double x = 1.0 / spp, y = e * e;
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    const double det = n * sxx - sx * sx;
    Fit f;
    if (n < 2 || !(det > 0)) return f;
    f.variance = std::max(0.0, (n * sxy - sx * sy) / det);
    const double intercept = (sy - f.variance * sx) / n;
    f.bias = std::sqrt(std::max(0.0, intercept - reference_noise * reference_noise));
    return f;
}

/// A curve of (time, error) points in increasing time.
using Curve = std::vector<std::pair<double, double>>;

/// The time at which the curve reaches error target (log-log interpolation);
/// NaN when it never does.
double time_to_reach(const Curve& c, double target)
{
    for (std::size_t i = 0; i < c.size(); ++i) {
        if (c[i].second > target) continue;
        if (i == 0) return c[0].first;
        const double t0 = std::log(c[i - 1].first), t1 = std::log(c[i].first);
        const double e0 = std::log(c[i - 1].second), e1 = std::log(c[i].second);
        const double f = e1 == e0 ? 1.0 : (std::log(target) - e0) / (e1 - e0);
        return std::exp(t0 + f * (t1 - t0));
    }
    return NAN;
}

/// The curve's error at time t (log-log interpolation; past its ends, the
/// 1/sqrt(time) of an unbiased estimator from the nearest point).
double error_at(const Curve& c, double t)
{
    if (c.empty()) return NAN;
    if (t <= c.front().first) return c.front().second * std::sqrt(c.front().first / t);
    if (t >= c.back().first) return c.back().second * std::sqrt(c.back().first / t);
    for (std::size_t i = 1; i < c.size(); ++i)
        if (t <= c[i].first) {
            const double f = (std::log(t) - std::log(c[i - 1].first)) / (std::log(c[i].first) - std::log(c[i - 1].first));
            return std::exp(std::log(c[i - 1].second) + f * (std::log(c[i].second) - std::log(c[i - 1].second)));
        }
    return c.back().second;
}

/// The frame's first hits (points and shading normals facing the camera), one sample per pixel centre.
struct Hits {
    std::vector<glm::vec3> p, n;
};
Hits first_hit_normals(const LoadedScene& s, const Frame& f)
{
    Hits h;
    const PerspectiveCamera cam(s.camera, f.width, f.height);
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            const Ray ray = cam.generate(float(x) + 0.5f, float(y) + 0.5f);
            SurfaceHit hit;
            if (!s.prepared->geometry().intersect(ray, hit, 0)) continue;
            glm::vec3 n = hit.ns;
            if (glm::dot(hit.ng, ray.direction) > 0.0f) n = -n;
            h.p.push_back(hit.p);
            h.n.push_back(n);
        }
    return h;
}

/// The sizes of a run: the frame, the spps of every curve and the light
/// samples of the BVH's and the hybrid's methods (--quick: fewer of each).
struct SamplingPlan {
    std::string machine;
    Frame frame;
    std::vector<int> spps, bvh_samples, hybrid_samples;
};

SamplingPlan plan_sampling(const SamplingOptions& o)
{
    SamplingPlan plan;
    plan.machine = machine_name();
    plan.frame = path_frame(o);
    if (!o.paper && !o.quick) {
        plan.frame.width = 192;
        plan.frame.height = 108;
    }
    plan.spps = o.quick ? std::vector<int>{1, 2} : std::vector<int>{1, 2, 4, 8, 16};
    plan.bvh_samples = o.quick ? std::vector<int>{1, 4} : std::vector<int>{1, 2, 4, 8, 16};
    plan.hybrid_samples = o.quick ? std::vector<int>{4} : std::vector<int>{1, 4, 16};
    return plan;
}

/// One scene of the study: its light count, whether the lights carry their
/// range, and the scene they are scattered over ("atrium", or "cornell":
/// the built-in Cornell box).
struct SceneCase {
    std::uint32_t lights;
    bool ranged;
    std::string base = "atrium";
};

/// What the study writes, filled scene by scene: the table (PREFIX.csv)
/// and the JSON's sections.
struct SamplingResults {
    Table table{{"machine", "threads", "scene", "lights", "ranged", "strategy", "builder", "resolution", "method", "cutoff", "light_samples",
                 "spp", "build_ms", "render_ms", "shadow_rays_per_point", "relative_rmse", "block_relative_rmse", "mean_ratio",
                 "light_pass_ms"}};
    nlohmann::json structures = nlohmann::json::array(), fits = nlohmann::json::array(), headline = nlohmann::json::array();
};

/// The light BVH and the HBIG side by side at the frame's first hits.
struct StructureFigures {
    double bvh_build_ms_1_thread = 0, bvh_build_ms = 0;  ///< medians of 5 builds
    std::size_t bvh_nodes = 0, bvh_bytes = 0;
    int bvh_depth = 0;
    double bvh_prepare_ms = 0;
    double sample_ns = 0;    ///< one BVH sample drawn alone
    double sample16_ns = 0;  ///< one of 16 drawn at once, stratified
    double hbig_build_ms = 0, query_ns = 0;  ///< the HBIG's build and in-range query
    std::size_t points = 0;  ///< first hits
    double drawn_fraction = 0, drawn_fraction_of_16 = 0, in_range_per_point = 0;
};

/// Times the BVH's samples at the hits over rounds passes, one at a time
/// and (as the integrator draws 16) stratified with one shared descent.
void time_light_bvh_samples(const LightBvh& bvh, const Hits& hits, int rounds, StructureFigures& figures)
{
    std::size_t chosen = 0;
    double u = 0;  // a golden-ratio sequence over [0, 1)
    const Stopwatch clock;
    for (int r = 0; r < rounds; ++r)
        for (std::size_t i = 0; i < hits.p.size(); ++i) {
            u += 0.6180339887498949;
            u -= std::floor(u);
            chosen += bvh.sample(hits.p[i], hits.n[i], float(u)).has_value();
        }
    const double samples = double(rounds) * double(hits.p.size());
    figures.sample_ns = samples > 0 ? clock.ms() * 1e6 / samples : 0.0;
    figures.drawn_fraction = samples > 0 ? double(chosen) / samples : 0.0;
    // As the integrator draws 16: stratified, one shared descent.
    constexpr std::size_t kStrata = 16;
    std::vector<float> us(kStrata);
    std::vector<LightChoice> choices(kStrata);
    std::size_t chosen16 = 0;
    const int rounds16 = std::max(1, rounds / int(kStrata));
    const Stopwatch clock16;
    for (int r = 0; r < rounds16; ++r)
        for (std::size_t i = 0; i < hits.p.size(); ++i) {
            u += 0.6180339887498949;
            u -= std::floor(u);
            chosen16 += bvh.sample_stratified(hits.p[i], hits.n[i], float(u), kStrata, us.data(), choices.data());
        }
    const double samples16 = double(rounds16) * double(hits.p.size()) * double(kStrata);
    figures.sample16_ns = samples16 > 0 ? clock16.ms() * 1e6 / samples16 : 0.0;
    figures.drawn_fraction_of_16 = samples16 > 0 ? double(chosen16) / samples16 : 0.0;
}

/// Builds the HBIG over the scene's lights and times its in-range query at
/// the hits over rounds passes.
void time_hbig_in_range(const LoadedScene& scene, const SamplingOptions& o, const Hits& hits, int rounds, StructureFigures& figures)
{
    const EntrySets sets = build_entry_sets(scene.scene, lookup_choice(strategies(o)), o.threads(), {"all", std::nullopt, false});
    const LightSet& hbig = *sets.lights->light_set();  // the paper's: every light within its cutoff (lights only)
    std::vector<std::uint32_t> scratch, in_range;
    std::size_t found = 0;
    const Stopwatch query_clock;
    for (int r = 0; r < rounds; ++r)
        for (const glm::vec3& p : hits.p) {
            hbig.in_range(p, scratch, in_range);
            found += in_range.size();
        }
    const double samples = double(rounds) * double(hits.p.size());
    figures.query_ns = samples > 0 ? query_clock.ms() * 1e6 / samples : 0.0;
    figures.hbig_build_ms = hbig.entries().build_ms();
    figures.in_range_per_point = samples > 0 ? double(found) / samples : 0.0;
}

/// The structures of a scene: the light BVH's builds (median of 5, one
/// thread and all), then its samples and the HBIG's in-range query at the
/// frame's first hits (one thread, about 200,000 points in all).
StructureFigures measure_structures(const LoadedScene& scene, const Frame& frame, const SamplingOptions& o)
{
    StructureFigures figures;
    std::vector<double> one, all;
    std::unique_ptr<LightBvh> bvh;
    for (int r = 0; r < 5; ++r) {
        one.push_back(LightBvh(scene.scene, 1).build_ms());
        bvh = std::make_unique<LightBvh>(scene.scene, o.threads());
        all.push_back(bvh->build_ms());
    }
    figures.bvh_build_ms_1_thread = median(one);
    figures.bvh_build_ms = median(all);
    const Hits hits = first_hit_normals(scene, frame);
    figures.points = hits.p.size();
    const int rounds = std::max<int>(1, int(200000 / std::max<std::size_t>(hits.p.size(), 1)));
    time_light_bvh_samples(*bvh, hits, rounds, figures);
    time_hbig_in_range(scene, o, hits, rounds, figures);
    figures.bvh_nodes = bvh->nodes();
    figures.bvh_depth = bvh->depth();
    figures.bvh_bytes = bvh->memory_bytes();
    figures.bvh_prepare_ms = bvh->prepare_ms();
    return figures;
}

/// The row of the JSON's "structures" (reference_cached is added with the reference).
nlohmann::json structures_json(SceneCase sc, const StructureFigures& f)
{
    return {{"lights", sc.lights},
            {"ranged", sc.ranged},
            {"scene", sc.base},
            {"light_bvh_build_ms_1_thread", f.bvh_build_ms_1_thread},
            {"light_bvh_build_ms", f.bvh_build_ms},
            {"light_bvh_nodes", f.bvh_nodes},
            {"light_bvh_depth", f.bvh_depth},
            {"light_bvh_bytes", f.bvh_bytes},
            {"light_bvh_sample_ns", f.sample_ns},
            {"light_bvh_sample_ns_of_16", f.sample16_ns},
            {"light_bvh_prepare_ms", f.bvh_prepare_ms},
            {"hbig_build_ms", f.hbig_build_ms},
            {"hbig_in_range_query_ns", f.query_ns},
            {"points", f.points},
            {"drawn_fraction", f.drawn_fraction},
            {"drawn_fraction_of_16", f.drawn_fraction_of_16},
            {"hbig_in_range_per_point", f.in_range_per_point}};
}

void print_structures(const StructureFigures& f, unsigned threads)
{
    std::cout << std::fixed << std::setprecision(2) << "  light BVH build " << f.bvh_build_ms_1_thread << " ms (1 thread), "
              << f.bvh_build_ms << " ms (" << threads << "), sample " << std::setprecision(0) << f.sample_ns
              << " ns (" << f.sample16_ns << " ns each of 16 at once); HBIG build " << std::setprecision(2) << f.hbig_build_ms
              << " ms, in-range query " << std::setprecision(0) << f.query_ns << " ns\n";
}

/// The converged reference: the mean of two independent halves.
struct Reference {
    RenderImage image;
    double noise = 0;      ///< its own relative RMSE against the truth: RMSE(A, B) / 2
    int half_spp = 0;      ///< of each half
    bool cached = true;    ///< both halves read from --work
    double render_ms = 0;  ///< of the halves rendered here
};

/// What the halves are a function of, their cache's key: the scene file,
/// this program (a rebuilt renderer renders a new reference), the frame,
/// its seeds (set per half) and the lights' strategy and cutoff.
nlohmann::json reference_identity(const Frame& ref, const std::filesystem::path& scene_file, const Strategies& st)
{
    nlohmann::json what = frame_json(ref);
    what["scene"] = file_identity(scene_file);
    what["program"] = file_identity(std::filesystem::read_symlink("/proc/self/exe"));
    what["lights"] = st.lights;
    what["cutoff"] = st.cutoff ? nlohmann::json(*st.cutoff) : nlohmann::json("auto");
    what["resolution"] = st.hbig.resolution;
    return what;
}

/// The reference in two independent halves (seeds 1000 and 2000) of
/// --reference-spp x spp_scale / 2 each: ranged, `all` (exact); unranged, `bvh` with
/// kReferenceLightSamples. Each half is read from --work when cached there,
/// else rendered and cached.
Reference render_reference(const SamplingOptions& o, const LoadedScene& scene, const std::filesystem::path& scene_file,
                           const Strategies& st, const Frame& frame, bool ranged, int spp_scale)
{
    Frame ref = frame;
    ref.spp = std::max(1, o.reference_spp * spp_scale / 2);
    if (!ranged) {
        ref.light_sampling.sampler = "bvh";
        ref.light_sampling.samples = kReferenceLightSamples;
    }
    nlohmann::json what = reference_identity(ref, scene_file, st);
    Reference reference;
    reference.half_spp = ref.spp;
    std::array<RenderImage, 2> halves;
    for (int h = 0; h < 2; ++h) {
        ref.seed = h == 0 ? 1000 : 2000;
        what["seed"] = ref.seed;
        const std::string description = what.dump();
        const std::filesystem::path file =
            std::filesystem::path(o.work) / ("reference_" + std::to_string(fnv1a(description)) + ".bin");
        const std::size_t floats = std::size_t(ref.width) * std::size_t(ref.height) * std::size_t(ref.cols * ref.rows) * 4;
        if (std::optional<std::vector<float>> rgba = read_reference(file, description, floats)) {
            halves[std::size_t(h)].rgba = std::move(*rgba);
            continue;
        }
        reference.cached = false;
        RenderRun run = render_with(scene, st, ref);
        reference.render_ms += run.render_ms;
        write_reference(file, description, run.image.rgba);
        halves[std::size_t(h)] = std::move(run.image);
    }
    reference.image = average(halves[0], halves[1]);
    reference.noise = relative_rmse(halves[0], halves[1]) / 2.0;
    return reference;
}

void print_reference(const Reference& reference, bool ranged, const std::string& work)
{
    std::cout << "  reference: " << (ranged ? "all (exact)" : "bvh, 32 light samples") << ", " << 2 * reference.half_spp
              << " spp, its own relative RMSE " << std::setprecision(4) << reference.noise << " (";
    if (reference.cached)
        std::cout << "cached in " << work << ")\n";
    else
        std::cout << std::setprecision(0) << reference.render_ms << " ms)\n";
}

/// The default sampler's method (its default light samples): the headline's subject.
constexpr const char* kDefaultMethod = "slc-one 8 (default)";

/// A method of the curves: a light sampler with its light samples and its
/// cutoff's scale.
struct Method {
    std::string name;
    std::string sampler;  ///< a light sampler's name
    int light_samples;
    float cutoff_scale;  ///< of the default
};

/// The methods of a scene: HBIG `all` (unranged: the default cutoff, 4x and
/// 1/4 of it), HBIG `one`, `bvh` at each of the plan's light samples and
/// (unranged) `hybrid` at each of its own.
std::vector<Method> sampling_methods(bool ranged, const SamplingPlan& plan)
{
    std::vector<Method> methods;
    if (ranged) {
        methods.push_back({"hbig all", "all", 1, 1.0f});
    } else {
        for (float c : {1.0f, 4.0f, 0.25f}) {
            std::ostringstream name;
            name << "hbig all, cutoff x" << c;
            methods.push_back({name.str(), "all", 1, c});
        }
    }
    methods.push_back({"hbig one", "one", 1, 1.0f});
    for (int n : plan.bvh_samples) methods.push_back({"bvh " + std::to_string(n), "bvh", n, 1.0f});
    // Without range: HBIG's lights in range exactly, the BVH for the rest
    // (unbiased); stochastic light culling, every light in range (slc) and
    // the default's draws among them (slc-one), at the automatic tau.
    if (!ranged) {
        for (int n : plan.hybrid_samples) methods.push_back({"hybrid " + std::to_string(n), "hybrid", n, 1.0f});
        // The partition of unity: near lights windowed, the BVH's draws weighted by the window's rest.
        methods.push_back({"pou 8", "pou", 8, 1.0f});
        methods.push_back({"slc", "slc", 1, 1.0f});
        methods.push_back({kDefaultMethod, kDefaultLightSampler, find_light_sampler(kDefaultLightSampler)->default_samples, 1.0f});
    }
    return methods;
}

/// One render of a method at one spp, and its error against the reference.
struct MethodRender {
    int spp = 0;
    bool bvh = false;       ///< drawn by the light BVH: no lookup built
    std::string backend;    ///< the light lookup's builder
    std::uint32_t resolution = 0;
    float cutoff = 0;
    double build_ms = 0, render_ms = 0, shadow_rays_per_point = 0, relative_rmse = 0;
    double block_rmse = 0, mean_ratio = 0;  ///< block_relative_rmse and mean_ratio against the reference
    double light_pass_ms = 0;               ///< a per-pass sampler's rebuilds, inside render_ms
};

MethodRender render_method(const LoadedScene& scene, const Strategies& st, const Frame& frame, const Method& m, int spp,
                           const RenderImage& reference)
{
    Frame f = frame;
    f.spp = spp;
    f.seed = 1;
    f.light_sampling.sampler = m.sampler;
    f.light_sampling.samples = m.light_samples;
    Strategies s = st;
    const std::optional<float> d = find_light_sampler(m.sampler)->default_cutoff;
    s.cutoff = d ? std::optional<float>(*d * m.cutoff_scale) : std::nullopt;  // none: the sampler chooses
    const RenderRun r = render_with(scene, s, f);
    MethodRender render;
    render.spp = spp;
    render.bvh = !find_light_sampler(m.sampler)->needs_lookup;
    render.backend = r.lights_stats.backend;
    render.resolution = s.hbig.resolution;
    render.cutoff = r.light_cutoff;
    render.build_ms = r.lights_build_ms;
    render.render_ms = r.render_ms;
    render.shadow_rays_per_point =
        double(r.counters.paths.shadow_rays) / double(std::max<std::uint64_t>(r.counters.paths.shading_points, 1));
    render.relative_rmse = relative_rmse(r.image, reference);
    render.block_rmse = block_relative_rmse(r.image, reference);
    render.mean_ratio = mean_ratio(r.image, reference);
    render.light_pass_ms = r.counters.light_pass_ms;
    return render;
}

void print_render_header()
{
    std::cout << "  " << std::left << std::setw(24) << "method" << std::right << std::setw(5) << "spp" << std::setw(11)
              << "render ms" << std::setw(9) << "shadow" << std::setw(10) << "rel.RMSE" << "\n";
}

/// Adds the render's row to the table and prints it.
void report_render(Table& table, const std::string& machine, unsigned threads, SceneCase sc, const Method& m, const MethodRender& r)
{
    table.add({machine, threads, sc.base, sc.lights, sc.ranged, r.bvh ? kLightBvhName : "hbig", r.bvh ? "cpu" : r.backend,
               r.bvh ? 0u : r.resolution, m.name, r.cutoff, m.light_samples, r.spp, r.build_ms, r.render_ms,
               r.shadow_rays_per_point, r.relative_rmse, r.block_rmse, r.mean_ratio, r.light_pass_ms});
    std::cout << "  " << std::left << std::setw(24) << m.name << std::right << std::setw(5) << r.spp << std::setw(11)
              << std::setprecision(1) << r.render_ms << std::setw(9) << std::setprecision(2) << r.shadow_rays_per_point
              << std::setw(10) << std::setprecision(4) << r.relative_rmse << "\n";
}

/// Every method's (render ms, relative RMSE) at each spp, by name.
struct MethodCurves {
    Curves in_spp_order;                      ///< as plotted
    std::map<std::string, Curve> by_time;     ///< in increasing time
    std::map<std::string, Fit> fits;          ///< over the spps, the reference's noise taken out
    std::map<std::string, double> top_time;   ///< render ms at the most spp
    std::map<std::string, MethodRender> top;  ///< the render at the most spp
};

/// m[key] as operator[] would read it: a value-initialised Value where m has none.
template <class Value>
Value at_or_default(const std::map<std::string, Value>& m, const std::string& key)
{
    const auto it = m.find(key);
    return it == m.end() ? Value{} : it->second;
}

/// Renders every method at every spp of the plan, adding and printing each
/// render's row as it comes; then fits each method's curve.
MethodCurves measure_curves(const LoadedScene& scene, const Strategies& st, const SamplingPlan& plan, const std::vector<Method>& methods,
                            const Reference& reference, unsigned threads, SceneCase sc, Table& table)
{
    MethodCurves curves;
    print_render_header();
    for (const Method& m : methods) {
        std::vector<std::pair<int, double>> spp_error;
        for (int spp : plan.spps) {
            const MethodRender r = render_method(scene, st, plan.frame, m, spp, reference.image);
            report_render(table, plan.machine, threads, sc, m, r);
            curves.in_spp_order[m.name].push_back({r.render_ms, r.relative_rmse});
            curves.by_time[m.name].push_back({r.render_ms, r.relative_rmse});
            spp_error.push_back({spp, r.relative_rmse});
            curves.top_time[m.name] = r.render_ms;
            curves.top[m.name] = r;
        }
        std::sort(curves.by_time[m.name].begin(), curves.by_time[m.name].end());
        curves.fits[m.name] = fit(spp_error, reference.noise);
    }
    return curves;
}

/// Appends each method's fit to the JSON's "fits", in the methods' order.
void add_fits(nlohmann::json& fits, SceneCase sc, const std::vector<Method>& methods, const MethodCurves& curves)
{
    for (const Method& m : methods) {
        const Fit f = at_or_default(curves.fits, m.name);
        fits.push_back({{"lights", sc.lights}, {"ranged", sc.ranged}, {"scene", sc.base}, {"method", m.name}, {"bias", f.bias}, {"variance", f.variance}});
    }
}

void print_fits(const std::vector<Method>& methods, const MethodCurves& curves)
{
    std::cout << "  fits (relative error^2 = bias^2 + variance / spp, the reference's noise taken out):\n";
    for (const Method& m : methods) {
        const Fit f = at_or_default(curves.fits, m.name);
        std::cout << "    " << std::left << std::setw(24) << m.name << std::right << " bias " << std::setprecision(4) << f.bias
                  << ", sqrt(variance) " << std::sqrt(f.variance) << "\n";
    }
}

/// The headline of a scene: the time HBIG `all` needs to reach the error
/// the BVH's most light samples have at its most spp; without range also
/// the default cutoff's bias, the cutoff at which HBIG's bias equals that
/// error at equal time, and the time the hybrid needs to reach it.
struct Headline {
    bool ranged = false;
    std::string top, all;  ///< "bvh 16", "hbig all" (unranged: "hbig all, cutoff x1")
    double target = NAN;   ///< top's error at its most spp
    double top_ms = 0;     ///< top's render ms there
    double all_ms = NAN;   ///< all's time to the target (NaN: never)
    double all_bias = 0;
    double default_cutoff_bias = 0;   ///< unranged only, like the rest
    double equal_cutoff_scale = NAN;  ///< NaN: no crossing within x1/4 .. x4
    std::string hybrid;
    double hybrid_ms = NAN;  ///< NaN: not within its curve
    /// Unranged: the default (slc-one)'s time to the target (NaN: not within
    /// its curve), and at the most spp its mean over the reference's, its
    /// 8 x 8-block relative RMSE next to top's, and its per-pass rebuilds'
    /// share of the render (CPU builder; GPU: one more render, NaN without
    /// a Vulkan device).
    double default_ms = NAN, default_mean_ratio = NAN, default_block_rmse = NAN, top_block_rmse = NAN;
    double pass_share_cpu = NAN, pass_share_gpu = NAN;
    std::string gpu_device;
};

/// The cutoff (a scale of the default) at which HBIG all's bias equals
/// top's error at HBIG's render time, interpolated in log-log between the
/// cutoffs x1/4, x1 and x4; NaN without a crossing.
double equal_cutoff_scale(const MethodCurves& curves, const std::string& top)
{
    std::vector<std::pair<double, double>> cut;  // (log cutoff, log(bias / bvh error))
    const Curve top_curve = at_or_default(curves.by_time, top);
    for (float c : {4.0f, 1.0f, 0.25f}) {
        std::ostringstream name;
        name << "hbig all, cutoff x" << c;
        const double bias = at_or_default(curves.fits, name.str()).bias,
                     e = error_at(top_curve, at_or_default(curves.top_time, name.str()));
        if (bias > 0 && e > 0) cut.push_back({std::log(double(c)), std::log(bias / e)});
    }
    std::sort(cut.begin(), cut.end());
    double crossing = NAN;
    for (std::size_t i = 1; i < cut.size(); ++i)
        if ((cut[i - 1].second <= 0) != (cut[i].second <= 0)) {
            const double f = cut[i - 1].second / (cut[i - 1].second - cut[i].second);
            crossing = std::exp(cut[i - 1].first + f * (cut[i].first - cut[i - 1].first));
        }
    return crossing;
}

Headline headline_of(const MethodCurves& curves, bool ranged, const SamplingPlan& plan)
{
    Headline h;
    h.ranged = ranged;
    // The target: bvh 8's error at the most spp (the yardstick), or the most samples of a --quick run.
    const bool has8 = std::find(plan.bvh_samples.begin(), plan.bvh_samples.end(), 8) != plan.bvh_samples.end();
    h.top = "bvh " + std::to_string(has8 ? 8 : plan.bvh_samples.back());
    h.all = ranged ? "hbig all" : "hbig all, cutoff x1";
    const Curve top_curve = at_or_default(curves.by_time, h.top);
    h.top_ms = at_or_default(curves.top_time, h.top);
    h.target = top_curve.empty() ? NAN : error_at(top_curve, h.top_ms);
    h.all_ms = time_to_reach(at_or_default(curves.by_time, h.all), h.target);
    h.all_bias = at_or_default(curves.fits, h.all).bias;
    if (ranged) return h;
    h.equal_cutoff_scale = equal_cutoff_scale(curves, h.top);
    h.default_cutoff_bias = at_or_default(curves.fits, std::string("hbig all, cutoff x1")).bias;
    // The hybrid with as many draws as the BVH's best: its time to that error.
    h.hybrid = "hybrid " + std::to_string(plan.hybrid_samples.back());
    h.hybrid_ms = time_to_reach(at_or_default(curves.by_time, h.hybrid), h.target);
    h.default_ms = time_to_reach(at_or_default(curves.by_time, std::string(kDefaultMethod)), h.target);
    const MethodRender d = at_or_default(curves.top, std::string(kDefaultMethod));
    h.default_mean_ratio = d.mean_ratio;
    h.default_block_rmse = d.block_rmse;
    h.top_block_rmse = at_or_default(curves.top, h.top).block_rmse;
    h.pass_share_cpu = d.render_ms > 0 ? d.light_pass_ms / d.render_ms : NAN;
    return h;
}

/// The default's per-pass rebuilds through the Vulkan builder: one more
/// render at the most spp with --build gpu, their share of its time (left
/// NaN where no Vulkan device builds: the build fell back to the CPU).
void measure_gpu_pass_share(const LoadedScene& scene, const Strategies& st, const SamplingPlan& plan, Headline& h)
{
    Strategies gpu = st;
    gpu.backend = Backend::Gpu;
    gpu.cutoff = std::nullopt;
    gpu.build_repeats = 1;
    Frame f = plan.frame;
    f.spp = plan.spps.back();
    f.seed = 1;
    f.light_sampling = {kDefaultLightSampler, std::nullopt, false};
    const RenderRun r = render_with(scene, gpu, f);
    if (!r.counters.light_pass_stats || r.counters.light_pass_stats->backend != "gpu" || !(r.render_ms > 0)) return;
    h.pass_share_gpu = r.counters.light_pass_ms / r.render_ms;
    h.gpu_device = r.counters.light_pass_stats->device;
}

/// The row of the JSON's "headline" (null for a time never reached).
nlohmann::json headline_json(SceneCase sc, const Headline& h)
{
    nlohmann::json j = {{"lights", sc.lights},
                        {"ranged", sc.ranged},
                        {"scene", sc.base},
                        {"target_method", h.top},
                        {"target_error", h.target},
                        {"target_ms", h.top_ms},
                        {"hbig_all_ms", std::isnan(h.all_ms) ? nlohmann::json(nullptr) : nlohmann::json(h.all_ms)},
                        {"hbig_all_over_bvh_time", std::isnan(h.all_ms) ? nlohmann::json(nullptr) : nlohmann::json(h.all_ms / h.top_ms)}};
    if (h.ranged) return j;
    j["default_cutoff_bias"] = h.default_cutoff_bias;
    j["hybrid_method"] = h.hybrid;
    j["hybrid_ms"] = std::isnan(h.hybrid_ms) ? nlohmann::json(nullptr) : nlohmann::json(h.hybrid_ms);
    j["hybrid_over_bvh_time"] = std::isnan(h.hybrid_ms) ? nlohmann::json(nullptr) : nlohmann::json(h.hybrid_ms / h.top_ms);
    j["equal_cutoff_scale"] = std::isnan(h.equal_cutoff_scale) ? nlohmann::json(nullptr) : nlohmann::json(h.equal_cutoff_scale);
    const auto number = [](double x) { return std::isnan(x) ? nlohmann::json(nullptr) : nlohmann::json(x); };
    j["default_method"] = kDefaultMethod;
    j["default_ms"] = number(h.default_ms);
    j["default_over_bvh_time"] = number(h.default_ms / h.top_ms);
    j["default_mean_ratio"] = number(h.default_mean_ratio);
    j["default_block_rmse"] = number(h.default_block_rmse);
    j["target_block_rmse"] = number(h.top_block_rmse);
    j["default_pass_share_cpu"] = number(h.pass_share_cpu);
    j["default_pass_share_gpu"] = number(h.pass_share_gpu);
    j["gpu_device"] = h.gpu_device;
    return j;
}

void print_headline(const Headline& h)
{
    std::cout << "  " << h.all << " reaches " << h.top << "'s error " << std::setprecision(4) << h.target << " (at "
              << std::setprecision(0) << h.top_ms << " ms) ";
    if (std::isnan(h.all_ms))
        std::cout << "never (its bias " << std::setprecision(4) << h.all_bias << ")\n";
    else
        std::cout << "in " << std::setprecision(0) << h.all_ms << " ms: " << std::setprecision(2) << h.all_ms / h.top_ms
                  << "x the time\n";
    if (h.ranged) return;
    std::cout << "  " << h.hybrid << " reaches it ";
    if (std::isnan(h.hybrid_ms))
        std::cout << "not within its curve\n";
    else
        std::cout << "in " << std::setprecision(0) << h.hybrid_ms << " ms: " << std::setprecision(2) << h.hybrid_ms / h.top_ms
                  << "x the time\n";
    std::cout << "  " << kDefaultMethod << " reaches it ";
    if (std::isnan(h.default_ms))
        std::cout << "not within its curve";
    else
        std::cout << "in " << std::setprecision(0) << h.default_ms << " ms: " << std::setprecision(2) << h.default_ms / h.top_ms
                  << "x the time";
    std::cout << "; at its most spp its mean is " << std::setprecision(4) << h.default_mean_ratio << "x the reference's, 8x8-block error "
              << h.default_block_rmse << " (" << h.top << ": " << h.top_block_rmse << "), rebuilds " << std::setprecision(1)
              << 100.0 * h.pass_share_cpu << "% of the render (CPU builder), ";
    if (std::isnan(h.pass_share_gpu))
        std::cout << "no Vulkan device for the GPU builder's\n";
    else
        std::cout << 100.0 * h.pass_share_gpu << "% (GPU builder, " << h.gpu_device << ")\n";
    std::cout << "  the default cutoff's bias: " << std::setprecision(4) << h.default_cutoff_bias
              << " relative; HBIG's bias equals " << h.top << "'s error at equal time at cutoff ";
    if (std::isnan(h.equal_cutoff_scale))
        std::cout << "(no crossing within x1/4 .. x4)\n";
    else
        std::cout << "x" << std::setprecision(3) << h.equal_cutoff_scale << " of the default\n";
}

/// One scene of the study: its structures, its reference, every method's
/// curve and the headline, added to results, and its plot.
void study_scene(const SamplingOptions& o, const SamplingPlan& plan, SceneCase sc, SamplingResults& results, Output& out)
{
    std::filesystem::path base = o.scene;
    if (sc.base == "cornell") {
        std::filesystem::create_directories(o.work);
        base = std::filesystem::path(o.work) / "cornell.glb";
        if (!std::filesystem::exists(base)) write_gltf_model(make_cornell(), base);
    }
    const std::filesystem::path scene_file = scattered_scene(o.work, base, sc.lights, 0, sc.ranged);
    const LoadedScene scene(scene_file, o.threads());
    const std::string kind = sc.ranged ? "ranged" : "unranged";
    const std::string name = sc.base == "cornell" ? "the Cornell box with " : "";
    std::cout << "\n" << name << sc.lights << " lights, " << kind << "\n";

    // The structures side by side: builds, and the per-point work at the first hits.
    const StructureFigures figures = measure_structures(scene, plan.frame, o);
    results.structures.push_back(structures_json(sc, figures));
    print_structures(figures, o.threads());

    // The reference, in two independent halves.
    Strategies st = strategies(o);
    st.build_repeats = 1;
    // The Cornell box's bounces are noisier than the atrium's (its reference's
    // own noise at --reference-spp is 0.17): four times the samples there.
    const Reference reference = render_reference(o, scene, scene_file, st, plan.frame, sc.ranged, sc.base == "cornell" ? 4 : 1);
    results.structures.back()["reference_cached"] = reference.cached;
    print_reference(reference, sc.ranged, o.work);

    const std::vector<Method> methods = sampling_methods(sc.ranged, plan);
    const MethodCurves curves = measure_curves(scene, st, plan, methods, reference, o.threads(), sc, results.table);
    add_fits(results.fits, sc, methods, curves);
    print_fits(methods, curves);

    // The headline: HBIG all's time to bvh 16's error at its most spp.
    Headline headline = headline_of(curves, sc.ranged, plan);
    if (!sc.ranged) measure_gpu_pass_share(scene, st, plan, headline);
    results.headline.push_back(headline_json(sc, headline));
    print_headline(headline);
    out.plot((sc.base == "cornell" ? "cornell_" : "") + std::to_string(sc.lights) + (sc.ranged ? "_ranged" : ""),
             name + std::to_string(sc.lights) + " lights, " + kind + ": relative RMSE against render time", "render ms", "relative RMSE",
             curves.in_spp_order, true, true);
}

int run_sampling(SamplingOptions o)
{
    if (o.quick) {
        o.counts = {512};
        o.reference_spp = 8;
    }
    const SamplingPlan plan = plan_sampling(o);
    std::cout << "hbig bench sampling: " << plan.machine << ", " << o.threads() << " threads, " << frame_name(plan.frame) << "\n";
    SamplingResults results;
    Output out(o);
    for (std::uint32_t count : o.counts)
        for (bool ranged : {true, false}) study_scene(o, plan, {count, ranged}, results, out);
    // The Cornell box with lights without range: a small closed room, where
    // every light reaches every point.
    study_scene(o, plan, {o.quick ? 64u : 1024u, false, "cornell"}, results, out);
    nlohmann::json context = o.context();
    context["counts"] = o.counts;
    context["frame"] = frame_json(plan.frame);
    context["reference_spp"] = o.reference_spp;
    context["reference_light_samples"] = kReferenceLightSamples;
    out.write(results.table, context, {{"structures", results.structures}, {"fits", results.fits}, {"headline", results.headline}});
    return 0;
}

}  // namespace

void add_sampling_study(CLI::App* cmd, int& status)
{
    SamplingOptions& o = study_options(cmd, status, &run_sampling);
    add_render_study_options(cmd, o);
    cmd->add_option("--counts", o.counts, "Scattered light counts")->capture_default_str();
    cmd->add_option("--reference-spp", o.reference_spp, "Samples per pixel of the converged reference (two halves)")
        ->check(CLI::Range(2, 4096))
        ->capture_default_str();
}

}  // namespace hbig::bench
