// lights/sampler_slc.cpp - `--light-sampling slc` and `slc-one`: stochastic
// light culling through the lookup (Tokuyoshi and Harada, "Stochastic Light
// Culling", JCGT 5(1), 2016).
//
// A light without range gets, in every sample pass, a random radius
//
//     r = sqrt(I / (tau xi)),  xi uniform in (0, 1],
//
// I its max(color x intensity), tau --light-cutoff (or, not given, the one
// at which a surface point finds about 48 of them in range: automatic_cutoff
// below). A point at distance d is
// inside r with probability P(d) = min(1, I / (tau d^2)); a light found in
// range is weighted by 1 / P(d) (its draw's pmf is P(d)), so its 1/d^2
// falloff becomes max(1/d^2, tau / I) inside r and zero outside: Russian
// roulette on the falloff, unbiased. The deterministic cutoff of `all` is
// the case xi = 1. Every pass builds its lookups over the new radii (the
// HBIG rebuilds 65,536 entries in milliseconds; with --build gpu through the
// Vulkan builder). Lights with a range keep it and their window, in a lookup
// built once; a scene whose lights all have one makes no pass at all
// (`slc` is then `all`).
//
// One set of xi shared by every pixel of a pass gives blotchy, correlated
// noise (each light's sphere shows). Each pass therefore draws kSets
// independent sets, each with its own lookup, and each pixel's sample takes
// one of them by a hash of (seed, pass, pixel): neighbouring pixels' noise
// is correlated only when they drew the same set. The sets are built side
// by side, HBIGs of at most kPassResolution slabs.
//
// `slc` shades every light in range (one shadow ray each, as `all`);
// `slc-one` evaluates them all (four at a time) and draws --light-samples of
// them in proportion to their weighted unshadowed contribution, stratified
// over one number (the lights in range with the culling's weights are an
// exact, not a resampled, distribution: its sum is known).
#include "lights/light.h"
#include "lights/light_eval.h"
#include "lights/sampler_registry.h"
#include "util/profile.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>

