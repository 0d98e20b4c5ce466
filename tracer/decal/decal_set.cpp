#include "decal/decal_set.h"

#include "render/light_set.h"

#include <algorithm>
#include <numeric>

namespace hbig {

DecalSet::DecalSet(const Scene& scene, const std::string& spec, LookupOptions options) : scene_(&scene)
{
    const std::vector<Decal>& decals = scene.decals;
    // Blend order: ascending order, ties in node order.
    std::vector<std::uint32_t> rank(decals.size());
    std::iota(rank.begin(), rank.end(), 0u);
    std::stable_sort(rank.begin(), rank.end(), [&](std::uint32_t a, std::uint32_t b) {
        return std::pair(decals[a].order, decals[a].node) < std::pair(decals[b].order, decals[b].node);
    });
    const Box geometry = padded_geometry_box(scene.bounds);
    for (std::uint32_t i : rank) {
        if (scene.meshes.empty() || !decals[i].bounds.overlaps(geometry)) continue;
        Box b = decals[i].bounds;
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = std::max(b.lo[a], geometry.lo[a]);
            b.hi[a] = std::min(b.hi[a], geometry.hi[a]);
        }
        if (boxes_.empty()) bounds_ = b;
        for (int a = 0; a < 3; ++a) {
            bounds_.lo[a] = std::min(bounds_.lo[a], b.lo[a]);
            bounds_.hi[a] = std::max(bounds_.hi[a], b.hi[a]);
        }
        boxes_.push_back(b);
        entry_decal_.push_back(i);
    }
    if (boxes_.empty()) return;
    options.hbig.bounds = bounds_;
    lookup_ = make_lookup(spec, boxes_, options);
}

DecalQuery DecalSet::apply(glm::vec3 p, glm::vec3 n, std::vector<std::uint32_t>& scratch, DecalSurface& surface) const
{
    DecalQuery q;
    if (!lookup_) return q;
    scratch.clear();
    const Vec3 v{p.x, p.y, p.z};
    q.dropped = lookup_->candidates_counting_drops(v, scratch);
    q.candidates = std::uint32_t(scratch.size());
    // Entry order is blend order: the same for every strategy.
    std::sort(scratch.begin(), scratch.end());
    for (std::uint32_t e : scratch) {
        if (!boxes_[e].contains(v)) continue;
        const Decal& d = scene_->decals[entry_decal_[e]];
        if (!d.faces(n)) continue;
        const glm::vec3 local = d.to_local(p);
        if (!Decal::inside(local)) continue;
        blend(d, local, surface);
        ++q.applied;
    }
    return q;
}

void DecalSet::blend(const Decal& d, glm::vec3 local, DecalSurface& s) const
{
    glm::vec4 c = d.base_color;
    if (d.base_color_texture >= 0) c *= scene_->textures[std::size_t(d.base_color_texture)].sample(Decal::uv(local));
    const float alpha = std::clamp(c.a, 0.0f, 1.0f);
    s.base_color = glm::mix(s.base_color, glm::vec3(c), alpha);
    if (d.roughness) s.roughness = glm::mix(s.roughness, *d.roughness, alpha);
    if (d.metallic) s.metallic = glm::mix(s.metallic, *d.metallic, alpha);
}

std::unique_ptr<DecalSet> make_decal_set(const Scene& scene, const std::string& spec, const LookupOptions& options)
{
    if (scene.decals.empty()) return nullptr;
    return std::make_unique<DecalSet>(scene, spec, options);
}

}  // namespace hbig
