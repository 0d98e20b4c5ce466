// util/image_io.h - image files in and out through OpenImageIO (DESIGN.md
// §10: the EXR output, environment maps, the generators' PNGs).
//
// OpenImageIO lives in a plugin, libhbig_oiio.so (util/oiio_plugin.cpp),
// that the first call here loads with dlopen. Debian's OpenImageIO pulls in
// some 260 shared libraries (OpenCV, FFmpeg, GDAL, DCMTK...), all bound at
// load time: linked into the program they cost every process about 0.35 s
// before main, whether it touches an image or not. Loaded here, only the
// processes that read or write an image pay (`hbig render` loads it before
// it renders, so that a missing plugin fails before the work).
//
// The plugin is found at $HBIG_OIIO_PLUGIN when that is set, else in the
// first folder of the program's library search path that holds it: its run
// path (the build tree's tracer folder, or lib/hbig beside an installed
// bin/hbig), LD_LIBRARY_PATH, the system's folders. A missing or foreign
// plugin is an Error naming the file and the variable.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hbig {

/// How a channel is stored in a file, or the type of the data handed over.
enum class PixelFormat : std::uint8_t { UInt8, UInt16, Half, Float };

/// Named attributes of an image (OpenEXR header metadata). Matrices are
/// glm's column-major storage, which is Imath's row-vector M44f layout.
struct ImageAttributes {
    std::vector<std::pair<std::string, std::string>> strings;
    std::vector<std::pair<std::string, float>> floats;
    std::vector<std::pair<std::string, int>> ints;
    std::vector<std::pair<std::string, glm::mat4>> matrices;

    /// The named attribute of each kind, or nullptr.
    const std::string* string(std::string_view name) const { return find(strings, name); }
    const float* real(std::string_view name) const { return find(floats, name); }
    const int* integer(std::string_view name) const { return find(ints, name); }
    const glm::mat4* matrix(std::string_view name) const { return find(matrices, name); }
    /// True when an attribute of any kind has this name.
    bool has(std::string_view name) const { return string(name) || real(name) || integer(name) || matrix(name); }

private:
    template <class T>
    static const T* find(const std::vector<std::pair<std::string, T>>& list, std::string_view name)
    {
        for (const auto& [k, v] : list)
            if (k == name) return &v;
        return nullptr;
    }
};

/// One image to write.
struct ImageWrite {
    std::string path;    ///< the file written
    std::string format;  ///< an OpenImageIO format name ("openexr", "png"); empty: from the path's extension
    int width = 0, height = 0, channels = 0;
    int x = 0, y = 0;                     ///< the data window's origin inside the display window
    int full_width = 0, full_height = 0;  ///< the display window; 0: the data window's size
    std::vector<std::string> channel_names;    ///< empty: the format's defaults (R, G, B, A)
    std::vector<PixelFormat> channel_formats;  ///< how each channel is stored; empty: all as data_format
    int alpha_channel = -1, z_channel = -1;
    std::string compression;  ///< empty: the format's default
    const ImageAttributes* attributes = nullptr;
    PixelFormat data_format = PixelFormat::Float;  ///< the type of data's values
    const void* data = nullptr;                    ///< channels values a pixel, rows top first
};

/// What an image file holds (its first subimage), as read.
struct ImageInfo {
    int width = 0, height = 0, depth = 0, channels = 0;
    int x = 0, y = 0, full_width = 0, full_height = 0;
    std::vector<std::string> channel_names;
    /// How each channel is stored in the file (a type OpenImageIO reads
    /// but PixelFormat does not name reads as Float).
    std::vector<PixelFormat> channel_formats;
    int alpha_channel = -1, z_channel = -1;  ///< -1: none
    /// The file's string, float, int and 4x4 float matrix attributes.
    ImageAttributes attributes;
};

/// An image read: its description and its first `read` channels as
/// floats, interleaved (read channels a pixel, rows top first).
struct ImageRead {
    ImageInfo info;
    int read = 0;
    std::vector<float> pixels;
};

/// Writes the image. Returns an empty string, or OpenImageIO's reason for
/// failing (the caller says which file and what it was for). Throws Error
/// when the plugin cannot be loaded.
std::string write_image(const ImageWrite& image);

/// Reads path's first subimage. channels_to_read sees the description
/// before any pixel is decoded and returns how many of the first channels
/// to read (it may throw to refuse the file; 0 reads no pixels); nullptr
/// reads them all. Returns an empty string, or OpenImageIO's reason for
/// failing. Throws Error when the plugin cannot be loaded.
std::string read_image(const std::string& path, const std::function<int(const ImageInfo&)>& channels_to_read, ImageRead& out);

/// Loads the plugin as the first image call would and returns where it was
/// found. Throws Error when it cannot be loaded.
std::string image_io_plugin_path();

/// The plugin's side of the interface (util/oiio_plugin.cpp): what
/// hbig_image_io_plugin(), its one exported symbol, returns.
struct ImageIoPlugin {
    /// kImageIoAbi of the build the plugin belongs to.
    std::uint32_t abi;
    std::string (*write)(const ImageWrite&);
    std::string (*read)(const std::string&, const std::function<int(const ImageInfo&)>&, ImageRead&);
};
/// Changes whenever ImageIoPlugin or the types it passes change.
inline constexpr std::uint32_t kImageIoAbi = 2;

}  // namespace hbig