namespace hbig {
namespace {

/// Independent sets of random radii per pass (see above).
constexpr std::uint32_t kSets = 4;
/// The most slabs per axis of a pass's HBIG: its boxes are large (a random
/// radius is at least the cutoff's, often several times it), so finer slabs
/// cost build time and rule out few candidates (docs/light-sampling.md).
constexpr std::uint32_t kPassResolution = 64;

/// The expected number of lights without range in range of a shading point
/// that the automatic tau aims at: the fastest to a given error on the
/// atrium at 4,096 and 65,536 lights, where the noise of neighbouring pixels
/// stays nearly as uncorrelated as the light BVH's (docs/light-sampling.md).
constexpr double kTargetInRange = 48;

/// Points on scene's triangles, area-weighted, stratified over a fixed
/// sequence: where shading points will be, for choosing tau. Two walks over
/// the triangles (their total area, then the points as the running area
/// passes each stratum's target), no memory per triangle.
std::vector<glm::vec3> surface_points(const Scene& scene, std::size_t count)
{
    const auto area_of = [](const TriangleMesh& mesh, const glm::uvec3& v) {
        const double a =
            0.5 * double(glm::length(glm::cross(mesh.positions[v.y] - mesh.positions[v.x], mesh.positions[v.z] - mesh.positions[v.x])));
        return a > 0.0 && std::isfinite(a) ? a : 0.0;
    };
    double total = 0;
    for (const TriangleMesh& mesh : scene.meshes)
        for (const glm::uvec3& v : mesh.triangles) total += area_of(mesh, v);
    std::vector<glm::vec3> points;
    if (!(total > 0.0) || !std::isfinite(total)) return points;
    // Stratum k's target: (k + h_k) / count of the total, increasing in k.
    const auto target = [&](std::size_t k) {
        return (double(k) + double(mix64(0xA24BAED4963EE407ull + k) >> 11) * 0x1p-53) / double(count) * total;
    };
    double run = 0;
    std::size_t k = 0;
    for (const TriangleMesh& mesh : scene.meshes)
        for (const glm::uvec3& v : mesh.triangles) {
            run += area_of(mesh, v);
            for (; k < count && target(k) < run; ++k) {
                // A uniform point of the triangle (the square folded onto it).
                const std::uint64_t h = mix64(0xA24BAED4963EE407ull + k);
                float a = float(mix64(h) >> 40) * 0x1p-24f, b = float(mix64(h + 1) >> 40) * 0x1p-24f;
                if (a + b > 1.0f) {
                    a = 1.0f - a;
                    b = 1.0f - b;
                }
                const glm::vec3 o = mesh.positions[v.x];
                points.push_back(o + a * (mesh.positions[v.y] - o) + b * (mesh.positions[v.z] - o));
            }
        }
    return points;
}

/// The automatic tau (--light-cutoff not given): the one at which a point on
/// the scene's surfaces finds kTargetInRange of its lights without range in
/// range on average, each in range with probability min(1, I / (tau d^2)),
/// estimated over 64 surface points and up to 2,048 of the lights. 0 (no
/// culling: every such light taken, as by --light-cutoff 0) where there are
/// no more such lights than that.
float automatic_cutoff(const Scene& scene)
{
    std::vector<std::uint32_t> lights;
    for (std::uint32_t i = 0; i < scene.lights.size(); ++i) {
        const PunctualLight& l = scene.lights[i];
        if (!(l.range > 0.0f) && std::max({l.intensity.r, l.intensity.g, l.intensity.b}) > 0.0f) lights.push_back(i);
    }
    if (double(lights.size()) <= kTargetInRange) return 0.0f;
    const std::vector<glm::vec3> points = surface_points(scene, 64);
    if (points.empty()) return kDefaultLightCutoff;
    // I / d^2 of a subsample of the lights at each point; the count at tau
    // is the sum of min(1, a / tau), scaled to every light.
    const std::size_t stride = (lights.size() + 2047) / 2048;
    std::vector<double> a;
    for (std::size_t k = 0; k < lights.size(); k += stride) {
        const PunctualLight& l = scene.lights[lights[k]];
        const double peak = std::max({l.intensity.r, l.intensity.g, l.intensity.b});
        for (const glm::vec3& p : points) {
            const glm::vec3 v = l.position - p;
            a.push_back(peak / std::max(double(glm::dot(v, v)), 1e-12));
        }
    }
    const double scale = double(lights.size()) / double((lights.size() + stride - 1) / stride) / double(points.size());
    const auto count = [&](double tau) {
        double c = 0;
        for (const double x : a) c += std::min(1.0, x / tau);
        return c * scale;
    };
    // count falls as tau grows: bisection on log tau.
    double lo = -60, hi = 60;  // log2
    for (int it = 0; it < 48; ++it) {
        const double mid = 0.5 * (lo + hi);
        (count(std::exp2(mid)) > kTargetInRange ? lo : hi) = mid;
    }
    const float tau = float(std::exp2(0.5 * (lo + hi)));
    return std::isfinite(tau) && tau > 0.0f ? tau : kDefaultLightCutoff;
}

/// One set of random radii over the culled lights (item j: culled light j)
/// and its lookup.
struct CullingSet {
    std::vector<float> radius2;  ///< per culled light: its random radius, squared
    std::vector<Box> boxes;      ///< per culled light: the box of that radius (the build's input)
    EntrySet entries;
};

/// The sets of passes that are over, kept for the next pass to rebuild into
/// (EntrySet::rebuild: their arrays and HBIGs), so a render's passes, and a
/// sequence's frames, allocate their lookups once. Shared by the sampler
/// and its passes: a pass may end after its sampler.
struct CullingPool {
    std::mutex mutex;
    std::vector<std::vector<CullingSet>> free;
};

/// A pass: its sets, and the key that assigns them to pixels.
struct CullingPass final : LightPass {
    std::vector<CullingSet> sets;
    std::uint64_t key = 0;
    std::shared_ptr<CullingPool> pool;  ///< where the sets go when the pass is over
    ~CullingPass() override
    {
        const std::lock_guard<std::mutex> lock(pool->mutex);
        if (pool->free.size() < 2) pool->free.push_back(std::move(sets));
    }
    std::optional<LookupStats> lookup_stats() const override
    {
        const Lookup* l = sets.empty() ? nullptr : sets.front().entries.lookup();
        return l ? std::optional<LookupStats>(l->stats()) : std::nullopt;
    }
};

class StochasticCulling final : public LightSampler {
public:
    StochasticCulling(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in, bool draw)
        : LightSampler(row), samples_(row.samples(in.choice)), draw_(draw)
    {
        build(scene, in);
    }

    /// The constructor's work again for the new pose, into the same arrays;
    /// the passes' sets are rebuilt into those of earlier passes.
    bool update(const Scene& scene, const LightSamplerInputs& in) override
    {
        build(scene, in);
        return true;
    }

    bool per_pass() const override { return !records_.empty(); }

