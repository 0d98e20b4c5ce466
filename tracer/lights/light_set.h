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

#include <glm/glm.hpp>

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
};

}  // namespace hbig
