#include "output/exr_assemble.h"

#include "util/atomic_file.h"
#include <hbig/error.h>
#include "util/image_io.h"

#include <algorithm>
#include <cstring>
#include <string_view>
#include <vector>

namespace hbig {

namespace {

bool summed(std::string_view name) { return name == "renderTimeSeconds" || name == "hbig:time:render_s"; }

std::string window_name(const ImageInfo& i)
{
    return "[" + std::to_string(i.x) + "," + std::to_string(i.x + i.width) + ") x [" + std::to_string(i.y) + "," +
           std::to_string(i.y + i.height) + ")";
}

/// The first attribute in which a and b differ (what one holds and the
/// other lacks too), leaving out those tiles may differ in; empty: none.
std::string first_difference(const ImageAttributes& a, const ImageAttributes& b)
{
    std::string found;
    const auto check = [&](const auto& list_a, const auto& list_b, auto lookup) {
        for (const auto& [k, v] : list_a) {
            if (!found.empty() || tile_varying_attribute(k)) continue;
            const auto* other = lookup(b, k);
            if (!other || std::memcmp(other, &v, sizeof v) != 0) found = k;
        }
        for (const auto& [k, v] : list_b)
            if (found.empty() && !tile_varying_attribute(k) && !lookup(a, k)) found = k;
    };
    for (const auto& [k, v] : a.strings) {
        if (!found.empty() || tile_varying_attribute(k)) continue;
        const std::string* other = b.string(k);
        if (!other || *other != v) found = k;
    }
    for (const auto& [k, v] : b.strings)
        if (found.empty() && !tile_varying_attribute(k) && !a.string(k)) found = k;
    check(a.floats, b.floats, [](const ImageAttributes& x, const std::string& k) { return x.real(k); });
    check(a.ints, b.ints, [](const ImageAttributes& x, const std::string& k) { return x.integer(k); });
    check(a.matrices, b.matrices, [](const ImageAttributes& x, const std::string& k) { return x.matrix(k); });
    return found;
}

}  // namespace

bool tile_varying_attribute(const std::string& name)
{
    return summed(name) || name.rfind("hbig:time:", 0) == 0 || name.rfind("oiio:", 0) == 0 || name == "DateTime" ||
           name == "hbig:decalsDropped";
}

AssembleReport assemble_tiles(std::span<const std::string> tiles, const std::string& output)
{
    if (tiles.empty()) throw Error("hbig assemble: no tiles given");
    std::vector<ImageRead> read(tiles.size());
    for (std::size_t t = 0; t < tiles.size(); ++t) {
        // The header first: a file that is not a tile of the first one's
        // render is refused before its pixels are decoded.
        const auto check = [&](const ImageInfo& info) {
            if (info.depth > 1) throw Error(tiles[t] + ": a volume image, not a tile of a render");
            if (t == 0) return info.channels;
            const ImageInfo& first = read[0].info;
            const std::string& a = tiles[0];
            if (info.full_width != first.full_width || info.full_height != first.full_height)
                throw Error(tiles[t] + ": its display window (" + std::to_string(info.full_width) + "x" + std::to_string(info.full_height) +
                            ") is not " + a + "'s (" + std::to_string(first.full_width) + "x" + std::to_string(first.full_height) +
                            "): not a tile of the same render");
            if (info.channel_names != first.channel_names || info.channel_formats != first.channel_formats ||
                info.alpha_channel != first.alpha_channel || info.z_channel != first.z_channel)
                throw Error(tiles[t] + ": its channels (names or stored types) are not " + a + "'s: not a tile of the same render");
            if (const std::string k = first_difference(first.attributes, info.attributes); !k.empty())
                throw Error(tiles[t] + ": its " + k + " differs from " + a + "'s: not a tile of the same render (scene, options and seed must match)");
            return info.channels;
        };
        if (const std::string why = read_image(tiles[t], check, read[t]); !why.empty())
            throw Error(tiles[t] + ": cannot read as an image (" + why + ")");
        const ImageInfo& i = read[t].info;
        if (i.x < 0 || i.y < 0 || i.width < 1 || i.height < 1 || i.x + i.width > i.full_width || i.y + i.height > i.full_height)
            throw Error(tiles[t] + ": its data window " + window_name(i) + " is not inside its " + std::to_string(i.full_width) + "x" +
                        std::to_string(i.full_height) + " display window");
    }
    const ImageInfo& first = read[0].info;
    const int W = first.full_width, H = first.full_height, C = first.channels;
    // Which tile holds each pixel: none twice, none missing.
    std::vector<std::int32_t> owner(std::size_t(W) * std::size_t(H), -1);
    std::vector<float> frame(std::size_t(W) * std::size_t(H) * std::size_t(C));
    for (std::size_t t = 0; t < tiles.size(); ++t) {
        const ImageInfo& i = read[t].info;
        for (int y = 0; y < i.height; ++y)
            for (int x = 0; x < i.width; ++x) {
                const std::size_t p = std::size_t(i.y + y) * std::size_t(W) + std::size_t(i.x + x);
                if (owner[p] >= 0)
                    throw Error(tiles[t] + ": its pixel (" + std::to_string(i.x + x) + ", " + std::to_string(i.y + y) + ") is also in " +
                                tiles[std::size_t(owner[p])] + ": tiles must not overlap");
                owner[p] = std::int32_t(t);
            }
        const std::size_t row = std::size_t(i.width) * std::size_t(C);
        for (int y = 0; y < i.height; ++y)
            std::copy_n(read[t].pixels.data() + std::size_t(y) * row, row,
                        frame.data() + (std::size_t(i.y + y) * std::size_t(W) + std::size_t(i.x)) * std::size_t(C));
    }
    if (const auto gap = std::find(owner.begin(), owner.end(), -1); gap != owner.end()) {
        const std::size_t p = std::size_t(gap - owner.begin());
        throw Error("hbig assemble: pixel (" + std::to_string(p % std::size_t(W)) + ", " + std::to_string(p / std::size_t(W)) +
                    ") of the " + std::to_string(W) + "x" + std::to_string(H) + " frame is in none of the " + std::to_string(tiles.size()) +
                    " tiles: a tile is missing");
    }
    // The first tile's metadata; times summed over the tiles.
    ImageAttributes meta;
    for (const auto& [k, v] : first.attributes.strings)
        if (k.rfind("oiio:", 0) != 0) meta.strings.emplace_back(k, v);
    for (const auto& [k, v] : first.attributes.floats) {
        float value = v;
        if (summed(k)) {
            value = 0;
            for (const ImageRead& r : read)
                if (const float* x = r.info.attributes.real(k)) value += *x;
        }
        meta.floats.emplace_back(k, value);
    }
    for (const auto& [k, v] : first.attributes.ints) {
        if (k.rfind("oiio:", 0) == 0) continue;
        int value = v;
        if (k == "hbig:decalsDropped") {
            value = 0;
            for (const ImageRead& r : read)
                if (const int* x = r.info.attributes.integer(k)) value += *x;
        }
        meta.ints.emplace_back(k, value);
    }
    meta.matrices = first.attributes.matrices;
    meta.ints.emplace_back("hbig:assembledTiles", int(tiles.size()));
    AtomicOutput out(output);
    ImageWrite w;
    w.path = out.temp_path();
    w.format = "openexr";
    w.width = W;
    w.height = H;
    w.channels = C;
    w.full_width = W;
    w.full_height = H;
    w.channel_names = first.channel_names;
    w.channel_formats = first.channel_formats;
    w.alpha_channel = first.alpha_channel;
    w.z_channel = first.z_channel;
    w.attributes = &meta;
    w.data_format = PixelFormat::Float;
    w.data = frame.data();
    if (const std::string why = write_image(w); !why.empty()) throw OutputError(output + ": cannot write EXR (" + why + ")");
    out.commit();
    return {W, H, tiles.size()};
}

}  // namespace hbig
