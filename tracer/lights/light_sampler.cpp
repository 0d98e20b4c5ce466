#include "lights/light_sampler.h"

#include "lights/sampler_registry.h"

#include "util/profile.h"

#include <cmath>

namespace hbig {

std::string_view LightSampler::name() const { return row_->name; }

LightLookupCount look_up_lights(const LightSet& set, const ShadingPoint& at, LightScratch& s, bool every_candidate)
{
    s.in_range.clear();
    LightLookupCount found;
    {
        const ProfileScope timed(at.lookup_ticks);
        found.candidates = every_candidate ? set.candidates(at.hit.p, s.in_range)
                                           : set.in_range(at.hit.p, s.candidates[at.camera_hit ? 0 : 1], s.in_range);
    }
    if (!every_candidate) {
        found.in_range = std::uint32_t(s.in_range.size());
        return found;
    }
    // Every candidate is listed; count those in range (the definition of
    // lights/light_set.h: nearer than the radius and inside a spot's cone).
    for (const std::uint32_t i : s.in_range) {
        const ShadingLight& l = set.shading(i);
        const glm::vec3 v = l.position - at.hit.p;
        const float d2 = glm::dot(v, v);
        found.in_range += d2 < l.radius * l.radius && (!l.spot || -glm::dot(l.direction, v) >= l.cos_outer * std::sqrt(d2));
    }
    return found;
}

}  // namespace hbig
