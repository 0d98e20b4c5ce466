// output/exr_assemble.h - tiles of one render (crops that keep the full
// display window: --cropwindow, --pixelbounds) pasted into the whole frame
// (`hbig assemble`, the farm's assembly step; docs/farm.md).
//
// The tiles must be of the same render: the same display window, channels
// (names, order, stored types, alpha and depth channels) and metadata, but
// for what differs between the parts of one render (kTileVaryingAttributes:
// times; hbig:decalsDropped, summed). Their data windows must cover the
// display window exactly: no pixel missing, none twice. The frame keeps
// the first tile's metadata and channel types, so its pixels are the
// tiles' bit for bit, and a render in tiles assembles to the very image
// the whole render writes (times aside).
#pragma once

#include <span>
#include <string>

namespace hbig {

/// What differs between the tiles of one render: their times (the frame
/// gets the sum of renderTimeSeconds and hbig:time:render_s, the first
/// tile's others) and OpenImageIO's own notes (oiio:...).
bool tile_varying_attribute(const std::string& name);

/// What assemble_tiles did.
struct AssembleReport {
    int width = 0, height = 0;  ///< the display window
    std::size_t tiles = 0;
};

/// Pastes the tiles into output (written atomically). Throws Error naming
/// the tile and what is wrong (not an EXR, another render's, a gap, an
/// overlap), OutputError when output cannot be written.
AssembleReport assemble_tiles(std::span<const std::string> tiles, const std::string& output);

}  // namespace hbig
