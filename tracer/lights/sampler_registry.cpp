#include "lights/sampler_registry.h"

#include "lights/light.h"

#include <hbig/error.h>

#include <array>

namespace hbig {

// Each sampler's factory, in its own file (lights/sampler_NAME.cpp).
std::unique_ptr<LightSampler> make_all_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in);
std::unique_ptr<LightSampler> make_one_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in);
std::unique_ptr<LightSampler> make_bvh_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in);
std::unique_ptr<LightSampler> make_hybrid_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in);
std::unique_ptr<LightSampler> make_pou_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in);
std::unique_ptr<LightSampler> make_slc_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in);
std::unique_ptr<LightSampler> make_slc_one_sampler(const LightSamplerRow& row, const Scene& scene, const LightSamplerInputs& in);

namespace {

// name, summary, unbiased without range, lookup, --light-samples, --shade-candidates, default samples, default cutoff, factory
const std::array<LightSamplerRow, 7> kTable{{
    {"all", "every light in range of the point (the paper's method; lights without range cut off at --light-cutoff: biased)", false,
     true, false, true, 1, kDefaultLightCutoff, make_all_sampler},
    {"one", "--light-samples lights in range, each drawn in proportion to its unshadowed contribution (cut off as `all`: biased)",
     false, true, true, true, 1, kDefaultLightCutoff, make_one_sampler},
    {"bvh", "--light-samples lights drawn from a light BVH over every light (no cutoff, no lookup)", true, false, true, false, 1,
     kDefaultLightCutoff, make_bvh_sampler},
    {"hybrid", "every light in range exactly, with its own falloff, plus --light-samples light BVH draws beyond them", true, true,
     true, false, 1, kDefaultLightCutoff, make_hybrid_sampler},
    {"pou", "partition of unity: the lights within the cutoff exactly, windowed, plus --light-samples light BVH draws weighted by "
            "the window's rest (none wasted on the near lights)",
     true, true, true, false, 8, kDefaultLightCutoff, make_pou_sampler},
    {"slc", "stochastic light culling: every light within a random radius per pass, weighted by its inverse probability", true,
     true, false, false, 1, std::nullopt, make_slc_sampler},
    {"slc-one", "stochastic light culling, then --light-samples of the lights in range drawn by their weighted contribution "
                "(the default)",
     true, true, true, false, 8, std::nullopt, make_slc_one_sampler},
}};

}  // namespace

std::span<const LightSamplerRow> light_sampler_table() { return kTable; }

const LightSamplerRow* find_light_sampler(std::string_view name)
{
    for (const LightSamplerRow& row : kTable)
        if (row.name == name) return &row;
    return nullptr;
}

namespace {

/// The names of the rows that pass keep, comma-separated.
template <class Keep>
std::string names_of(Keep keep)
{
    std::string names;
    for (const LightSamplerRow& row : kTable)
        if (keep(row)) names += (names.empty() ? "" : ", ") + std::string(row.name);
    return names;
}

}  // namespace

std::string light_sampler_names()
{
    return names_of([](const LightSamplerRow&) { return true; });
}

std::string light_sampler_help()
{
    std::string help;
    for (const LightSamplerRow& row : kTable) help += "  " + std::string(row.name) + ": " + std::string(row.summary) + "\n";
    return help;
}

const LightSamplerRow& check_light_sampling(const LightSamplingChoice& choice)
{
    const LightSamplerRow* row = find_light_sampler(choice.sampler);
    if (!row) throw Error("--light-sampling " + choice.sampler + ": unknown sampler (known: " + light_sampler_names() + ")");
    const int samples = row->samples(choice);
    if (samples < 1 || samples > kMaxLightSamples) throw Error("--light-samples: expected 1.." + std::to_string(kMaxLightSamples));
    if (choice.samples && samples != 1 && !row->reads_samples)
        throw Error("--light-samples " + std::to_string(samples) + ": --light-sampling " + choice.sampler +
                    " takes every light it finds once (samplers that draw: " +
                    names_of([](const LightSamplerRow& r) { return r.reads_samples; }) + ")");
    if (choice.shade_candidates && !row->shades_candidates)
        throw Error("--shade-candidates: --light-sampling " + choice.sampler + " does not shade a lookup's candidates (samplers that do: " +
                    names_of([](const LightSamplerRow& r) { return r.shades_candidates; }) + ")");
    return *row;
}

std::unique_ptr<LightSampler> make_light_sampler(const Scene& scene, const LightSamplerInputs& in)
{
    const LightSamplerRow& row = check_light_sampling(in.choice);
    return row.make(row, scene, in);
}

}  // namespace hbig
