// golden_util.h - the two tiers of golden-image tests (DESIGN.md §11), shared
// by the tracer and decal suites:
//  1. same build and seed against a committed EXR, OIIO-style thresholds:
//     fail when more than 2% of the pixels differ by more than 0.004, or any
//     by more than 0.012 (relative to max(1, reference));
//  2. statistical: independent low-spp renders against a committed high-spp
//     reference, per block: honest noise passes, bias fails.
// A failure writes the render, the reference and a diff image. With
// HBIG_REGENERATE_GOLDEN set, the references are written instead (the test
// then skips).
#pragma once

#include "render/renderer.h"

#include <filesystem>
#include <functional>
#include <string>

namespace hbig::test {

bool regenerate_golden();

/// Tier 1: render against golden_dir/name.exr.
void compare_same_build(const RenderImage& render, const std::filesystem::path& golden_dir, const std::string& name);

/// Tier 2: render_seed(s) for s = 1..seeds (square images of `size`) against
/// golden_dir/name.exr, which reference() renders when regenerating; block
/// means of R+G+B within 4 standard errors, at most 5% of blocks outside.
void compare_statistical(const std::function<RenderImage(std::uint64_t seed)>& render_seed,
                         const std::function<RenderImage()>& reference, const std::filesystem::path& golden_dir,
                         const std::string& name, int size, int block = 4, int seeds = 6);

}  // namespace hbig::test
