// lights/light_sampler.h - which lights a shading point's next-event
// estimation evaluates, and with what weight (DESIGN.md §7): one interface,
// one implementation per sampler (lights/sampler_NAME.cpp), chosen by name
// through lights/sampler_registry.h.
//
// A sampler, given a shading point and its sample stream, appends draws: a
// light, what shading reads of it, and the probability the draw had. The
// integrator evaluates every draw (lights/light_eval.h, four at a time),
// traces one batch of shadow rays for those that contribute, and sums
//
//     sum over groups g of ( sum over g's unoccluded draws of f / pmf ) / samples(g)
//
// where f is the light's unshadowed contribution. The sum form serves `all`
// (one group: every light in range, pmf 1, samples 1) as well as the
// stochastic samplers (one group of N draws, samples N) and sums of both
// (`hybrid`: the lights in range exactly, then the BVH's draws beyond them).
// Consecutive draws of one light share one evaluation and one shadow ray.
// The integrator never asks which sampler it holds (pbrt-v4's LightSampler
// and SampleLd are the model).
#pragma once

#include "lights/light_bvh.h"
#include "lights/light_set.h"
#include "shading/bsdf.h"
#include "shading/rng.h"
#include "shading/surface_hit.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace hbig {

struct LightSamplerRow;
struct LightSamplerInputs;

/// A sampler's state for one sample pass: the structures it rebuilds for
/// every pass (stochastic light culling's random radii and their lookups),
/// made by LightSampler::make_pass before the pass's first sample and read,
/// never written, by every sample of it.
class LightPass {
public:
    virtual ~LightPass() = default;
    /// What one of the pass's lookups cost and holds (its builder, phases,
    /// memory); none when it built none.
    virtual std::optional<LookupStats> lookup_stats() const { return std::nullopt; }
};

/// Where next-event estimation stands.
struct ShadingPoint {
    const SurfaceHit& hit;  ///< normals already facing wo
    glm::vec3 wo;
    const MetallicRoughnessBsdf& bsdf;
    /// The first hit of a camera path: neighbouring pixels' first hits share
    /// lookup cells, so they keep a candidate cache of their own.
    bool camera_hit = false;
    /// Where a sampler adds the ticks of its lookup (candidates and the
    /// in-range test; util/profile.h); null: not profiled.
    std::uint64_t* lookup_ticks = nullptr;
    /// The pixel's key (its place in the whole frame: Rng's pixel) and the
    /// state of the sample's pass, for samplers that are per_pass (null otherwise).
    std::uint64_t pixel = 0;
    const LightPass* pass = nullptr;
};

/// A sampler's draws at one point, in groups (the sum above), side by side:
/// draw k is what shading reads of a light (records()[k], which names the
/// light: ShadingLight::light) and the probability it had (pmf(k)).
class LightDraws {
public:
    struct Group {
        std::size_t end = 0;  ///< one past the group's last draw
        int samples = 1;      ///< what the group's sum is divided by
        /// Every draw taken for sure (pmf 1), each light once: the group's
        /// sum is theirs, undivided.
        bool sure = false;
    };

    void clear()
    {
        records_.clear();
        pmfs_.clear();
        groups_.clear();
    }
    /// A light taken for sure (pmf 1), in a group of such lights.
    void add_sure(const ShadingLight* record) { records_.push_back(record); }
    /// Closes a group of add_sure lights.
    void end_sure_group() { groups_.push_back({records_.size(), 1, true}); }
    /// A light drawn with probability pmf.
    void add(const ShadingLight* record, float pmf)
    {
        pmfs_.resize(records_.size(), 1.0f);
        records_.push_back(record);
        pmfs_.push_back(pmf);
    }
    /// Closes the group of the draws added since the last one: its sum is
    /// divided by samples.
    void end_group(int samples) { groups_.push_back({records_.size(), samples, false}); }

    std::size_t size() const { return records_.size(); }
    bool empty() const { return records_.empty(); }
    float pmf(std::size_t k) const { return k < pmfs_.size() ? pmfs_[k] : 1.0f; }
    const std::vector<const ShadingLight*>& records() const { return records_; }
    const std::vector<Group>& groups() const { return groups_; }

private:
    std::vector<const ShadingLight*> records_;
    std::vector<float> pmfs_;  ///< up to the last add(); 1 past it
    std::vector<Group> groups_;
};

/// What a sampler's lookup found at a point (the LightCandidates and
/// LightsInRange layers, the --stats counts); zero for a sampler without one.
struct LightLookupCount {
    std::size_t candidates = 0;
    std::uint32_t in_range = 0;
};

