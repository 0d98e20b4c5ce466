// lights/sampler_pou.cpp - `--light-sampling pou`: a partition of unity
// between the HBIG and the light BVH. Each light without range splits its
// light by a window of the cutoff's radius r = sqrt(max(color x intensity) /
// --light-cutoff):
//
//     w(d) = clamp(1 - (d / r)^4, 0, 1)   (the near field, exactly)
//     1 - w(d)                            (the far field, drawn)
//
// The near field is every light the lookup finds within r, taken for sure
// with its window (`all`'s records: the window is glTF's range window at
// r). The far field is --light-samples draws from a light BVH over the
// lights without range whose leaves weigh each light by 1 - w(d)
// (LightBvh's near windows), so a light wholly in its near field gets no
// probability and no draw is wasted on what the near field counted (plain
// `hybrid` draws from every light and drops those in range). A draw
// contributes f (1 - w(d)) / pmf. Ranged lights belong to the near field
// whole (their own window), and to no BVH. Unbiased: the two fields sum to
// each light's f.
#include "lights/sampler_registry.h"

#include <optional>

namespace hbig {
namespace {

class PartitionOfUnity final : public LightSampler {
public:
    PartitionOfUnity(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
        : LightSampler(row, *row.cutoff(in.cutoff)),
          near_(scene, cutoff_, in.lookup, in.options),
          samples_(row.samples(in.choice))
    {
        // No cutoff: every light is near everywhere, and the far field is empty.
        if (cutoff_ > 0.0f) far_.emplace(scene, in.threads, cutoff_);
    }

    LightLookupCount sample(const ShadingPoint& at, Rng& rng, LightScratch& s, LightDraws& out) const override
    {
        const LightLookupCount found = look_up_lights(near_, at, s, false);
        for (const std::uint32_t i : s.in_range) out.add_sure(&near_.shading(i));
        out.end_sure_group();
        if (!far_) return found;
        const std::size_t count = std::size_t(samples_);
        s.strata.resize(count);
        s.choices.resize(count);
        const std::size_t drawn = far_->sample_stratified(at.hit.p, at.bsdf.transmits() ? glm::vec3(0.0f) : at.hit.ns, rng.uniform(), count, s.strata.data(), s.choices.data());
        for (std::size_t j = 0; j < drawn; ++j) {
            const LightChoice& c = s.choices[j];
            // The factor the leaf weighed it by: 1 - w(d).
            const float far = far_->far_weight(c.light, at.hit.p);
            if (far > 0.0f) out.add(&far_->shading(c.light), c.pmf / far);
        }
        out.end_group(samples_);
        return found;
    }

    const LightSet* light_set() const override { return &near_; }
    const LightBvh* light_bvh() const override { return far_ ? &*far_ : nullptr; }

private:
    LightSet near_;
    std::optional<LightBvh> far_;
    int samples_;
};

}  // namespace

std::unique_ptr<LightSampler> make_pou_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
{
    return std::make_unique<PartitionOfUnity>(row, scene, in);
}

}  // namespace hbig
