// lights/sampler_hybrid.cpp - `--light-sampling hybrid`: every light the
// lookup finds in range of --light-cutoff's radius, exactly, with its own
// falloff (the light BVH's record: its range, or none), plus --light-samples
// draws from the light BVH for the lights beyond it (a draw of a light in
// range is dropped: it was counted). Unbiased for lights without range.
#include "lights/sampler_registry.h"

namespace hbig {
namespace {

class NearAndBvh final : public LightSampler {
public:
    NearAndBvh(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
        : LightSampler(row, *row.cutoff(in.cutoff)), bvh_(scene, in.threads), set_(scene, cutoff_, in.lookup, in.options), samples_(row.samples(in.choice))
    {
    }

    LightLookupCount sample(const ShadingPoint& at, Rng& rng, LightScratch& s, LightDraws& out) const override
    {
        const LightLookupCount found = look_up_lights(set_, at, s, false);
        for (const std::uint32_t i : s.in_range) out.add_sure(&bvh_.shading(i));
        out.end_sure_group();
        draw_from_bvh(bvh_, samples_, at, rng, s, s.in_range, out);
        return found;
    }

    const LightSet* light_set() const override { return &set_; }
    const LightBvh* light_bvh() const override { return &bvh_; }

private:
    LightBvh bvh_;
    LightSet set_;
    int samples_;
};

}  // namespace

std::unique_ptr<LightSampler> make_hybrid_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
{
    return std::make_unique<NearAndBvh>(row, scene, in);
}

}  // namespace hbig