/// A render thread's scratch space for its sampler, reused across points.
struct LightScratch {
    /// The lookup's candidates, kept for the next point of their cell: one
    /// for camera hits, one for the bounces (which would otherwise evict
    /// them every path).
    CandidateCache candidates[2];
    /// The same for a per-pass sampler's lookups: two per lookup of a pass,
    /// as its sampler numbers them (stale ones miss: a cache names its set).
    std::vector<CandidateCache> pass_candidates;
    std::vector<std::uint32_t> in_range;  ///< the lights in range (ascending), or every candidate
    std::vector<const ShadingLight*> records;
    std::vector<glm::vec3> contributions;  ///< of in_range, for samplers that choose by them
    std::vector<float> pmfs;               ///< a probability per record, for samplers that weigh them
    std::vector<float> strata;             ///< the light BVH's stratified numbers
    std::vector<LightChoice> choices;      ///< and what they chose
    /// Points whose candidates came from a cache, every cache's.
    std::uint64_t cache_hits() const
    {
        std::uint64_t hits = candidates[0].hits + candidates[1].hits;
        for (const CandidateCache& c : pass_candidates) hits += c.hits;
        return hits;
    }
};

class LightSampler {
public:
    /// cutoff: what cutoff() reports.
    explicit LightSampler(const LightSamplerRow& row, float cutoff = 0) : cutoff_(cutoff), row_(&row) {}
    virtual ~LightSampler() = default;
    LightSampler(const LightSampler&) = delete;
    LightSampler& operator=(const LightSampler&) = delete;

    /// True for a sampler whose draws need a state per sample pass
    /// (make_pass): the renderer then renders the frame pass by pass, one
    /// sample of every pixel at a time, and hands each point its pass.
    virtual bool per_pass() const { return false; }
    /// The state of sample pass `sample` (a pixel's sample index) of a
    /// render with seed, made once before the pass; a pure function of
    /// (sampler, seed, sample). Null for a sampler that is not per_pass.
    virtual std::unique_ptr<const LightPass> make_pass(std::uint64_t seed, std::uint32_t sample) const
    {
        (void)seed;
        (void)sample;
        return nullptr;
    }

    /// Rebuilds the sampler for scene, a new pose of the scene it was made
    /// for with the same inputs (a sequence's next frame), into the memory
    /// it holds: it then draws exactly as make_light_sampler(scene, in)
    /// would. False (nothing changed) for a sampler that cannot; the caller
    /// then makes a new one. Throws Error as a fresh build would.
    virtual bool update(const Scene& scene, const LightSamplerInputs& in)
    {
        (void)scene;
        (void)in;
        return false;
    }

    /// Appends the draws for the point at to out (which the caller cleared),
    /// drawing from rng as it needs; returns what its lookup found.
    virtual LightLookupCount sample(const ShadingPoint& at, Rng& rng, LightScratch& scratch, LightDraws& out) const = 0;

    /// The registry row it was made from: name, summary, properties.
    const LightSamplerRow& row() const { return *row_; }
    /// The --light-cutoff it uses (given, its row's default, or chosen for
    /// the scene); 0 for a sampler without a lookup.
    float cutoff() const { return cutoff_; }
    std::string_view name() const;

    /// The light set it looks lights up in (its lookup strategy, entries and
    /// build), or null for a sampler without a lookup.
    virtual const LightSet* light_set() const { return nullptr; }
    /// The light BVH it draws from, or null.
    virtual const LightBvh* light_bvh() const { return nullptr; }
    /// The lights it looks up in lookups built every pass (make_pass),
    /// beside light_set()'s entries.
    virtual std::size_t pass_lights() const { return 0; }

protected:
    float cutoff_ = 0;

private:
    const LightSamplerRow* row_;
};

/// The lookup of the samplers that have one: fills scratch.in_range with the
/// lights in range of the point (ascending; through the camera or bounce
/// candidate cache), or with every candidate the lookup returns when
/// every_candidate (--shade-candidates); the lookup's time goes to
/// at.lookup_ticks.
LightLookupCount look_up_lights(const LightSet& set, const ShadingPoint& at, LightScratch& scratch, bool every_candidate);

/// The draws of the samplers that use the light BVH: samples draws from bvh
/// stratified over one number of rng, in one group of samples; draws of a
/// light in skip (ascending) are dropped.
void draw_from_bvh(const LightBvh& bvh, int samples, const ShadingPoint& at, Rng& rng, LightScratch& scratch,
                   std::span<const std::uint32_t> skip, LightDraws& out);

}  // namespace hbig
