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

int run_sampling(SamplingOptions o)
{
    if (o.quick) {
        o.counts = {512};
        o.reference_spp = 8;
    }
    const std::string machine = machine_name();
    Frame frame = path_frame(o);
    if (!o.paper && !o.quick) {
        frame.width = 192;
        frame.height = 108;
    }
    const std::vector<int> spps = o.quick ? std::vector<int>{1, 2} : std::vector<int>{1, 2, 4, 8, 16};
    const std::vector<int> bvh_samples = o.quick ? std::vector<int>{1, 4} : std::vector<int>{1, 2, 4, 8, 16};
    const int top_samples = bvh_samples.back();
    const std::vector<int> hybrid_samples = o.quick ? std::vector<int>{4} : std::vector<int>{1, 4, 16};
    std::cout << "hbig bench sampling: " << machine << ", " << o.threads() << " threads, " << frame_name(frame) << "\n";
    Table table({"machine", "threads", "lights", "ranged", "strategy", "builder", "resolution", "method", "cutoff", "light_samples",
                 "spp", "build_ms", "render_ms", "shadow_rays_per_point", "relative_rmse"});
    nlohmann::json structures = nlohmann::json::array(), fits = nlohmann::json::array(), headline = nlohmann::json::array();
    Output out(o);
    for (std::uint32_t count : o.counts)
        for (bool ranged : {true, false}) {
            const std::filesystem::path scene_file = scattered_scene(o.work, o.scene, count, 0, ranged);
            const LoadedScene scene(scene_file, o.threads());
            const std::string kind = ranged ? "ranged" : "unranged";
            std::cout << "\n" << count << " lights, " << kind << "\n";

            // The structures side by side: builds, and the per-point work at the first hits.
            {
                std::vector<double> one, all;
                std::unique_ptr<LightBvh> bvh;
                for (int r = 0; r < 5; ++r) {
                    one.push_back(LightBvh(scene.scene, 1).build_ms());
                    bvh = std::make_unique<LightBvh>(scene.scene, o.threads());
                    all.push_back(bvh->build_ms());
                }
                const Hits hits = first_hit_normals(scene, frame);
                const int rounds = std::max<int>(1, int(200000 / std::max<std::size_t>(hits.p.size(), 1)));
                std::size_t chosen = 0;
                double u = 0;  // a golden-ratio sequence over [0, 1)
                const Stopwatch clock;
                for (int r = 0; r < rounds; ++r)
                    for (std::size_t i = 0; i < hits.p.size(); ++i) {
                        u += 0.6180339887498949;
                        u -= std::floor(u);
                        chosen += bvh->sample(hits.p[i], hits.n[i], float(u)).has_value();
                    }
                const double samples = double(rounds) * double(hits.p.size());
                const double sample_ns = samples > 0 ? clock.ms() * 1e6 / samples : 0.0;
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
                        chosen16 += bvh->sample_stratified(hits.p[i], hits.n[i], float(u), kStrata, us.data(), choices.data());
                    }
                const double samples16 = double(rounds16) * double(hits.p.size()) * double(kStrata);
                const double sample16_ns = samples16 > 0 ? clock16.ms() * 1e6 / samples16 : 0.0;
                // HBIG: the in-range query at the same points.
                const EntrySets sets = build_entry_sets(scene.scene, lookup_choice(strategies(o)), o.threads());  // lights only
                const LightSet& hbig = *sets.lights->light_set();  // the default sampler's
                std::vector<std::uint32_t> scratch, in_range;
                std::size_t found = 0;
                const Stopwatch query_clock;
                for (int r = 0; r < rounds; ++r)
                    for (const glm::vec3& p : hits.p) {
                        hbig.in_range(p, scratch, in_range);
                        found += in_range.size();
                    }
                const double query_ns = samples > 0 ? query_clock.ms() * 1e6 / samples : 0.0;
                const double hbig_build = hbig.entries().build_ms();
                structures.push_back({{"lights", count},
                                      {"ranged", ranged},
                                      {"light_bvh_build_ms_1_thread", median(one)},
                                      {"light_bvh_build_ms", median(all)},
                                      {"light_bvh_nodes", bvh->nodes()},
                                      {"light_bvh_depth", bvh->depth()},
                                      {"light_bvh_bytes", bvh->memory_bytes()},
                                      {"light_bvh_sample_ns", sample_ns},
                                      {"light_bvh_sample_ns_of_16", sample16_ns},
                                      {"light_bvh_prepare_ms", bvh->prepare_ms()},
                                      {"hbig_build_ms", hbig_build},
                                      {"hbig_in_range_query_ns", query_ns},
                                      {"points", hits.p.size()},
                                      {"drawn_fraction", samples > 0 ? double(chosen) / samples : 0.0},
                                      {"drawn_fraction_of_16", samples16 > 0 ? double(chosen16) / samples16 : 0.0},
                                      {"hbig_in_range_per_point", samples > 0 ? double(found) / samples : 0.0}});
                std::cout << std::fixed << std::setprecision(2) << "  light BVH build " << median(one) << " ms (1 thread), "
                          << median(all) << " ms (" << o.threads() << "), sample " << std::setprecision(0) << sample_ns
                          << " ns (" << sample16_ns << " ns each of 16 at once); HBIG build " << std::setprecision(2) << hbig_build << " ms, in-range query "
                          << std::setprecision(0) << query_ns << " ns\n";
            }

            // The reference, in two independent halves.
            Strategies st = strategies(o);
            st.build_repeats = 1;
            Frame ref = frame;
            ref.spp = std::max(1, o.reference_spp / 2);
            if (!ranged) {
                ref.light_sampling.sampler = "bvh";
                ref.light_sampling.samples = kReferenceLightSamples;
            }
            // Cached by what the halves are a function of: the scene file,
            // this program (a rebuilt renderer renders a new reference), the
            // frame, its seeds and the lights' strategy and cutoff.
            nlohmann::json what = frame_json(ref);
            what["scene"] = file_identity(scene_file);
            what["program"] = file_identity(std::filesystem::read_symlink("/proc/self/exe"));
            what["lights"] = st.lights;
            what["cutoff"] = st.cutoff;
            what["resolution"] = st.hbig.resolution;
            std::array<RenderImage, 2> halves;
            bool cached = true;
            double reference_ms = 0;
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
                cached = false;
                RenderRun run = render_with(scene, st, ref);
                reference_ms += run.render_ms;
                write_reference(file, description, run.image.rgba);
                halves[std::size_t(h)] = std::move(run.image);
            }
            structures.back()["reference_cached"] = cached;
            const RenderImage reference = average(halves[0], halves[1]);
            const double reference_noise = relative_rmse(halves[0], halves[1]) / 2.0;
            std::cout << "  reference: " << (ranged ? "all (exact)" : "bvh, 32 light samples") << ", " << 2 * ref.spp
                      << " spp, its own relative RMSE " << std::setprecision(4) << reference_noise << " (";
            if (cached)
                std::cout << "cached in " << o.work << ")\n";
            else
                std::cout << std::setprecision(0) << reference_ms << " ms)\n";

            struct Method {
                std::string name;
                std::string sampler;  ///< a light sampler's name
                int light_samples;
                float cutoff_scale;  ///< of the default
            };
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
            for (int n : bvh_samples) methods.push_back({"bvh " + std::to_string(n), "bvh", n, 1.0f});
            // Without range: HBIG's lights in range exactly, the BVH for the rest (unbiased).
            if (!ranged)
                for (int n : hybrid_samples) methods.push_back({"hybrid " + std::to_string(n), "hybrid", n, 1.0f});

            Curves curves;
            std::map<std::string, Curve> by_time;
            std::map<std::string, Fit> method_fit;
            std::map<std::string, double> top_time;  // render ms at the most spp
            std::cout << "  " << std::left << std::setw(24) << "method" << std::right << std::setw(5) << "spp" << std::setw(11)
                      << "render ms" << std::setw(9) << "shadow" << std::setw(10) << "rel.RMSE" << "\n";
            for (const Method& m : methods) {
                std::vector<std::pair<int, double>> spp_error;
                for (int spp : spps) {
                    Frame f = frame;
                    f.spp = spp;
                    f.seed = 1;
                    f.light_sampling.sampler = m.sampler;
                    f.light_sampling.samples = m.light_samples;
                    Strategies s = st;
                    s.cutoff = kDefaultLightCutoff * m.cutoff_scale;
                    const RenderRun r = render_with(scene, s, f);
                    const double e = relative_rmse(r.image, reference);
                    const double shadow = double(r.counters.paths.shadow_rays) / double(std::max<std::uint64_t>(r.counters.paths.shading_points, 1));
                    const bool bvh = !find_light_sampler(m.sampler)->needs_lookup;
                    table.add({machine, o.threads(), count, ranged, bvh ? kLightBvhName : "hbig", bvh ? "cpu" : r.lights_stats.backend,
                               bvh ? 0u : s.hbig.resolution, m.name, s.cutoff, m.light_samples, spp, r.lights_build_ms, r.render_ms, shadow, e});
                    std::cout << "  " << std::left << std::setw(24) << m.name << std::right << std::setw(5) << spp << std::setw(11)
                              << std::setprecision(1) << r.render_ms << std::setw(9) << std::setprecision(2) << shadow << std::setw(10)
                              << std::setprecision(4) << e << "\n";
                    curves[m.name].push_back({r.render_ms, e});
                    by_time[m.name].push_back({r.render_ms, e});
                    spp_error.push_back({spp, e});
                    top_time[m.name] = r.render_ms;
                }
                std::sort(by_time[m.name].begin(), by_time[m.name].end());
                method_fit[m.name] = fit(spp_error, reference_noise);
                fits.push_back({{"lights", count},
                                {"ranged", ranged},
                                {"method", m.name},
                                {"bias", method_fit[m.name].bias},
                                {"variance", method_fit[m.name].variance}});
            }
            std::cout << "  fits (relative error^2 = bias^2 + variance / spp, the reference's noise taken out):\n";
            for (const Method& m : methods)
                std::cout << "    " << std::left << std::setw(24) << m.name << std::right << " bias " << std::setprecision(4)
                          << method_fit[m.name].bias << ", sqrt(variance) " << std::sqrt(method_fit[m.name].variance) << "\n";

            // The headline: HBIG all's time to bvh 16's error at its most spp.
            const std::string top = "bvh " + std::to_string(top_samples), all = ranged ? "hbig all" : "hbig all, cutoff x1";
            const double target = by_time[top].empty() ? NAN : error_at(by_time[top], top_time[top]);
            const double t_all = time_to_reach(by_time[all], target);
            nlohmann::json h = {{"lights", count},     {"ranged", ranged},   {"target_method", top},
                                {"target_error", target}, {"target_ms", top_time[top]}, {"hbig_all_ms", std::isnan(t_all) ? nlohmann::json(nullptr) : nlohmann::json(t_all)},
                                {"hbig_all_over_bvh_time", std::isnan(t_all) ? nlohmann::json(nullptr) : nlohmann::json(t_all / top_time[top])}};
            std::cout << "  " << all << " reaches " << top << "'s error " << std::setprecision(4) << target << " (at "
                      << std::setprecision(0) << top_time[top] << " ms) ";
            if (std::isnan(t_all))
                std::cout << "never (its bias " << std::setprecision(4) << method_fit[all].bias << ")\n";
            else
                std::cout << "in " << std::setprecision(0) << t_all << " ms: " << std::setprecision(2) << t_all / top_time[top]
                          << "x the time\n";
            if (!ranged) {
                // The cutoff at which HBIG all's bias equals bvh 16's error at HBIG's render time.
                std::vector<std::pair<double, double>> cut;  // (log cutoff, log(bias / bvh error))
                for (float c : {4.0f, 1.0f, 0.25f}) {
                    std::ostringstream name;
                    name << "hbig all, cutoff x" << c;
                    const double bias = method_fit[name.str()].bias, e = error_at(by_time[top], top_time[name.str()]);
                    if (bias > 0 && e > 0) cut.push_back({std::log(double(c)), std::log(bias / e)});
                }
                std::sort(cut.begin(), cut.end());
                double crossing = NAN;
                for (std::size_t i = 1; i < cut.size(); ++i)
                    if ((cut[i - 1].second <= 0) != (cut[i].second <= 0)) {
                        const double f = cut[i - 1].second / (cut[i - 1].second - cut[i].second);
                        crossing = std::exp(cut[i - 1].first + f * (cut[i].first - cut[i - 1].first));
                    }
                h["default_cutoff_bias"] = method_fit["hbig all, cutoff x1"].bias;
                // The hybrid with as many draws as the BVH's best: its time to that error.
                const std::string hybrid = "hybrid " + std::to_string(hybrid_samples.back());
                const double t_hybrid = time_to_reach(by_time[hybrid], target);
                h["hybrid_method"] = hybrid;
                h["hybrid_ms"] = std::isnan(t_hybrid) ? nlohmann::json(nullptr) : nlohmann::json(t_hybrid);
                h["hybrid_over_bvh_time"] = std::isnan(t_hybrid) ? nlohmann::json(nullptr) : nlohmann::json(t_hybrid / top_time[top]);
                std::cout << "  " << hybrid << " reaches it ";
                if (std::isnan(t_hybrid))
                    std::cout << "not within its curve\n";
                else
                    std::cout << "in " << std::setprecision(0) << t_hybrid << " ms: " << std::setprecision(2) << t_hybrid / top_time[top]
                              << "x the time\n";
                h["equal_cutoff_scale"] = std::isnan(crossing) ? nlohmann::json(nullptr) : nlohmann::json(crossing);
                std::cout << "  the default cutoff's bias: " << std::setprecision(4) << method_fit["hbig all, cutoff x1"].bias
                          << " relative; HBIG's bias equals " << top << "'s error at equal time at cutoff ";
                if (std::isnan(crossing))
                    std::cout << "(no crossing within x1/4 .. x4)\n";
                else
                    std::cout << "x" << std::setprecision(3) << crossing << " of the default\n";
            }
            headline.push_back(h);
            out.plot(std::to_string(count) + (ranged ? "_ranged" : ""),
                     std::to_string(count) + " lights, " + kind + ": relative RMSE against render time", "render ms", "relative RMSE",
                     curves, true, true);
        }
    nlohmann::json context = o.context();
    context["counts"] = o.counts;
    context["frame"] = frame_json(frame);
    context["reference_spp"] = o.reference_spp;
    context["reference_light_samples"] = kReferenceLightSamples;
    out.write(table, context, {{"structures", structures}, {"fits", fits}, {"headline", headline}});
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
