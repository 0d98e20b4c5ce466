#include "lights/light_set.h"

#include "lights/light.h"
#include "util/sort_distinct.h"

#include <algorithm>
#include <cmath>

namespace hbig {

namespace {

std::vector<float> radii(const Scene& scene, float cutoff)
{
    std::vector<float> r(scene.lights.size());
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = light_radius(scene.lights[i], cutoff);
    return r;
}

}  // namespace

LightSet::LightSet(const Scene& scene, float cutoff, const Strategy& strategy, const LookupOptions& options)
    : LightSet(scene.lights, radii(scene, cutoff), {scene.bounds, !scene.meshes.empty()}, strategy, options)
{
}

LightSet::LightSet(std::span<const PunctualLight> lights, std::span<const float> radius, const EntryBounds& where, const Strategy& strategy,
                   const LookupOptions& options)
{
    const std::size_t n = lights.size();
    shading_.resize(n);
    std::vector<Box> boxes(n);
    std::vector<std::uint32_t> order;  // lights with a radius, in light order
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
    entries_ = EntrySet(boxes, order, where, strategy, options);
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
    out.clear();
    const Vec3 q{p.x, p.y, p.z};
    // Tested in the strategy's order, then sorted: ascending light order (and
    // entries are numbered in light order), so sums are the same whatever
    // order the strategy reported candidates in; sorting the ~40% in range
    // costs a fraction of sorting every candidate.
    // The tests' loads miss the cache (a shading record a candidate, in
    // random order): asked for all at once, they overlap.
    for (std::uint32_t e : candidates) __builtin_prefetch(&shading_[entries_.item(e)]);
    // A point light's box needs no load of its own: its entry box is
    // light_box (rounded outwards by at least 4 ulps, scene/light.cpp) cut
    // to the entry set's cut box, and a point nearer than the radius in
    // float arithmetic is inside light_box (a coordinate outside it differs
    // from the light's by more than the radius after rounding, so its square
    // alone reaches radius^2). So for a point light "in its entry box and
    // nearer than the radius" is exactly "in the cut box and nearer than the
    // radius"; a spot's box is tighter than its sphere's and is read.
    const Box& cut = entries_.cut_box();
    // Without branches: about half the candidates pass each test, in no
    // order a predictor could learn, so every light is tested whole and
    // written, and the count moves on only for those in range.
    out.resize(candidates.size());
    std::size_t n = 0;
    for (std::uint32_t e : candidates) {
        const std::uint32_t i = entries_.item(e);
        const ShadingLight& l = shading_[i];
        const Box& b = l.spot ? entries_.box(e) : cut;
        const glm::vec3 v = p - l.position;
        const float d2 = glm::dot(v, v);
        // The box test of Box::contains, the range and the spot's cone, as
        // one expression of non-short-circuit ANDs.
        const bool in = (q.x >= b.lo.x) & (q.x <= b.hi.x) & (q.y >= b.lo.y) & (q.y <= b.hi.y) & (q.z >= b.lo.z) & (q.z <= b.hi.z) &
                        (d2 < l.radius * l.radius) & (!l.spot | !(glm::dot(l.direction, v) < l.cos_outer * std::sqrt(d2)));
        out[n] = i;
        n += in;
    }
    out.resize(n);
    sort_distinct(out);
}

std::size_t LightSet::candidates(glm::vec3 p, std::vector<std::uint32_t>& out) const
{
    entries_.sorted_candidates(Vec3{p.x, p.y, p.z}, out);
    if (!entries_.identity())
        for (std::uint32_t& e : out) e = entries_.item(e);  // still ascending: lights are entries in light order
    return out.size();
}

}  // namespace hbig
