// render/image.h - a rendered window: one float array per layer (DESIGN.md
// §7), what the renderer fills and the EXR writer reads.
#pragma once

#include <vector>

namespace hbig {

/// A pixel rectangle [x0, x1) x [y0, y1) of the full frame.
struct PixelBounds {
    int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    int width() const { return x1 - x0; }
    int height() const { return y1 - y0; }
};

/// The rendered window, one float array per layer, row-major.
struct RenderImage {
    int full_width = 0, full_height = 0;
    PixelBounds bounds;
    std::vector<float> rgba;              ///< 4 per pixel; alpha = fraction of samples that hit
    std::vector<float> albedo, normal;    ///< 3 per pixel, averaged over hitting samples
    std::vector<float> depth;             ///< averaged over hitting samples; +inf where none hit
    std::vector<float> candidates, in_range;  ///< averaged over samples
    /// Decals applied / dropped by a lossy lookup at the first hit, averaged
    /// over samples; empty when the scene has no decals.
    std::vector<float> decals, decals_dropped;
    /// Direct light at the first hit from the directional lights, and from
    /// the environment (the environment itself where a sample missed), 3 per
    /// pixel averaged over samples; empty when the scene has no directional
    /// light / the render no environment.
    std::vector<float> sun, environment;
};

}  // namespace hbig
