// lights/sampler_bvh.cpp - `--light-sampling bvh`: --light-samples draws from
// the light BVH over every point and spot light (lights/light_bvh.h; lights
// without range uncut), stratified over one random number so that the
// draws' descents share the nodes they pass through. Unbiased; no lookup.
#include "lights/sampler_registry.h"

#include <algorithm>

namespace hbig {
namespace {

class BvhDraws final : public LightSampler {
public:
    BvhDraws(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
        : LightSampler(row), bvh_(scene, in.threads), samples_(row.samples(in.choice))
    {
    }

    LightLookupCount sample(const ShadingPoint& at, Rng& rng, LightScratch& s, LightDraws& out) const override
    {
        draw_from_bvh(bvh_, samples_, at, rng, s, {}, out);
        return {};
    }

    const LightBvh* light_bvh() const override { return &bvh_; }

private:
    LightBvh bvh_;
    int samples_;
};

}  // namespace

void draw_from_bvh(const LightBvh& bvh, int samples, const ShadingPoint& at, Rng& rng, LightScratch& s,
                   std::span<const std::uint32_t> skip, LightDraws& out)
{
    const std::size_t count = std::size_t(samples);
    s.strata.resize(count);
    s.choices.resize(count);
    const std::size_t found = bvh.sample_stratified(at.hit.p, at.bsdf.transmits() ? glm::vec3(0.0f) : at.hit.ns, rng.uniform(), count, s.strata.data(), s.choices.data());
    for (std::size_t j = 0; j < found; ++j) {
        const LightChoice& c = s.choices[j];
        if (!std::binary_search(skip.begin(), skip.end(), c.light)) out.add(&bvh.shading(c.light), c.pmf);
    }
    out.end_group(samples);
}

std::unique_ptr<LightSampler> make_bvh_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
{
    return std::make_unique<BvhDraws>(row, scene, in);
}

}  // namespace hbig
