#include "lights/light_set.h"

#include "lights/light.h"

#include <algorithm>
#include <cmath>

namespace hbig {

LightSet::LightSet(const Scene& scene, float cutoff, const Strategy& strategy, const LookupOptions& options)
{
    rebuild(scene, cutoff, strategy, options);
}

LightSet::LightSet(std::span<const PunctualLight> lights, std::span<const float> radius, const EntryBounds& where, const Strategy& strategy,
                   const LookupOptions& options)
{
    rebuild(lights, radius, where, strategy, options);
}

void LightSet::rebuild(const Scene& scene, float cutoff, const Strategy& strategy, const LookupOptions& options)
{
    std::vector<float> r = std::move(radius_);  // rebuild(lights, ...) below reads it while filling the others
    r.resize(scene.lights.size());
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = light_radius(scene.lights[i], cutoff);
    rebuild(scene.lights, r, {scene.bounds, !scene.meshes.empty()}, strategy, options);
    radius_ = std::move(r);
}

void LightSet::rebuild(std::span<const PunctualLight> lights, std::span<const float> radius, const EntryBounds& where,
                       const Strategy& strategy, const LookupOptions& options)
{
    const std::size_t n = lights.size();
    shading_.resize(n);
    std::vector<Box>& boxes = boxes_;
    boxes.resize(n);
    std::vector<std::uint32_t>& order = order_;  // lights with a radius, in light order
    order.clear();
    order.reserve(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        const PunctualLight& l = lights[i];
        ShadingLight& sl = shading_[i];
        sl = {l.position, radius[i], l.intensity, l.cos_outer, l.direction, l.cos_inner, l.type == LightType::Spot, i};
        if (!(sl.radius > 0.0f)) continue;
        // No cutoff (radius +inf): an unbounded box, which the entry set cuts
        // to the geometry like every other box.
        boxes[i] = light_box(l, sl.radius);
        order.push_back(i);
    }
    entries_.rebuild(boxes, order, where, strategy, options);
}

std::size_t LightSet::in_range(glm::vec3 p, std::vector<std::uint32_t>& scratch, std::vector<std::uint32_t>& out) const
{
    entries_.candidates(Vec3{p.x, p.y, p.z}, scratch);
    test(p, scratch, out);
    return scratch.size();
}

std::size_t LightSet::in_range(glm::vec3 p, CandidateCache& cache, std::vector<std::uint32_t>& out) const
{
    const std::vector<std::uint32_t>& candidates = entries_.candidates(Vec3{p.x, p.y, p.z}, cache);
    test(p, candidates, out);
    return candidates.size();
}

void LightSet::test(glm::vec3 p, std::span<const std::uint32_t> candidates, std::vector<std::uint32_t>& out) const
{
    test_in_range(
        entries_, p, candidates, [&](std::uint32_t i) -> const ShadingLight& { return shading_[i]; },
        [&](std::uint32_t i) { return shading_[i].radius * shading_[i].radius; }, out);
}

std::size_t LightSet::candidates(glm::vec3 p, std::vector<std::uint32_t>& out) const
{
    entries_.sorted_candidates(Vec3{p.x, p.y, p.z}, out);
    if (!entries_.identity())
        for (std::uint32_t& e : out) e = entries_.item(e);  // still ascending: lights are entries in light order
    return out.size();
}

}  // namespace hbig
