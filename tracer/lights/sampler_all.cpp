// lights/sampler_all.cpp - `--light-sampling all`, the paper's method: every
// light in range of the point, each taken for sure (one group, pmf 1). Lights
// without range reach as far as --light-cutoff's radius (biased unless the
// cutoff is 0).
#include "lights/sampler_registry.h"

namespace hbig {
namespace {

class AllLights final : public LightSampler {
public:
    AllLights(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
        : LightSampler(row, *row.cutoff(in.cutoff)), set_(scene, cutoff_, in.lookup, in.options), every_candidate_(in.choice.shade_candidates)
    {
    }

    LightLookupCount sample(const ShadingPoint& at, Rng&, LightScratch& s, LightDraws& out) const override
    {
        const LightLookupCount found = look_up_lights(set_, at, s, every_candidate_);
        for (const std::uint32_t i : s.in_range) out.add_sure(&set_.shading(i));
        out.end_sure_group();
        return found;
    }

    /// The light set rebuilt into its memory (the cutoff is the inputs' own).
    bool update(const Scene& scene, const LightSamplerInputs& in) override
    {
        set_.rebuild(scene, cutoff_, in.lookup, in.options);
        return true;
    }

    const LightSet* light_set() const override { return &set_; }

private:
    LightSet set_;
    bool every_candidate_;
};

}  // namespace

std::unique_ptr<LightSampler> make_all_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
{
    return std::make_unique<AllLights>(row, scene, in);
}

}  // namespace hbig
