// The file side of glTF loading: the GLB container, URIs and tinygltf's
// file system access, checked before tinygltf reads anything.
#include "scene/gltf_model.h"
#include "scene/gltf_compression.h"
#include "scene/gltf_json.h"
#include "scene/decal.h"
#include "scene/gltf_nodes.h"
#include "scene/gltf_schema.h"
#include "scene/gltf_validate.h"

#include "util/atomic_file.h"
#include "util/prefault.h"

#include <nlohmann/json.hpp>
#include <stb_image.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <webp/decode.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <new>
#include <optional>
#include <sstream>

namespace hbig {
namespace {

namespace fs = std::filesystem;
using json::element;
using json::items;
using json::member;

constexpr std::uint32_t kGlbMagic = 0x46546C67;     // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;    // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942;     // "BIN\0"
constexpr std::size_t kGlbHeader = 12, kChunkHeader = 8;
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t(1) << 32;  // glTF's own limit

/// A file's bytes in memory followed by at least simdjson's padding of
/// zeros, which the parser may read past the JSON's end. The memory is
/// mapped, asked for in huge pages and touched on every thread first
/// (util/prefault.h), and the file read into it: a copy, so a file changed
/// meanwhile cannot fault the reader.
class FileBytes {
public:
    explicit FileBytes(const fs::path& file)
    {
        std::error_code ec;
        if (!fs::is_regular_file(file, ec)) throw SceneError(file.string() + ": no such file");
        const std::uintmax_t size = fs::file_size(file, ec);
        if (ec || size > kMaxFileBytes) throw SceneError(file.string() + ": cannot read (or larger than 4 GiB)");
        size_ = std::size_t(size);
        const long page = sysconf(_SC_PAGESIZE);
        mapped_ = (size_ + simdjson::SIMDJSON_PADDING + std::size_t(page) - 1) / std::size_t(page) * std::size_t(page);
        void* base = mmap(nullptr, mapped_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
        if (base == MAP_FAILED) throw SceneError(file.string() + ": cannot read (no memory for " + std::to_string(size_) + " bytes)");
        data_ = static_cast<char*>(base);
        prefault(data_, mapped_);  // huge pages, touched on every thread, before pread copies into them
        const int fd = open(file.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) throw SceneError(file.string() + ": cannot read");
        std::size_t at = 0;
        while (at < size_) {
            const ssize_t got = pread(fd, data_ + at, size_ - at, off_t(at));
            if (got <= 0) break;
            at += std::size_t(got);
        }
        const bool ok = at == size_;
        close(fd);
        if (!ok) throw SceneError(file.string() + ": cannot read");
    }
    ~FileBytes()
    {
        if (data_) munmap(data_, mapped_);
    }
    FileBytes(const FileBytes&) = delete;
    FileBytes& operator=(const FileBytes&) = delete;

    char* data() { return data_; }
    std::size_t size() const { return size_; }
    std::string_view view() const { return {data_, size_}; }

private:
    char* data_ = nullptr;
    std::size_t size_ = 0, mapped_ = 0;
};

std::uint32_t read_u32(std::string_view b, std::size_t at)
{
    std::uint32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;  // glTF is little-endian, as is every machine this builds on
}

/// The GLB container's JSON text (in the file's bytes), where its chunk
/// ends (padded to 4 bytes), and the BIN chunk's size, after checking every
/// length.
struct GlbChunks {
    std::string_view json;
    std::size_t json_end = 0;
    std::size_t bin_bytes = 0;
    bool has_bin = false;
};

GlbChunks parse_glb(std::string_view b, const std::string& name)
{
    if (b.size() < kGlbHeader + kChunkHeader)
        throw SceneError(name + ": truncated GLB (" + std::to_string(b.size()) + " bytes, header needs 20)");
    if (read_u32(b, 0) != kGlbMagic) throw SceneError(name + ": not a GLB file (bad magic)");
    if (read_u32(b, 4) != 2) throw SceneError(name + ": GLB version " + std::to_string(read_u32(b, 4)) + " (only 2 is supported)");
    const std::uint64_t length = read_u32(b, 8);
    if (length > b.size())
        throw SceneError(name + ": truncated GLB (header says " + std::to_string(length) + " bytes, file has " +
                         std::to_string(b.size()) + ")");
    if (length < b.size())
        throw SceneError(name + ": GLB header says " + std::to_string(length) + " bytes, file has " + std::to_string(b.size()));
    const std::uint64_t json_len = read_u32(b, 12);
    if (read_u32(b, 16) != kChunkJson) throw SceneError(name + ": GLB's first chunk is not JSON");
    if (json_len > length - kGlbHeader - kChunkHeader)
        throw SceneError(name + ": truncated GLB (JSON chunk of " + std::to_string(json_len) + " bytes runs past the end)");
    GlbChunks c;
    c.json = b.substr(kGlbHeader + kChunkHeader, std::size_t(json_len));
    const std::uint64_t next = kGlbHeader + kChunkHeader + ((json_len + 3) & ~std::uint64_t(3));
    c.json_end = std::size_t(std::min<std::uint64_t>(next, length));
    if (next + kChunkHeader <= length) {
        const std::uint64_t bin_len = read_u32(b, std::size_t(next));
        if (read_u32(b, std::size_t(next + 4)) == kChunkBin) {
            if (bin_len > length - next - kChunkHeader)
                throw SceneError(name + ": truncated GLB (BIN chunk of " + std::to_string(bin_len) + " bytes runs past the end)");
            c.bin_bytes = std::size_t(bin_len);
            c.has_bin = true;
        }
    }
    return c;
}

std::string percent_decode(const std::string& s)
{
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
            out += char(std::stoi(s.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            out += s[i];
        }
    }
    return out;
}

/// A URI may be a data: URI or a relative path inside the scene's folder.
void check_uri(const std::string& uri, const fs::path& base, const std::string& where)
{
    if (uri.rfind("data:", 0) == 0) return;
    const std::string path = percent_decode(uri);
    const std::string quoted = where + " '" + uri + "'";
    if (path.empty()) throw SceneError(quoted + ": empty URI");
    if (path.find('\0') != std::string::npos) throw SceneError(quoted + ": NUL in URI");
    if (path[0] == '/' || path[0] == '\\' || (path.size() > 1 && path[1] == ':'))
        throw SceneError(quoted + ": absolute paths are not allowed (URIs must stay in the scene's folder)");
    const std::size_t colon = path.find(':'), slash = path.find('/');
    if (colon != std::string::npos && (slash == std::string::npos || colon < slash))
        throw SceneError(quoted + ": URI schemes other than data: are not allowed");
    std::size_t start = 0;
    while (start <= path.size()) {
        std::size_t end = path.find_first_of("/\\", start);
        if (end == std::string::npos) end = path.size();
        if (path.compare(start, end - start, "..") == 0)
            throw SceneError(quoted + ": '..' is not allowed (URIs must stay in the scene's folder)");
        start = end + 1;
    }
    std::error_code ec;
    // Symbolic links resolved first: a link inside the folder may not lead out of it.
    const fs::path real = fs::canonical(base / path, ec);
    if (!ec) {
        const fs::path real_base = fs::canonical(base, ec);
        const auto [bi, pi] = std::mismatch(real_base.begin(), real_base.end(), real.begin(), real.end());
        if (!ec && bi != real_base.end())
            throw SceneError(quoted + ": resolves to " + real.string() + ", outside the scene's folder (URIs must stay in it)");
    }
    if (!fs::is_regular_file(base / path, ec)) throw SceneError(quoted + ": file not found");
}

std::uint64_t json_uint(const element& o, const char* key, std::uint64_t fallback, const std::string& where)
{
    const std::optional<element> v = member(o, key);
    if (!v) return fallback;
    if (!v->is_uint64()) throw SceneError(where + "." + key + ": must be a non-negative integer");
    return v->get_uint64().value_unsafe();
}

std::string text(const element& e) { return std::string(e.get_string().value_unsafe()); }

/// The image extensions whose images hbig cannot decode: not implemented, but
/// when only used, a texture falls back to its own source. (EXT_texture_webp
/// is read: libwebp decodes its images.)
constexpr std::array<std::string_view, 2> kImageExtensions = {"KHR_texture_basisu", "MSFT_texture_dds"};

/// What tinygltf reads before our validation can run: buffer and image URIs,
/// and the buffer views that images decode from.
/// extensionsRequired and extensionsUsed (DESIGN.md §6): a required
/// extension the renderer does not implement is refused naming it (before
/// tinygltf or the validation trip over data it cannot read); an
/// unknown used one gets one warning. Both must be arrays of unique strings.
void check_extensions(const element& j, const std::string& name, std::vector<std::string>* warnings)
{
    const auto names = [&](const char* key) {
        std::vector<std::string> out;
        const std::optional<element> list = member(j, key);
        if (!list) return out;
        if (!list->is_array()) throw SceneError(name + ": " + key + ": must be an array of strings");
        std::size_t i = 0;
        for (const element e : json::as_array(*list)) {
            if (!e.is_string()) throw SceneError(name + ": " + key + "[" + std::to_string(i) + "]: must be a string");
            out.push_back(text(e));
            ++i;
        }
        return out;
    };
    const std::vector<std::string> required = names("extensionsRequired");
    const std::vector<std::string> used = names("extensionsUsed");
    const auto supported = [](const std::string& ext) {
        for (std::string_view s : supported_extensions())
            if (s == ext) return true;
        return false;
    };
    for (std::size_t i = 0; i < required.size(); ++i)
        if (!supported(required[i]))
            throw SceneError(name + ": extensionsRequired[" + std::to_string(i) + "]: the file requires " + required[i] +
                             ", which hbig does not implement");
    std::vector<std::string> warned;
    for (const std::string& ext : used) {
        if (supported(ext) || std::find(warned.begin(), warned.end(), ext) != warned.end()) continue;
        warned.push_back(ext);
        if (!warnings) continue;
        const bool image = std::find(kImageExtensions.begin(), kImageExtensions.end(), ext) != kImageExtensions.end();
        warnings->push_back(name + ": extensionsUsed: " + ext + " is not implemented; " +
                            (image ? "textures use their fallback source (texture.source)" : "what it adds is ignored"));
    }
}

/// Data URIs tinygltf can decode (others make it fail with a vague message).
void check_image_data_uris(const element& j, const std::string& name)
{
    const std::vector<element> images = items(j, "images");
    for (std::size_t i = 0; i < images.size(); ++i) {
        const std::optional<element> u = member(images[i], "uri");
        if (!u) continue;
        const std::string uri = text(*u);
        if (uri.rfind("data:", 0) != 0) continue;
        const std::string type = uri.substr(5, uri.find_first_of(";,") - 5);
        const auto readable = {"image/png", "image/jpeg", "image/bmp", "image/gif", "application/octet-stream"};
        if (std::find(readable.begin(), readable.end(), type) == readable.end())
            throw SceneError(name + ": images[" + std::to_string(i) + "].uri: a data: URI of type '" + type +
                         "' cannot be read (image/png or image/jpeg can; put other images in a file or a bufferView)");
    }
}

/// placeholders: EXT_meshopt_compression's buffers without data
/// (scene/gltf_compression.h), which need no uri.
void precheck_json(const element& j, const fs::path& base, const GlbChunks* glb, const std::vector<bool>& placeholders,
                   const std::string& name)
{
    const auto array = [&](const char* key) {
        const std::optional<element> a = member(j, key);
        if (a && !a->is_array()) throw SceneError(name + ": " + key + ": must be an array");
        return items(j, key);
    };
    const std::vector<element> buffers = array("buffers");
    std::vector<std::uint64_t> declared;
    for (std::size_t i = 0; i < buffers.size(); ++i) {
        const std::string where = name + ": buffers[" + std::to_string(i) + "]";
        if (!buffers[i].is_object()) throw SceneError(where + ": must be an object");
        declared.push_back(json_uint(buffers[i], "byteLength", 0, where));
        if (const std::optional<element> uri = member(buffers[i], "uri")) {
            if (!uri->is_string()) throw SceneError(where + ".uri: must be a string");
            check_uri(text(*uri), base, where + ".uri");
        } else if (placeholders[i]) {
            // Filled by the compressed buffer views that decode into it.
        } else if (!glb || i != 0 || !glb->has_bin) {
            throw SceneError(where + ": no uri and no GLB BIN chunk");
        } else if (declared.back() > glb->bin_bytes) {
            throw SceneError(where + ": byteLength " + std::to_string(declared.back()) + " exceeds the GLB BIN chunk (" +
                             std::to_string(glb->bin_bytes) + " bytes)");
        }
    }
    const std::vector<element> views = array("bufferViews");
    for (std::size_t i = 0; i < views.size(); ++i) {
        const std::string where = name + ": bufferViews[" + std::to_string(i) + "]";
        if (!views[i].is_object()) throw SceneError(where + ": must be an object");
        const std::uint64_t buffer = json_uint(views[i], "buffer", ~std::uint64_t(0), where);
        if (buffer >= declared.size()) throw SceneError(where + ".buffer: index out of range");
        const std::uint64_t offset = json_uint(views[i], "byteOffset", 0, where);
        const std::uint64_t length = json_uint(views[i], "byteLength", 0, where);
        if (offset > declared[buffer] || length > declared[buffer] - offset)
            throw SceneError(where + ": byteOffset " + std::to_string(offset) + " + byteLength " + std::to_string(length) +
                             " exceeds buffers[" + std::to_string(buffer) + "] (" + std::to_string(declared[buffer]) + " bytes)");
    }
    const std::vector<element> images = array("images");
    for (std::size_t i = 0; i < images.size(); ++i) {
        const std::string where = name + ": images[" + std::to_string(i) + "]";
        if (!images[i].is_object()) throw SceneError(where + ": must be an object");
        if (const std::optional<element> uri = member(images[i], "uri")) {
            if (!uri->is_string()) throw SceneError(where + ".uri: must be a string");
            check_uri(text(*uri), base, where + ".uri");
        } else if (const std::uint64_t view = json_uint(images[i], "bufferView", ~std::uint64_t(0), where); view >= views.size()) {
            throw SceneError(where + ".bufferView: index out of range");
        } else if (!views[view]["extensions"]["EXT_meshopt_compression"].error()) {
            // tinygltf decodes images while it loads, before the views are decompressed.
            throw SceneError(where + ".bufferView: bufferViews[" + std::to_string(view) +
                             "] is compressed with EXT_meshopt_compression, which hbig decodes for geometry and animation, not images");
        }
    }
}

/// tinygltf's file access, confined to the scene's folder (a second line of
/// defence behind check_uri).
struct Sandbox {
    fs::path base;
    bool inside(const std::string& path) const
    {
        const fs::path p = fs::weakly_canonical(fs::path(path));
        const fs::path b = fs::weakly_canonical(base);
        auto [bi, pi] = std::mismatch(b.begin(), b.end(), p.begin(), p.end());
        return bi == b.end();
    }
};

bool sandbox_exists(const std::string& path, void* user)
{
    std::error_code ec;
    return static_cast<Sandbox*>(user)->inside(path) && fs::is_regular_file(path, ec);
}

std::string sandbox_expand(const std::string& path, void*) { return path; }

bool sandbox_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user)
{
    if (!static_cast<Sandbox*>(user)->inside(path)) {
        if (err) *err += "refusing to read outside the scene's folder: " + path + "\n";
        return false;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        if (err) *err += "cannot read " + path + "\n";
        return false;
    }
    out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    return true;
}

bool sandbox_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*)
{
    if (err) *err += "writing is not allowed while loading\n";
    return false;
}

/// The format of image bytes stb cannot decode but a glTF extension brings
/// (EXT_texture_webp, KHR_texture_basisu, MSFT_texture_dds), by signature,
/// mime type or file name; empty for anything else.
std::string extension_image_format(const tinygltf::Image& im, const unsigned char* bytes, int size)
{
    const auto starts = [&](std::string_view magic, std::size_t at = 0) {
        return std::size_t(size) >= at + magic.size() && std::memcmp(bytes + at, magic.data(), magic.size()) == 0;
    };
    const auto ends = [&](std::string_view suffix) {
        return im.uri.size() >= suffix.size() && im.uri.compare(im.uri.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if ((starts("RIFF") && starts("WEBP", 8)) || im.mimeType == "image/webp" || ends(".webp")) return "image/webp";
    if (starts("\xABKTX 20\xBB\r\n\x1A\n") || im.mimeType == "image/ktx2" || ends(".ktx2")) return "image/ktx2";
    if (starts("DDS ") || im.mimeType == "image/vnd-ms.dds" || ends(".dds")) return "image/vnd-ms.dds";
    return {};
}

/// tinygltf's image callback: stb decodes, as in tinygltf's own loader; an
/// image of a format only an image extension brings stays empty, its
/// mimeType saying which (gltf_image_undecoded), and the texture falls back.
/// What images may cost (DESIGN.md §9): an image no material or decal
/// reaches is not decoded; one is refused past kMaxImagePixels, and the
/// file past a total that this machine's memory holds (decoded texels are
/// converted to float RGBA, 16 bytes a pixel, beside the 4 of the decode).
struct ImageBudget {
    static constexpr std::uint64_t kMaxImagePixels = std::uint64_t(1) << 28;  // 16384 x 16384
    static constexpr double kBytesPerPixel = 20;
    std::string file;
    std::vector<bool> used;  ///< per image: a texture of a material or a decal reads it
    std::uint64_t total_pixels = 0, max_total_pixels = 0;
};

/// Every integer under an "index" key inside v (the textureInfos of a
/// material, or of an HBIG_decal extension, whatever extension holds them).
void collect_texture_indices(const element& v, std::vector<std::int64_t>& out)
{
    if (v.is_object()) {
        for (const auto field : json::as_object(v)) {
            if (field.key == "index" && field.value.is_int64()) out.push_back(field.value.get_int64().value_unsafe());
            else collect_texture_indices(field.value, out);
        }
    } else if (v.is_array()) {
        for (const element e : json::as_array(v)) collect_texture_indices(e, out);
    }
}

/// The images some material or decal reads, through their textures' source
/// or an image extension's source.
std::vector<bool> used_images(const element& j)
{
    const std::vector<element> images = items(j, "images"), textures = items(j, "textures");
    std::vector<std::int64_t> refs;
    for (const element& m : items(j, "materials")) collect_texture_indices(m, refs);
    if (const std::optional<element> nodes = member(j, "nodes"); nodes && nodes->is_array())
        for (const element n : json::as_array(*nodes))
            if (const auto d = n["extensions"][kDecalExtension]; !d.error()) collect_texture_indices(d.value_unsafe(), refs);
    std::vector<bool> used(images.size(), false);
    const auto mark = [&](const element& t, const char* key) {
        if (const std::optional<element> v = member(t, key); v && v->is_int64()) {
            const std::int64_t i = v->get_int64().value_unsafe();
            if (i >= 0 && std::size_t(i) < used.size()) used[std::size_t(i)] = true;
        }
    };
    for (std::int64_t r : refs) {
        if (r < 0 || std::size_t(r) >= textures.size()) continue;  // refused later, by index
        const element& t = textures[std::size_t(r)];
        mark(t, "source");
        if (const std::optional<element> ext = member(t, "extensions"); ext && ext->is_object())
            for (const auto field : json::as_object(*ext)) mark(field.value, "source");
    }
    return used;
}

bool load_image(tinygltf::Image* image, int index, std::string* err, std::string* warn, int width, int height,
                const unsigned char* bytes, int size, void* user)
{
    ImageBudget& budget = *static_cast<ImageBudget*>(user);
    if (index >= 0 && std::size_t(index) < budget.used.size() && !budget.used[std::size_t(index)]) {
        // Read by nothing: a 1 x 1 stand-in, never decoded.
        image->width = image->height = 1;
        image->component = 4;
        image->bits = 8;
        image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
        image->image.assign(4, 0);
        return true;
    }
    int w = 0, h = 0, comp = 0;
    const std::string which = "images[" + std::to_string(index) + "]";
    const bool webp = size >= 12 && std::memcmp(bytes, "RIFF", 4) == 0 && std::memcmp(bytes + 8, "WEBP", 4) == 0;
    if (webp) {
        // EXT_texture_webp: libwebp reads the size from the header, which the
        // budget checks before anything is decoded.
        if (!WebPGetInfo(bytes, std::size_t(size), &w, &h)) {
            if (err) *err += which + ": WebP data libwebp cannot read (a broken or truncated file)";
            return false;
        }
    } else if (!stbi_info_from_memory(bytes, size, &w, &h, &comp)) {
        w = h = 0;  // stb's decode below says why
    }
    if (w > 0 && h > 0) {
        const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h);
        if (pixels > ImageBudget::kMaxImagePixels) {
            if (err) *err += which + ": " + std::to_string(w) + "x" + std::to_string(h) + " is more than " +
                             std::to_string(ImageBudget::kMaxImagePixels) + " pixels, hbig's limit for one image";
            return false;
        }
        budget.total_pixels += pixels;
        if (budget.max_total_pixels && budget.total_pixels > budget.max_total_pixels) {
            if (err) *err += which + ": the images would decode to " + std::to_string(budget.total_pixels) +
                             " pixels, more than this machine's memory holds (" + std::to_string(budget.max_total_pixels) + ")";
            return false;
        }
    }
    if (webp) {
        // Decoded to 8-bit RGBA (a WebP without alpha reads alpha 255).
        image->width = w;
        image->height = h;
        image->component = 4;
        image->bits = 8;
        image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
        image->image.resize(std::size_t(w) * std::size_t(h) * 4);
        if (!WebPDecodeRGBAInto(bytes, std::size_t(size), image->image.data(), image->image.size(), w * 4)) {
            if (err) *err += which + ": WebP data libwebp cannot decode (a broken or truncated file)";
            image->image.clear();
            return false;
        }
        if (image->mimeType.empty()) image->mimeType = "image/webp";
        return true;
    }
    std::string why;
    if (tinygltf::LoadImageData(image, index, &why, warn, width, height, bytes, size, nullptr)) return true;
    const std::string format = extension_image_format(*image, bytes, size);
    if (format.empty()) {
        if (err) *err += why;
        return false;
    }
    image->mimeType = format;
    image->width = image->height = image->component = image->bits = 0;
    image->image.clear();
    return true;
}

std::string one_line(std::string s)
{
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    for (char& c : s)
        if (c == '\n') c = ';';
    return s;
}

/// Arrays and objects nested deeper than this are refused by the parser:
/// tinygltf turns `extras` into its Value recursively, so 20,000 levels
/// would overflow the stack.
constexpr std::size_t kMaxJsonDepth = 512;

/// Reads nothing, to find where a text simdjson refused goes wrong: nlohmann
/// names the byte, simdjson only what.
struct ErrorSeeker : nlohmann::json_sax<nlohmann::json> {
    std::string where;
    bool null() override { return true; }
    bool boolean(bool) override { return true; }
    bool number_integer(number_integer_t) override { return true; }
    bool number_unsigned(number_unsigned_t) override { return true; }
    bool number_float(number_float_t, const string_t&) override { return true; }
    bool string(string_t&) override { return true; }
    bool binary(binary_t&) override { return true; }
    bool start_object(std::size_t) override { return true; }
    bool key(string_t&) override { return true; }
    bool end_object() override { return true; }
    bool start_array(std::size_t) override { return true; }
    bool end_array() override { return true; }
    bool parse_error(std::size_t byte, const std::string&, const nlohmann::detail::exception& e) override
    {
        std::string what = e.what();
        if (const std::size_t colon = what.find(": "); colon != std::string::npos) what = what.substr(colon + 2);
        where = "at byte " + std::to_string(byte) + ": " + what;
        return false;
    }
};

/// The parsed JSON text of a glTF file, which must be an object.
element parse_json(simdjson::dom::parser& parser, std::string_view json, const std::string& name)
{
    if (const auto e = parser.allocate(json.size(), kMaxJsonDepth); e)
        throw SceneError(name + ": cannot parse " + std::to_string(json.size()) + " bytes of JSON (" + simdjson::error_message(e) + ")");
    // The DOM takes about 1.5 times the text in fresh memory (structural
    // indexes, tape, strings): asked for in huge pages, a million decals
    // parse in about half the time. simdjson 3 allocates the document on the
    // first parse; allocated here, its buffers can be advised first.
    if (const auto e = parser.doc.allocate(json.size()); e)
        throw SceneError(name + ": cannot parse " + std::to_string(json.size()) + " bytes of JSON (" + simdjson::error_message(e) + ")");
    advise_huge_pages(parser.doc.tape.get(), json.size() * sizeof(std::uint64_t));  // within each buffer's capacity
    advise_huge_pages(parser.doc.string_buf.get(), json.size());
    advise_huge_pages(parser.implementation->structural_indexes.get(), json.size() * sizeof(std::uint32_t));
    element doc;
    if (const auto e = parser.parse(json.data(), json.size(), false).get(doc); e) {
        if (e == simdjson::DEPTH_ERROR)
            throw SceneError(name + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
        ErrorSeeker seeker;
        nlohmann::json::sax_parse(json, &seeker);
        throw SceneError(name + ": invalid JSON " + (seeker.where.empty() ? std::string() : seeker.where + " ") + "(" +
                         simdjson::error_message(e) + ")");
    }
    if (!doc.is_object()) throw SceneError(name + ": the glTF JSON is not an object");
    return doc;
}

/// A GLB whose JSON chunk is json, followed by the file's own BIN chunk: the
/// header and JSON written just before where the file's JSON chunk ends, in
/// the file's bytes (json is never longer than the JSON it is made from,
/// save for numbers written longer; then it is a copy). Returns the GLB's
/// first byte and size.
std::pair<const unsigned char*, std::size_t> glb_with_json(FileBytes& bytes, const GlbChunks& glb, std::string json,
                                                             std::string& copy)
{
    json.resize((json.size() + 3) & ~std::size_t(3), ' ');
    const std::size_t tail = bytes.size() - glb.json_end;
    const auto header = [&](char* at) {
        const std::uint32_t words[5] = {kGlbMagic, 2, std::uint32_t(kGlbHeader + kChunkHeader + json.size() + tail),
                                        std::uint32_t(json.size()), kChunkJson};
        std::memcpy(at, words, sizeof words);
        std::memcpy(at + kGlbHeader + kChunkHeader, json.data(), json.size());
    };
    if (kGlbHeader + kChunkHeader + json.size() <= glb.json_end) {
        const std::size_t start = glb.json_end - json.size() - kGlbHeader - kChunkHeader;
        header(bytes.data() + start);
        return {reinterpret_cast<const unsigned char*>(bytes.data() + start), bytes.size() - start};
    }
    copy.resize(kGlbHeader + kChunkHeader + json.size() + tail);
    header(copy.data());
    std::memcpy(copy.data() + kGlbHeader + kChunkHeader + json.size(), bytes.data() + glb.json_end, tail);
    return {reinterpret_cast<const unsigned char*>(copy.data()), copy.size()};
}

}  // namespace

bool gltf_image_undecoded(const tinygltf::Image& image)
{
    return image.image.empty() && (image.mimeType == "image/webp" || image.mimeType == "image/ktx2" || image.mimeType == "image/vnd-ms.dds");
}

std::span<const std::string_view> supported_extensions()
{
    static constexpr std::string_view kSupported[] = {"EXT_meshopt_compression",
                                                      "EXT_texture_webp",
                                                      "KHR_draco_mesh_compression",
                                                      "KHR_lights_punctual",
                                                      "KHR_materials_clearcoat",
                                                      "KHR_materials_emissive_strength",
                                                      "KHR_materials_ior",
                                                      "KHR_materials_pbrSpecularGlossiness",
                                                      "KHR_materials_sheen",
                                                      "KHR_materials_specular",
                                                      "KHR_materials_transmission",
                                                      "KHR_materials_unlit",
                                                      "KHR_materials_volume",
                                                      "KHR_mesh_quantization",
                                                      "KHR_texture_transform",
                                                      kDecalExtension};
    return kSupported;
}

GltfDocument read_gltf_document(const fs::path& file, std::vector<std::string>* warnings)
{
    const std::string name = file.string();
    FileBytes bytes(file);
    const bool binary = bytes.size() >= 4 && read_u32(bytes.view(), 0) == kGlbMagic;
    if (!binary && file.extension() == ".glb") parse_glb(bytes.view(), name);  // throws the precise reason
    GlbChunks glb;
    if (binary) glb = parse_glb(bytes.view(), name);
    // One parse of the JSON (simdjson); the checks read it, and nodes,
    // scenes and lights go from it into the model (scene/gltf_nodes.h).
    // tinygltf reads the rest, a document that no longer grows with them.
    GltfDocument doc{std::make_unique<simdjson::dom::parser>(), {}, {}};
    doc.root = parse_json(*doc.parser, binary ? glb.json : bytes.view(), name);
    const element& j = doc.root;
    const fs::path base = file.has_parent_path() ? file.parent_path() : fs::path(".");
    check_extensions(j, name, warnings);
    check_gltf_schema(j, name);
    check_image_data_uris(j, name);
    const TinygltfStandIns stand_ins = tinygltf_stand_ins(j, binary && glb.has_bin);
    precheck_json(j, base, binary ? &glb : nullptr, stand_ins.buffers, name);

    Sandbox sandbox{base};
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({&sandbox_exists, &sandbox_expand, &sandbox_read, &sandbox_write, &sandbox});
    ImageBudget budget;
    budget.file = name;
    budget.used = used_images(j);
    const double memory = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
    budget.max_total_pixels = memory > 0 ? std::uint64_t(memory / ImageBudget::kBytesPerPixel) : 0;
    loader.SetImageLoader(&load_image, &budget);
    tinygltf::Model& model = doc.model;
    std::string err, warn;
    bool ok = false;
    try {
        std::string rest = gltf_without_nodes(j, stand_ins), copy;
        if (binary) {
            const auto [glb_bytes, glb_size] = glb_with_json(bytes, glb, std::move(rest), copy);
            ok = loader.LoadBinaryFromMemory(&model, &err, &warn, glb_bytes, unsigned(glb_size), base.string());
        } else {
            ok = loader.LoadASCIIFromString(&model, &err, &warn, rest.data(), unsigned(rest.size()), base.string());
        }
    } catch (const std::exception& e) {
        throw SceneError(name + ": " + e.what());
    }
    if (!ok) throw SceneError(name + ": " + one_line(err.empty() ? "glTF could not be loaded" : err));
    if (warnings && !warn.empty()) warnings->push_back(name + ": " + one_line(warn));
    try {
        decode_compressed_gltf(j, stand_ins, model, name);
    } catch (const std::bad_alloc&) {
        throw SceneError(name + ": not enough memory for the decoded compressed geometry");
    }
    return doc;
}

tinygltf::Model load_gltf_model(const fs::path& file, std::vector<std::string>* warnings)
{
    GltfDocument doc = read_gltf_document(file, warnings);
    validate_gltf_model(doc.model, read_gltf_node_table(doc.root), file.string());
    read_gltf_nodes(doc.root, doc.model);
    return std::move(doc.model);
}

void write_gltf_model(const tinygltf::Model& model, const fs::path& file)
{
    const bool binary = file.extension() == ".glb";
    // tinygltf writes all but nodes, scenes and lights (gltf_nodes.h writes
    // those, a million of them in a fraction of its time), then they go in.
    tinygltf::Model rest;
    rest.accessors = model.accessors;
    rest.animations = model.animations;
    rest.buffers = model.buffers;
    rest.bufferViews = model.bufferViews;
    rest.materials = model.materials;
    rest.meshes = model.meshes;
    rest.textures = model.textures;
    rest.images = model.images;
    rest.skins = model.skins;
    rest.samplers = model.samplers;
    rest.cameras = model.cameras;
    rest.defaultScene = model.defaultScene;
    rest.extensionsUsed = model.extensionsUsed;
    rest.extensionsRequired = model.extensionsRequired;
    rest.asset = model.asset;
    rest.extras = model.extras;
    rest.extensions = model.extensions;
    std::ostringstream stream;
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&rest, stream, !binary, binary))
        throw OutputError(file.string() + ": the glTF writer failed");
    const std::string written = stream.str();
    std::string_view json_text = written;
    GlbChunks glb;
    if (binary) {
        glb = parse_glb(written, file.string());
        json_text = glb.json;
    }
    nlohmann::json doc = nlohmann::json::parse(json_text);
    // tinygltf writes every channel's target.node; KHR_animation_pointer's have none.
    if (doc.contains("animations"))
        for (nlohmann::json& a : doc["animations"])
            if (a.contains("channels"))
                for (nlohmann::json& c : a["channels"])
                    if (c.contains("target") && c["target"].contains("node") && c["target"]["node"].is_number_integer() &&
                        c["target"]["node"].get<long long>() < 0)
                        c["target"].erase("node");
    nlohmann::json extensions = doc.contains("extensions") ? doc["extensions"] : nlohmann::json::object();
    doc.erase("extensions");
    nlohmann::json punctual = nlohmann::json::object();  // what the root's KHR_lights_punctual holds besides lights
    if (extensions.contains("KHR_lights_punctual") && extensions["KHR_lights_punctual"].is_object())
        punctual = extensions["KHR_lights_punctual"];
    punctual.erase("lights");
    extensions.erase("KHR_lights_punctual");
    if (!model.lights.empty()) {
        nlohmann::json& used = doc["extensionsUsed"];
        if (!used.is_array()) used = nlohmann::json::array();
        if (std::find(used.begin(), used.end(), "KHR_lights_punctual") == used.end()) used.push_back("KHR_lights_punctual");
    }
    std::string json = doc.dump(binary ? -1 : 2);
    json.pop_back();  // the closing brace
    while (!json.empty() && (json.back() == '\n' || json.back() == ' ')) json.pop_back();
    append_nodes_json(json, model, !binary);
    if (!extensions.empty() || !model.lights.empty()) {
        if (json.back() != '{') json += ',';
        json += binary ? "\"extensions\":" : "\n  \"extensions\": ";
        std::string ext = extensions.dump();
        ext.pop_back();
        json += ext;
        if (!model.lights.empty()) {
            if (json.back() != '{') json += ',';
            json += "\"KHR_lights_punctual\":";
            std::string p = punctual.dump();
            p.pop_back();
            json += p;
            append_lights_json(json, model, !binary);
            json += '}';
        }
        json += '}';
    }
    json += binary ? "}" : "\n}\n";

    AtomicOutput out(file);
    if (!binary) {
        out.write(json);
    } else {
        json.resize((json.size() + 3) & ~std::size_t(3), ' ');
        const std::string_view bin = std::string_view(written).substr(glb.json_end);
        const std::uint32_t header[5] = {kGlbMagic, 2, std::uint32_t(kGlbHeader + kChunkHeader + json.size() + bin.size()),
                                         std::uint32_t(json.size()), kChunkJson};
        if (kGlbHeader + kChunkHeader + json.size() + bin.size() > kMaxFileBytes)
            throw OutputError(file.string() + ": more than the 4 GiB a GLB file holds");
        std::string bytes;  // one write: AtomicOutput::write replaces
        bytes.reserve(sizeof header + json.size() + bin.size());
        bytes.append(reinterpret_cast<const char*>(header), sizeof header);
        bytes += json;
        bytes += bin;
        out.write(bytes);
    }
    out.commit();
}

}  // namespace hbig
