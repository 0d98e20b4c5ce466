// render/light_set.h - the scene's lights as lookup entries (DESIGN.md §6/§7).
//
// Each light's box (light_box of its radius) is an entry; lights whose box
// misses the scene geometry's box are culled, and the lookup's grid bounds
// are the union of the entry boxes cut to the geometry's box. A light is
// *in range* of p when its box contains p, p is nearer than its radius and,
// for a spot, inside its outer cone. in_range() returns the lights in range
// in ascending light index whatever the strategy, so every exact strategy
// renders the same image.
#pragma once

#include "lookup/lookup.h"
#include "scene/scene.h"

#include <glm/glm.hpp>

#include <memory>
#include <string>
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
};

class LightSet {
public:
    /// Builds the strategy named by spec over the lights of scene (nothing
    /// is built when no light reaches the geometry). Throws Error.
    LightSet(const Scene& scene, float cutoff, const std::string& spec, LookupOptions options);

    /// Fills out with the lights in range of p (ascending indices into
    /// Scene::lights); scratch is reused. Returns the lookup's candidate count.
    std::size_t in_range(glm::vec3 p, std::vector<std::uint32_t>& scratch, std::vector<std::uint32_t>& out) const;

    /// Fills out with every candidate the lookup returns for p, as ascending
    /// light indices, untested (--shade-candidates). Returns their count.
    std::size_t candidates(glm::vec3 p, std::vector<std::uint32_t>& scratch, std::vector<std::uint32_t>& out) const;

    const PunctualLight& light(std::uint32_t i) const { return (*lights_)[i]; }
    float radius(std::uint32_t i) const { return shading_[i].radius; }
    const ShadingLight& shading(std::uint32_t i) const { return shading_[i]; }
    /// Lights that became entries (the others are culled).
    std::size_t entries() const { return entry_light_.size(); }
    std::size_t culled() const { return lights_->size() - entries(); }
    /// The strategy, or nullptr when nothing was built.
    const Lookup* lookup() const { return lookup_.get(); }
    const Box& bounds() const { return bounds_; }

private:
    const std::vector<PunctualLight>* lights_;
    std::vector<ShadingLight> shading_;      ///< per light
    std::vector<Box> boxes_;                 ///< per entry
    std::vector<std::uint32_t> entry_light_; ///< entry -> light index, ascending
    std::unique_ptr<Lookup> lookup_;
    Box bounds_{};
    bool identity_ = false;  ///< entry i is light i (nothing culled)
};

/// The geometry's box widened by 1e-3 of its size, and by at least 8 ulps
/// of its largest coordinate (hit points recomputed from barycentrics may
/// stray a few ulps outside the vertices' box).
Box padded_geometry_box(const Box& b);

}  // namespace hbig
