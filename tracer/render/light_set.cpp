#include "render/light_set.h"
#include "lookup/registry.h"

#include "scene/light.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hbig {

Box padded_geometry_box(const Box& b)
{
    const float size = std::max({b.hi.x - b.lo.x, b.hi.y - b.lo.y, b.hi.z - b.lo.z, 1e-3f});
    // At least 8 ulps of the largest coordinate: far from the origin a hit
    // point strays by whole ulps, and 1e-3 of the size may round to nothing.
    const float far = std::max({std::fabs(b.lo.x), std::fabs(b.lo.y), std::fabs(b.lo.z), std::fabs(b.hi.x), std::fabs(b.hi.y),
                                std::fabs(b.hi.z)});
    const float pad = std::max(size * 1e-3f, 8.0f * std::numeric_limits<float>::epsilon() * far);
    return {{b.lo.x - pad, b.lo.y - pad, b.lo.z - pad}, {b.hi.x + pad, b.hi.y + pad, b.hi.z + pad}};
}

LightSet::LightSet(const Scene& scene, float cutoff, const std::string& spec, LookupOptions options)
    : lights_(&scene.lights)
{
    const Box geometry = padded_geometry_box(scene.bounds);
    shading_.resize(scene.lights.size());
    bool any = false;
    for (std::uint32_t i = 0; i < scene.lights.size(); ++i) {
        const PunctualLight& l = scene.lights[i];
        ShadingLight& sl = shading_[i];
        sl = {l.position, light_radius(l, cutoff), l.intensity, l.cos_outer, l.direction, l.cos_inner, l.type == LightType::Spot};
        const Box b = light_box(l, sl.radius);
        if (scene.meshes.empty() || !(sl.radius > 0.0f) || !b.overlaps(geometry)) continue;
        if (!any) bounds_ = b;
        any = true;
        for (int a = 0; a < 3; ++a) {
            bounds_.lo[a] = std::min(bounds_.lo[a], b.lo[a]);
            bounds_.hi[a] = std::max(bounds_.hi[a], b.hi[a]);
        }
        boxes_.push_back(b);
        entry_light_.push_back(i);
    }
    if (boxes_.empty()) return;
    for (int a = 0; a < 3; ++a) {
        bounds_.lo[a] = std::max(bounds_.lo[a], geometry.lo[a]);
        bounds_.hi[a] = std::min(bounds_.hi[a], geometry.hi[a]);
    }
    options.hbig.bounds = bounds_;
    lookup_ = make_lookup(spec, boxes_, options);
    identity_ = entry_light_.size() == scene.lights.size();  // nothing culled: entry i is light i
}

std::size_t LightSet::in_range(glm::vec3 p, std::vector<std::uint32_t>& scratch, std::vector<std::uint32_t>& out) const
{
    out.clear();
    if (!lookup_) return 0;
    scratch.clear();
    const Vec3 q{p.x, p.y, p.z};
    lookup_->candidates(q, scratch);
    // Ascending entry order is ascending light order: sums are then the same
    // whatever order the strategy reported candidates in.
    std::sort(scratch.begin(), scratch.end());
    for (std::uint32_t e : scratch) {
        if (!boxes_[e].contains(q)) continue;
        const std::uint32_t i = entry_light_[e];
        const ShadingLight& l = shading_[i];
        const glm::vec3 v = p - l.position;
        const float d2 = glm::dot(v, v);
        if (!(d2 < l.radius * l.radius)) continue;
        if (l.spot && glm::dot(l.direction, v) < l.cos_outer * std::sqrt(d2)) continue;
        out.push_back(i);
    }
    return scratch.size();
}

std::size_t LightSet::candidates(glm::vec3 p, std::vector<std::uint32_t>& scratch, std::vector<std::uint32_t>& out) const
{
    (void)scratch;
    out.clear();
    if (!lookup_) return 0;
    lookup_->candidates(Vec3{p.x, p.y, p.z}, out);
    std::sort(out.begin(), out.end());
    if (!identity_)
        for (std::uint32_t& e : out) e = entry_light_[e];  // ascending: entry_light_ is
    return out.size();
}

}  // namespace hbig