    std::unique_ptr<const LightPass> make_pass(std::uint64_t seed, std::uint32_t sample) const override
    {
        if (records_.empty()) return nullptr;
        auto pass = std::make_unique<CullingPass>();
        pass->pool = pool_;
        {
            const std::lock_guard<std::mutex> lock(pool_->mutex);
            if (!pool_->free.empty()) {
                pass->sets = std::move(pool_->free.back());
                pool_->free.pop_back();
            }
        }
        pass->key = mix64(mix64(seed ^ 0x5C1B0C7A3E2D1F09ull) + sample);
        pass->sets.resize(kSets);
        // The sets side by side, one thread's work each (a build's own
        // parallel phases then find the other threads busy).
        tbb::parallel_for(std::uint32_t(0), kSets, [&](std::uint32_t k) {
            const std::uint64_t set_key = mix64(pass->key + k + 1);
            CullingSet& set = pass->sets[k];
            set.radius2.resize(records_.size());
            std::vector<Box>& boxes = set.boxes;
            boxes.resize(records_.size());
            PunctualLight l;  // what light_box reads of culled light j: its place, axis and cone
            for (std::size_t j = 0; j < records_.size(); ++j) {
                const ShadingLight& r = records_[j];
                l.type = r.spot ? LightType::Spot : LightType::Point;
                l.position = r.position;
                l.direction = r.direction;
                l.cos_outer = r.cos_outer;
                // r^2 = I / (tau xi); the box of r itself.
                set.radius2[j] = reach2_[j] / xi(set_key, std::uint32_t(j));
                boxes[j] = light_box(l, std::sqrt(set.radius2[j]));
            }
            set.entries.rebuild(boxes, order_, where_, lookup_, pass_options_);
        });
        return pass;
    }

    LightLookupCount sample(const ShadingPoint& at, Rng& rng, LightScratch& s, LightDraws& out) const override
    {
        LightLookupCount found;
        // Ranged lights (without a cutoff, every light): every one in range, for sure, as `all` takes them.
        if (fixed_.entries().size() > 0) {
            found = look_up_lights(fixed_, at, s, false);
            for (const std::uint32_t i : s.in_range) out.add_sure(&fixed_.shading(i));
            out.end_sure_group();
        }
        if (!at.pass) return found;
        // The culled lights in range of the pass's radii (the set the pixel's sample takes), each with the probability it had.
        const CullingPass& pass = static_cast<const CullingPass&>(*at.pass);
        const std::uint32_t sets = std::uint32_t(pass.sets.size());
        const std::uint32_t k = std::uint32_t(mix64(pass.key ^ mix64(at.pixel + 0x2545F4914F6CDD1Dull)) % sets);
        if (s.pass_candidates.size() < 2 * sets) s.pass_candidates.resize(2 * sets);
        const CullingSet& set = pass.sets[k];
        {
            const ProfileScope timed(at.lookup_ticks);
            const std::vector<std::uint32_t>& candidates =
                set.entries.candidates(Vec3{at.hit.p.x, at.hit.p.y, at.hit.p.z}, s.pass_candidates[2 * k + (at.camera_hit ? 0 : 1)]);
            found.candidates += candidates.size();
            // LightSet's test with the set's radii: every exact strategy finds the same lights.
            test_in_range(
                set.entries, at.hit.p, candidates, [&](std::uint32_t j) -> const ShadingLight& { return records_[j]; },
                [&](std::uint32_t j) { return set.radius2[j]; }, s.in_range);
        }
        found.in_range += std::uint32_t(s.in_range.size());
        s.records.clear();
        s.pmfs.clear();
        for (const std::uint32_t j : s.in_range) {
            const glm::vec3 v = records_[j].position - at.hit.p;
            const float d2 = glm::dot(v, v);
            s.records.push_back(&records_[j]);
            s.pmfs.push_back(d2 > reach2_[j] ? reach2_[j] / d2 : 1.0f);
        }
        if (draw_) {
            draw(at, rng, s, out);
            return found;
        }
        for (std::size_t j = 0; j < s.records.size(); ++j) out.add(s.records[j], s.pmfs[j]);
        out.end_group(1);
        return found;
    }

