// bench/frames.h - what the rendering studies of `hbig bench` (lights,
// decals, ablation, error) share on top of bench/render.h: their options
// (--work, --scene, --paper and the lookup options), the lookups those ask
// render_with for, and their frames (path traced, multi-view), by size:
// --quick tiny, the default, --paper the paper's.
#pragma once

#include "bench/render.h"
#include "bench/study.h"

#include <nlohmann/json.hpp>

#include <string>

namespace hbig::bench {

/// The options of a rendering study.
struct RenderStudyOptions : StudyOptions {
    std::string work = "bench_work";  ///< --work: scattered scenes, made once and reused
    std::string scene;                ///< --scene: base scene (empty: the built-in atrium)
    bool paper = false;               ///< --paper: the paper's frame sizes
};

/// Declares the study options (lookup options `which`; --threads is the
/// build and render threads, default 2, and --build defaults to cpu), then
/// --work, --scene and --paper.
void add_render_study_options(CLI::App* cmd, RenderStudyOptions& o,
                              const LookupOptionSet& which = {LookupOptionSet::Build | LookupOptionSet::Resolution |
                                                              LookupOptionSet::Toggles});

/// The lookups as the options ask for them (builder, Vulkan device, HBIG
/// options, threads), light strategy hbig and no decals.
Strategies strategies(const RenderStudyOptions& o);

/// The path-traced frame of a study (1 spp, max depth 1, every light in range sampled).
Frame path_frame(const RenderStudyOptions& o);
/// The multi-view frame of a study (multiview_frame: a quilt of small views).
Frame quilt_frame(const RenderStudyOptions& o);

/// "8x4 views of 128x128, 1 spp, max depth 0, no shadows, ...".
std::string frame_name(const Frame& f);
/// The frame for a study's context.
nlohmann::json frame_json(const Frame& f);

}  // namespace hbig::bench
