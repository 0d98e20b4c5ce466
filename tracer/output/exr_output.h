// output/exr_output.h - the render as OpenEXR through OpenImageIO (DESIGN.md
// §7): beauty RGBA float, data layers float (Albedo.R/G/B, N.X/Y/Z, Z,
// LightCandidates, LightsInRange; Decals, DecalsDropped when the scene has
// decals), the crop as the data window inside the
// full display window, and metadata.
#pragma once

#include "render/image.h"
#include "render/session.h"
#include "util/atomic_file.h"
#include "util/image_io.h"

#include <glm/glm.hpp>

#include <string>
#include <utility>
#include <vector>

namespace hbig {

/// Which data layers to write next to the beauty.
struct ExrLayers {
    /// lights: LightCandidates, LightsInRange, and Sun.RGB / Environment.RGB
    /// when the image has them.
    bool albedo = true, normal = true, depth = true, lights = true;
    bool decals = true;  ///< Decals, DecalsDropped (written only when the image has them)
    /// Beauty as half floats, values clamped to +-65504 (data layers stay float).
    bool half_beauty = false;
};

/// The header's metadata (util/image_io.h).
using ExrMetadata = ImageAttributes;

/// "CxR", as --views and the metadata name a quilt.
std::string views_name(const Frame& frame);

/// The metadata of a render (DESIGN.md §7): renderTimeSeconds,
/// samplesPerPixel, worldToCamera, worldToNDC, software, and hbig:-prefixed
/// keys for the version, scene, camera, strategies, builders, sampling,
/// quilt, seed, counts and per-phase times.
ExrMetadata render_metadata(const RenderJob& job, const RenderResult& result);

/// Writes image into out's temporary file and commits it; throws OutputError.
/// Returns how many beauty values were clamped to fit half floats.
std::size_t write_exr(AtomicOutput& out, const RenderImage& image, const ExrLayers& layers, const ExrMetadata& metadata);

/// Reads an EXR's channels by name (tests and tools); throws OutputError.
struct ExrImage {
    int width = 0, height = 0, x = 0, y = 0, full_width = 0, full_height = 0;
    std::vector<std::string> channels;
    std::vector<float> pixels;  ///< interleaved, channels.size() per pixel
    ExrMetadata attributes;     ///< the header's string, float, int and matrix attributes
    /// The value of channel name at data-window pixel (i, j); throws if absent.
    float at(int i, int j, const std::string& name) const;
};
ExrImage read_exr(const std::string& path);

/// True when path holds a complete EXR of frame f: it reads whole, and its
/// hbig:frame is f (`hbig render --skip-existing`, the farm's progress).
bool complete_exr_frame(const std::string& path, int frame);

}  // namespace hbig
