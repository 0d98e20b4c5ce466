// lights/sampler_one.cpp - `--light-sampling one`: --light-samples draws
// among the lights in range, each chosen in proportion to its unshadowed
// contribution (the sum of its channels). Unbiased for the lights in range;
// lights without range are cut off at --light-cutoff's radius as in `all`.
#include "lights/light_eval.h"
#include "lights/sampler_registry.h"

namespace hbig {
namespace {

class OneInRange final : public LightSampler {
public:
    OneInRange(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
        : LightSampler(row, *row.cutoff(in.cutoff)),
          set_(scene, cutoff_, in.lookup, in.options),
          samples_(row.samples(in.choice)),
          every_candidate_(in.choice.shade_candidates)
    {
    }

    LightLookupCount sample(const ShadingPoint& at, Rng& rng, LightScratch& s, LightDraws& out) const override
    {
        const LightLookupCount found = look_up_lights(set_, at, s, every_candidate_);
        // Every light's unshadowed contribution, four at a time: what the
        // draws choose by.
        const std::size_t n = s.in_range.size();
        s.records.clear();
        for (const std::uint32_t i : s.in_range) s.records.push_back(&set_.shading(i));
        s.contributions.resize(n);
        unshadowed_batch(s.records, at.hit, at.wo, at.bsdf, s.contributions.data());
        float total = 0.0f;
        for (const glm::vec3& c : s.contributions) total += channel_sum(c);
        if (total > 0.0f)  // otherwise nothing is drawn (and no number used)
            for (int j = 0; j < samples_; ++j) {
                const float u = rng.uniform() * total;
                float run = 0.0f;
                std::size_t chosen = n;
                for (std::size_t k = 0; k < n; ++k) {
                    const float w = channel_sum(s.contributions[k]);
                    if (w <= 0.0f) continue;
                    chosen = k;
                    run += w;
                    if (u < run) break;
                }
                if (chosen == n) continue;
                out.add(s.records[chosen], channel_sum(s.contributions[chosen]) / total);
            }
        out.end_group(samples_);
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
    int samples_;
    bool every_candidate_;
};

}  // namespace

std::unique_ptr<LightSampler> make_one_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in)
{
    return std::make_unique<OneInRange>(row, scene, in);
}

}  // namespace hbig
