// util/oiio_plugin.cpp - libhbig_oiio.so, the one place that links
// OpenImageIO: image writes and reads for util/image_io.h, which loads it.
#include "util/image_io.h"
#include "util/png_check.h"

#include <OpenImageIO/imageio.h>

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace hbig {
namespace {

OIIO::TypeDesc type_of(PixelFormat f)
{
    switch (f) {
    case PixelFormat::UInt8: return OIIO::TypeDesc::UINT8;
    case PixelFormat::UInt16: return OIIO::TypeDesc::UINT16;
    case PixelFormat::Half: return OIIO::TypeDesc::HALF;
    case PixelFormat::Float: break;
    }
    return OIIO::TypeDesc::FLOAT;
}

/// "" when the file at path reads back whole as the image w described, else
/// why not. A writer may put a small file's bytes on disk only when it
/// closes it (OpenEXR does), and a failure there is not always reported by
/// close(): reading the file back is what sees it (a full disk, a file-size
/// limit). An OpenEXR file is decoded, every scanline of every channel, a
/// few rows at a time (OpenEXR reports a short file by exception); a PNG is
/// checked for its end chunk (libpng reports errors by longjmp, which a
/// decode of a cut-short file in OpenImageIO does not survive cleanly);
/// another format, its header.
std::string read_back(const std::string& path, const std::string& format, const ImageWrite& w)
{
    if (format == "png") return whole_png(path) ? std::string() : "the file written is incomplete (no PNG end chunk)";
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        const std::string why = OIIO::geterror();
        return "the file written does not read back" + (why.empty() ? std::string() : ": " + why);
    }
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width != w.width || spec.height != w.height || spec.nchannels != w.channels)
        return "the file written reads back as another image";
    if (format != "openexr") return {};
    constexpr std::size_t kChunkBytes = std::size_t(8) << 20;
    const std::size_t row = std::size_t(spec.width) * std::size_t(spec.nchannels) * sizeof(float);
    const int rows = int(std::clamp<std::size_t>(kChunkBytes / std::max<std::size_t>(row, 1), 1, std::size_t(spec.height)));
    std::vector<float> buffer(std::size_t(rows) * std::size_t(spec.width) * std::size_t(spec.nchannels));
    for (int y = spec.y; y < spec.y + spec.height; y += rows) {
        const int end = std::min(y + rows, spec.y + spec.height);
        if (!in->read_scanlines(0, 0, y, end, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, buffer.data())) {
            const std::string why = in->geterror();
            return "the file written is incomplete" + (why.empty() ? std::string() : ": " + why);
        }
    }
    in->close();
    return {};
}

std::string write(const ImageWrite& w)
{
    if (!w.data || w.width <= 0 || w.height <= 0 || w.channels <= 0) return "nothing to write";
    if (!w.channel_names.empty() && int(w.channel_names.size()) != w.channels) return "channel names do not match the channel count";
    if (!w.channel_formats.empty() && int(w.channel_formats.size()) != w.channels) return "channel formats do not match the channel count";
    OIIO::ImageSpec spec(w.width, w.height, w.channels, type_of(w.data_format));
    if (!w.channel_formats.empty()) {
        spec.channelformats.clear();
        for (PixelFormat f : w.channel_formats) spec.channelformats.push_back(type_of(f));
        spec.format = spec.channelformats.front();
    }
    spec.x = w.x;
    spec.y = w.y;
    spec.full_x = 0;
    spec.full_y = 0;
    spec.full_width = w.full_width > 0 ? w.full_width : w.width;
    spec.full_height = w.full_height > 0 ? w.full_height : w.height;
    if (!w.channel_names.empty()) spec.channelnames = w.channel_names;
    if (w.alpha_channel >= 0) spec.alpha_channel = w.alpha_channel;
    spec.z_channel = w.z_channel;
    if (!w.compression.empty()) spec.attribute("compression", w.compression);
    if (const ImageAttributes* a = w.attributes) {
        for (const auto& [k, v] : a->strings) spec.attribute(k, v);
        for (const auto& [k, v] : a->floats) spec.attribute(k, v);
        for (const auto& [k, v] : a->ints) spec.attribute(k, v);
        for (const auto& [k, m] : a->matrices) spec.attribute(k, OIIO::TypeMatrix44, glm::value_ptr(m));
    }
    auto file = w.format.empty() ? OIIO::ImageOutput::create(w.path) : OIIO::ImageOutput::create(w.format);
    if (!file) {
        const std::string why = OIIO::geterror();
        return why.empty() ? "no writer for this format" : why;
    }
    if (!file->open(w.path, spec) || !file->write_image(type_of(w.data_format), w.data) || !file->close()) {
        const std::string why = file->geterror();
        return why.empty() ? "the write failed" : why;
    }
    const std::string format = file->format_name();
    file.reset();  // whatever the writer still held is on disk, or failed
    return read_back(w.path, format, w);
}

