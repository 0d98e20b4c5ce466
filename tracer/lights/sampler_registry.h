// lights/sampler_registry.h - every light sampler (DESIGN.md §7
// `--light-sampling`) as one row of one table: its name, a summary, whether
// it converges to the correct image for lights without range, whether it
// looks lights up (and so reads --lights and --light-cutoff), the options it
// reads, and its factory. Validation, the command line's choices and help,
// the EXR metadata and --stats all read this table, so a new sampler is one
// file (lights/sampler_NAME.cpp, its factory) plus one row in
// sampler_registry.cpp.
#pragma once

#include "lights/light_sampler.h"
#include "lookup/lookup.h"
#include "lookup/registry.h"
#include "scene/scene.h"

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace hbig {

/// --light-samples: the most draws a point may ask for.
inline constexpr int kMaxLightSamples = 65536;

/// The default sampler (--light-sampling): the fastest unbiased one measured
/// (docs/light-sampling.md).
inline constexpr const char* kDefaultLightSampler = "slc-one";

/// What a render asks of its light sampling.
struct LightSamplingChoice {
    std::string sampler = kDefaultLightSampler;  ///< a row's name (--light-sampling)
    /// Draws per shading point (--light-samples), for samplers that read it;
    /// none: the sampler's default (LightSamplerRow::default_samples).
    std::optional<int> samples;
    /// Shade every candidate the lookup returns, not only the lights in
    /// range (--shade-candidates): the same image, the lookup's false
    /// positives shown in the time. For samplers that accept it.
    bool shade_candidates = false;
};

/// What a sampler is built from besides the scene.
struct LightSamplerInputs {
    LightSamplingChoice choice;
    Strategy lookup{"hbig"};      ///< the lookup strategy (--lights), for samplers with a lookup
    LookupOptions options;        ///< its build options, threads included
    /// --light-cutoff, for samplers with a lookup; none: the sampler's
    /// default (LightSamplerRow::default_cutoff).
    std::optional<float> cutoff;
    unsigned threads = 0;         ///< for the light BVH's build; 0: all cores
};

struct LightSamplerRow;
using LightSamplerFactory = std::unique_ptr<LightSampler> (*)(const LightSamplerRow& row, const Scene& scene,
                                                              const LightSamplerInputs& in);

/// One row of the registry.
struct LightSamplerRow {
    std::string_view name;     ///< --light-sampling NAME
    std::string_view summary;  ///< one line for help texts
    /// Converges to the physically correct image for lights without range
    /// whatever --light-cutoff says (the others cut such lights off at the
    /// cutoff's radius unless it is 0).
    bool unbiased_without_range;
    bool needs_lookup;      ///< builds the light set: --lights and --light-cutoff apply
    bool reads_samples;     ///< --light-samples; a sampler that does not takes only 1
    bool shades_candidates; ///< accepts --shade-candidates
    int default_samples;    ///< --light-samples when not given
    /// --light-cutoff when not given: the paper's 5/256 for the samplers
    /// that cut lights off; none for stochastic culling, whose tau (a speed
    /// and noise trade, never a bias) it chooses for the scene.
    std::optional<float> default_cutoff;
    LightSamplerFactory make;

    int samples(const LightSamplingChoice& c) const { return c.samples.value_or(default_samples); }
    std::optional<float> cutoff(const std::optional<float>& given) const { return given ? given : default_cutoff; }
};

/// The table, in the order help texts, studies and tests list samplers.
std::span<const LightSamplerRow> light_sampler_table();
/// The row named name; null for an unknown name.
const LightSamplerRow* find_light_sampler(std::string_view name);
/// Every row's name, comma-separated ("all, one, ...").
std::string light_sampler_names();
/// One line per sampler (name and summary), for `hbig render --help`.
std::string light_sampler_help();

/// The row of choice, after checking what it asks (an unknown name, a
/// --light-samples the sampler does not read or out of range,
/// --shade-candidates where it does not apply). Throws Error naming the
/// command line's option.
const LightSamplerRow& check_light_sampling(const LightSamplingChoice& choice);

/// Builds the sampler of in.choice over scene (checked as above).
std::unique_ptr<LightSampler> make_light_sampler(const Scene& scene, const LightSamplerInputs& in);

}  // namespace hbig
