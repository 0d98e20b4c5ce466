// decal/decal_set.h - the scene's decals as lookup entries, and their
// application at a shading point (DESIGN.md §5, §6).
//
// Each decal's world box, cut to the scene geometry's (padded) box, is an
// entry; decals whose box misses the geometry are culled, and the grid
// bounds are the union of the entries (as for lights). Entries are numbered
// in blend order - ascending (order, node index) - so sorting a point's
// candidates by entry index gives the blend order whatever order the
// strategy (or the HBIG's Morton sort) reported them in: every exact
// strategy renders the same image.
#pragma once

#include "lookup/lookup.h"
#include "scene/scene.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hbig {

/// The surface values decals may change.
struct DecalSurface {
    glm::vec3 base_color;
    float roughness, metallic;
};

/// What one decal query found at a shading point.
struct DecalQuery {
    std::uint32_t candidates = 0;  ///< the lookup's candidates
    std::uint32_t applied = 0;     ///< decals that applied (blended)
    std::uint32_t dropped = 0;     ///< containing entries a lossy strategy dropped (embree-anyhit:K)
};

class DecalSet {
public:
    /// Builds the strategy named by spec over scene's decals (nothing is
    /// built when none reaches the geometry). Throws Error.
    DecalSet(const Scene& scene, const std::string& spec, LookupOptions options);

    /// Blends every decal that applies at p (unit normal n, facing the
    /// arriving ray) into surface, in ascending (order, node); scratch is
    /// reused. Base colour: lerp to factor * texel by its alpha; roughness
    /// and metallic, where the decal sets them, likewise.
    DecalQuery apply(glm::vec3 p, glm::vec3 n, std::vector<std::uint32_t>& scratch, DecalSurface& surface) const;

    /// Decals that became entries (the others are culled).
    std::size_t entries() const { return entry_decal_.size(); }
    std::size_t culled() const { return scene_->decals.size() - entries(); }
    /// The strategy, or nullptr when nothing was built.
    const Lookup* lookup() const { return lookup_.get(); }
    const Box& bounds() const { return bounds_; }
    /// Wall time of the shared preparation (blend-order ranking, cutting
    /// and culling), in milliseconds: the same work for every strategy.
    double prepare_ms() const { return prepare_ms_; }
    /// Wall time of make_lookup over the entries (0 when nothing was built).
    double lookup_build_ms() const { return lookup_build_ms_; }

private:
    void blend(const Decal& d, glm::vec3 local, DecalSurface& surface) const;

    const Scene* scene_;
    PodBuffer<Box> boxes_;                  ///< per entry, in blend order
    PodBuffer<std::uint32_t> entry_decal_;  ///< entry -> index into Scene::decals
    std::unique_ptr<Lookup> lookup_;
    Box bounds_{};
    double prepare_ms_ = 0, lookup_build_ms_ = 0;
};

/// A DecalSet when scene has decals, else nullptr (no structure, no query).
std::unique_ptr<DecalSet> make_decal_set(const Scene& scene, const std::string& spec, const LookupOptions& options);

}  // namespace hbig