    const LightSet* light_set() const override { return &fixed_; }
    std::size_t pass_lights() const override { return records_.size(); }

private:
    /// Everything but the passes, from scene and the inputs: tau, the
    /// culled lights' records and the ranged lights' set.
    void build(const Scene& scene, const LightSamplerInputs& in)
    {
        where_ = {scene.bounds, !scene.meshes.empty()};
        lookup_ = in.lookup;
        options_ = in.options;
        const std::size_t n = scene.lights.size();
        const float tau = row().cutoff(in.cutoff).value_or(automatic_cutoff(scene));
        cutoff_ = tau;
        // The lights with a range keep it; without one, no cutoff (tau 0)
        // makes them reach everywhere, in the same set built once (taken
        // for sure, as `all` takes them).
        fixed_radius_.assign(n, 0.0f);
        records_.clear();
        reach2_.clear();
        for (std::uint32_t i = 0; i < n; ++i) {
            const PunctualLight& l = scene.lights[i];
            const float peak = std::max({l.intensity.r, l.intensity.g, l.intensity.b});
            if (l.range > 0.0f || tau == 0.0f) {
                fixed_radius_[i] = light_radius(l, tau);
            } else if (peak > 0.0f) {
                records_.push_back({l.position, std::numeric_limits<float>::infinity(), l.intensity, l.cos_outer, l.direction,
                                    l.cos_inner, l.type == LightType::Spot, i});
                reach2_.push_back(peak / tau);
            }
        }
        fixed_.rebuild(scene.lights, fixed_radius_, where_, lookup_, options_);
        order_.resize(records_.size());
        for (std::uint32_t j = 0; j < order_.size(); ++j) order_[j] = j;
        // The pass's lookups: HBIGs of coarser slabs.
        pass_options_ = options_;
        pass_options_.hbig.resolution = std::min(pass_options_.hbig.resolution, kPassResolution);
    }

    /// Culled light j's xi in the set of set_key: uniform in (0, 1] on a 2^-24 grid.
    static float xi(std::uint64_t set_key, std::uint32_t j)
    {
        return float((mix64(set_key ^ (std::uint64_t(j) * 0x9E3779B97F4A7C15ull)) >> 40) + 1) * 0x1p-24f;
    }

    /// `slc-one`: samples_ draws among s.records by contribution / culling
    /// probability, stratified ((j + u) / samples_ of the running sum).
    void draw(const ShadingPoint& at, Rng& rng, LightScratch& s, LightDraws& out) const
    {
        const std::size_t n = s.records.size();
        s.contributions.resize(n);
        unshadowed_batch(s.records, at.hit, at.wo, at.bsdf, s.contributions.data());
        // Each light's weight (its contribution's channel sum over its culling probability), into strata.
        s.strata.resize(n);
        float total = 0.0f;
        for (std::size_t j = 0; j < n; ++j) {
            const float w = channel_sum(s.contributions[j]) / s.pmfs[j];
            s.strata[j] = w > 0.0f ? w : 0.0f;
            total += s.strata[j];
        }
        if (total > 0.0f) {  // otherwise nothing is drawn (and no number used)
            const float u = rng.uniform();
            float run = 0.0f;
            std::size_t j = 0, last = n;
            for (int m = 0; m < samples_; ++m) {
                const float target = (float(m) + u) / float(samples_) * total;
                // The first light whose running sum passes target (the last
                // positive one when rounding leaves target beyond the sum).
                for (; j < n; ++j) {
                    if (!(s.strata[j] > 0.0f)) continue;
                    last = j;
                    if (target < run + s.strata[j]) break;
                    run += s.strata[j];
                }
                const std::size_t chosen = j < n ? j : last;
                if (chosen == n) break;
                out.add(s.records[chosen], s.pmfs[chosen] * (s.strata[chosen] / total));
            }
        }
        out.end_group(samples_);
    }

    EntryBounds where_;
    Strategy lookup_;
    LookupOptions options_, pass_options_;
    int samples_;
    bool draw_;
    LightSet fixed_;                     ///< the lights with a range (or every light, without a cutoff)
    std::vector<float> fixed_radius_;    ///< per light: its radius in fixed_ (0: not in it)
    std::shared_ptr<CullingPool> pool_ = std::make_shared<CullingPool>();
    /// The lights culled stochastically (culled light j), in light order:
    /// what shading reads of each, unwindowed (radius +inf; its index into
    /// the scene's lights), and I / tau (r^2 at xi = 1).
    std::vector<ShadingLight> records_;
    std::vector<float> reach2_;
    std::vector<std::uint32_t> order_;  ///< 0, 1, ...: the culled lights as entries, in order
};

}  // namespace

std::unique_ptr<LightSampler> make_slc_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
{
    return std::make_unique<StochasticCulling>(row, scene, in, false);
}

std::unique_ptr<LightSampler> make_slc_one_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
{
    return std::make_unique<StochasticCulling>(row, scene, in, true);
}

}  // namespace hbig
