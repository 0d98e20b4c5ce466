// lights/light_set.h - the scene's lights as lookup entries (DESIGN.md §6/§7).
//
// Each light's box (light_box of its radius) is an entry of an EntrySet, in
// light order: lights without a positive radius or whose box misses the
// scene geometry are culled (lookup/entry_set.h). A light is *in range* of
// p when its box contains p, p is nearer than its radius and, for a spot,
// inside its outer cone. in_range() returns the lights in range in
// ascending light index whatever the strategy, so every exact strategy
// renders the same image.
#pragma once

#include "lookup/entry_set.h"
#include "scene/scene.h"
#include "util/sort_distinct.h"

#include <glm/glm.hpp>

#include <cmath>

#include <span>
#include <string_view>
#include <vector>

namespace hbig {

/// What shading reads of a light, in one 64-byte line (next-event
/// estimation touches one per candidate, in random order).
struct alignas(64) ShadingLight {
    glm::vec3 position{0.0f};
    float radius = 0;  ///< light_radius: the cutoff
    glm::vec3 intensity{0.0f};
    float cos_outer = 0;
    glm::vec3 direction{0.0f, 0.0f, -1.0f};
    float cos_inner = 1;
    bool spot = false;
    std::uint32_t light = 0;  ///< its index into Scene::lights (a shadow ray's alpha key)
};

/// The in-range test (above) of candidates, entries of entries, at p, into
/// out as ascending items: record(i) is item i's shading record and
/// radius2(i) its radius squared. LightSet's test (radius: its record's),
/// and stochastic culling's (a pass's radii), so every exact strategy finds
/// the same lights for both.
template <class Record, class Radius2>
void test_in_range(const EntrySet& entries, glm::vec3 p, std::span<const std::uint32_t> candidates, Record record, Radius2 radius2,
                   std::vector<std::uint32_t>& out)
{
    out.clear();
    const Vec3 q{p.x, p.y, p.z};
    // Tested in the strategy's order, then sorted: ascending item order (and
    // entries are numbered in item order), so sums are the same whatever
    // order the strategy reported candidates in; sorting the ~40% in range
    // costs a fraction of sorting every candidate.
    // The tests' loads miss the cache (a shading record a candidate, in
    // random order): asked for all at once, they overlap.
    for (std::uint32_t e : candidates) __builtin_prefetch(&record(entries.item(e)));
    // A point light's box needs no load of its own: its entry box is
    // light_box (rounded outwards by at least 4 ulps, scene/light.cpp) cut
    // to the entry set's cut box, and a point nearer than the radius in
    // float arithmetic is inside light_box (a coordinate outside it differs
    // from the light's by more than the radius after rounding, so its square
    // alone reaches radius^2). So for a point light "in its entry box and
    // nearer than the radius" is exactly "in the cut box and nearer than the
    // radius"; a spot's box is tighter than its sphere's and is read.
    const Box& cut = entries.cut_box();
    // Without branches: about half the candidates pass each test, in no
    // order a predictor could learn, so every light is tested whole and
    // written, and the count moves on only for those in range.
    out.resize(candidates.size());
    std::size_t n = 0;
    for (std::uint32_t e : candidates) {
        const std::uint32_t i = entries.item(e);
        const ShadingLight& l = record(i);
        const Box& b = l.spot ? entries.box(e) : cut;
        const glm::vec3 v = p - l.position;
        const float d2 = glm::dot(v, v);
        // The box test of Box::contains, the range and the spot's cone, as
        // one expression of non-short-circuit ANDs.
        const bool in = (q.x >= b.lo.x) & (q.x <= b.hi.x) & (q.y >= b.lo.y) & (q.y <= b.hi.y) & (q.z >= b.lo.z) & (q.z <= b.hi.z) &
                        (d2 < radius2(i)) & (!l.spot | !(glm::dot(l.direction, v) < l.cos_outer * std::sqrt(d2)));
        out[n] = i;
        n += in;
    }
    out.resize(n);
    sort_distinct(out);
}

class LightSet {
public:
    /// No lights, no lookup.
    LightSet() = default;
    /// Builds the strategy over the lights of scene (nothing
    /// is built when no light reaches the geometry). Throws Error.
    LightSet(const Scene& scene, float cutoff, const Strategy& strategy, const LookupOptions& options);
    /// The same over lights (a scene's, with its geometry's bounds), light i's
    /// radius being radius[i] in place of light_radius's: a light without a
    /// positive one is culled.
    LightSet(std::span<const PunctualLight> lights, std::span<const float> radius, const EntryBounds& where, const Strategy& strategy,
             const LookupOptions& options);

    /// The same as assigning LightSet(scene, ...) or LightSet(lights, ...),
    /// into the memory this set holds (EntrySet::rebuild): a sequence's
    /// next frame. Throws Error.
    void rebuild(const Scene& scene, float cutoff, const Strategy& strategy, const LookupOptions& options);
    void rebuild(std::span<const PunctualLight> lights, std::span<const float> radius, const EntryBounds& where,
                 const Strategy& strategy, const LookupOptions& options);

    /// Fills out with the lights in range of p (ascending indices into
    /// Scene::lights); scratch is reused. Returns the lookup's candidate count.
    std::size_t in_range(glm::vec3 p, std::vector<std::uint32_t>& scratch, std::vector<std::uint32_t>& out) const;
    /// The same, the candidates kept in cache for the next point of the same
    /// lookup cell (EntrySet::candidates): a thread's run of shading points.
    std::size_t in_range(glm::vec3 p, CandidateCache& cache, std::vector<std::uint32_t>& out) const;

    /// Fills out with every candidate the lookup returns for p, as ascending
    /// light indices, untested (--shade-candidates). Returns their count.
    std::size_t candidates(glm::vec3 p, std::vector<std::uint32_t>& out) const;

    const ShadingLight& shading(std::uint32_t i) const { return shading_[i]; }
    /// The lights as entries: counts, bounds, the strategy and its build time.
    const EntrySet& entries() const { return entries_; }

private:
    /// The in-range test of candidates (entries) at p, into out, ascending.
    void test(glm::vec3 p, std::span<const std::uint32_t> candidates, std::vector<std::uint32_t>& out) const;

    std::vector<ShadingLight> shading_;  ///< per light
    EntrySet entries_;
    std::vector<Box> boxes_;             ///< the build's scratch: per light, its box
    std::vector<std::uint32_t> order_;   ///< the build's scratch: the lights with a radius
    std::vector<float> radius_;          ///< the build's scratch: per light, light_radius
};

}  // namespace hbig
