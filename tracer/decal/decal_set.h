// decal/decal_set.h - the scene's decals as lookup entries, and their
// application at a shading point (DESIGN.md §5, §6).
//
// Each decal's world box is an entry of an EntrySet (lookup/entry_set.h:
// cut to the scene geometry, culled where it misses it), as lights are.
// Entries are numbered in blend order - ascending (order, node index) - so
// a point's candidates in ascending entry number come in blend order
// whatever order the strategy (or the HBIG's Morton sort) found them in:
// every exact strategy renders the same image.
#pragma once

#include "lookup/entry_set.h"
#include "scene/scene.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <string_view>
#include <span>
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

/// A decal's place in blend order (decal_set.cpp).
struct BlendRank {
    std::uint64_t key;      ///< (order, node)
    std::uint32_t decal;    ///< its index in Scene::decals: ties break as a stable sort would
    bool operator<(const BlendRank& o) const { return key < o.key || (key == o.key && decal < o.decal); }
};

class DecalSet {
public:
    /// Builds the strategy over scene's decals (nothing is
    /// built when none reaches the geometry). Throws Error.
    DecalSet(const Scene& scene, const Strategy& strategy, const LookupOptions& options);
    /// The same as assigning DecalSet(scene, ...), into the memory this set
    /// holds (EntrySet::rebuild): a sequence's next frame. Throws Error.
    void rebuild(const Scene& scene, const Strategy& strategy, const LookupOptions& options);

    /// Blends every decal that applies at p (unit normal n, facing the
    /// arriving ray) into surface, in ascending (order, node); scratch is
    /// reused. Base colour: lerp to factor * texel by its alpha; roughness
    /// and metallic, where the decal sets them, likewise.
    DecalQuery apply(glm::vec3 p, glm::vec3 n, std::vector<std::uint32_t>& scratch, DecalSurface& surface) const;
    /// The same, the candidates kept in cache for later points of the same
    /// lookup cell (EntrySet::candidates); kept receives the decals that apply.
    DecalQuery apply(glm::vec3 p, glm::vec3 n, CandidateCache& cache, std::vector<std::uint32_t>& kept, DecalSurface& surface) const;

    /// The decals as entries: counts, bounds, the strategy and its build time.
    const EntrySet& entries() const { return entries_; }
    /// Wall time of the shared preparation (blend-order ranking, cutting
    /// and culling), in milliseconds: the same work for every strategy.
    double prepare_ms() const { return prepare_ms_; }

private:
    /// Blends, in entry order, the candidates that apply at (p, n) (copied into kept).
    DecalQuery apply_candidates(glm::vec3 p, glm::vec3 n, std::span<const std::uint32_t> candidates, std::vector<std::uint32_t>& kept,
                                DecalSurface& surface) const;
    void blend(const Decal& d, glm::vec3 local, DecalSurface& surface) const;

    /// What the test of a candidate reads, in one 64-byte line, per entry:
    /// the first three rows of world_to_local as its four columns (the local
    /// point is (c0 x + c1 y) + (c2 z + c3), the very sums of glm's mat4 *
    /// vec4, whose fourth row only makes w), and the projector axis. The
    /// Decal record (208 bytes, its matrix across two lines) is read only
    /// for the decals that apply.
    struct alignas(64) DecalTest {
        glm::vec3 c0, c1, c2, c3;
        glm::vec3 axis;
        glm::vec3 to_local(glm::vec3 p) const { return (c0 * p.x + c1 * p.y) + (c2 * p.z + c3); }
    };

    const Scene* scene_;
    EntrySet entries_;
    std::vector<DecalTest> tests_;  ///< per entry
    /// The build's scratch, kept for the next rebuild: per decal its blend
    /// rank and world box; the decals in blend order.
    PodBuffer<BlendRank> rank_;
    PodBuffer<Box> boxes_;
    PodBuffer<std::uint32_t> order_;
    double prepare_ms_ = 0;
};

/// A DecalSet when scene has decals, else nullptr (no structure, no query).
std::unique_ptr<DecalSet> make_decal_set(const Scene& scene, const Strategy& strategy, const LookupOptions& options);

}  // namespace hbig