/// The PixelFormat of a stored channel type (types it does not name: Float).
PixelFormat format_of(OIIO::TypeDesc t)
{
    if (t == OIIO::TypeDesc::UINT8) return PixelFormat::UInt8;
    if (t == OIIO::TypeDesc::UINT16) return PixelFormat::UInt16;
    if (t == OIIO::TypeDesc::HALF) return PixelFormat::Half;
    return PixelFormat::Float;
}

void copy_attributes(const OIIO::ImageSpec& spec, ImageAttributes& out)
{
    for (const OIIO::ParamValue& p : spec.extra_attribs) {
        const std::string name = p.name().string();
        const OIIO::TypeDesc t = p.type();
        if (t == OIIO::TypeDesc::STRING)
            out.strings.emplace_back(name, p.get_string());
        else if (t == OIIO::TypeDesc::FLOAT)
            out.floats.emplace_back(name, p.get_float());
        else if (t == OIIO::TypeDesc::INT)
            out.ints.emplace_back(name, p.get_int());
        else if (t == OIIO::TypeMatrix44) {
            glm::mat4 m;
            std::memcpy(glm::value_ptr(m), p.data(), sizeof(m));
            out.matrices.emplace_back(name, m);
        }
    }
}

std::string read(const std::string& path, const std::function<int(const ImageInfo&)>& channels_to_read, ImageRead& out)
{
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        const std::string why = OIIO::geterror();
        return why.empty() ? "cannot open" : why;
    }
    const OIIO::ImageSpec& spec = in->spec();
    out = {};
    ImageInfo& info = out.info;
    info.width = spec.width;
    info.height = spec.height;
    info.depth = spec.depth;
    info.channels = spec.nchannels;
    info.x = spec.x;
    info.y = spec.y;
    info.full_width = spec.full_width;
    info.full_height = spec.full_height;
    info.channel_names = spec.channelnames;
    for (int c = 0; c < spec.nchannels; ++c) info.channel_formats.push_back(format_of(spec.channelformat(c)));
    info.alpha_channel = spec.alpha_channel;
    info.z_channel = spec.z_channel;
    copy_attributes(spec, info.attributes);
    const int wanted = channels_to_read ? channels_to_read(info) : spec.nchannels;
    out.read = std::clamp(wanted, 0, spec.nchannels);
    if (out.read == 0 || spec.width <= 0 || spec.height <= 0) return {};
    out.pixels.resize(std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(std::max(spec.depth, 1)) * std::size_t(out.read));
    if (!in->read_image(0, 0, 0, out.read, OIIO::TypeDesc::FLOAT, out.pixels.data())) {
        const std::string why = in->geterror();
        return why.empty() ? "cannot read the pixels" : why;
    }
    in->close();
    return {};
}

const ImageIoPlugin kPlugin{kImageIoAbi, &write, &read};

}  // namespace
}  // namespace hbig

extern "C" __attribute__((visibility("default"))) const hbig::ImageIoPlugin* hbig_image_io_plugin() { return &hbig::kPlugin; }
