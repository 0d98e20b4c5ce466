// EXT_meshopt_compression and KHR_draco_mesh_compression decoded into the
// model (scene/gltf_compression.h). Every size a decoder is asked for is
// checked first, against the file's own declarations and the loader's
// budgets; a decoder's output is checked against the accessors it fills.
#include "scene/gltf_compression.h"

#include "scene/gltf_json.h"
#include "scene/scene.h"

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <new>
#include <optional>
#include <string_view>
#include <utility>

namespace hbig {
namespace {

using json::element;
using json::items;
using json::member;
using Size = std::uint64_t;

constexpr std::string_view kMeshopt = "EXT_meshopt_compression";
constexpr std::string_view kDraco = "KHR_draco_mesh_compression";

/// What all decoded buffer views together may hold, and the placeholder
/// buffers they are decoded into: 4 GiB, glTF's limit for one buffer (and
/// hbig's for a file, scene/gltf_file.cpp).
constexpr Size kMaxDecodedBytes = Size(1) << 32;
/// An accessor filled from Draco data has no buffer view in the file, as an
/// accessor of zeros has none: the same limit on its size
/// (scene/gltf_validate.cpp, 1 GiB of floats).
constexpr Size kMaxDecodedComponents = Size(1) << 28;

std::string at(std::string_view array, std::size_t i) { return std::string(array) + "[" + std::to_string(i) + "]"; }

bool lists(const element& doc, const char* key, std::string_view ext)
{
    for (const element& e : items(doc, key))
        if (e.is_string() && e.get_string().value_unsafe() == ext) return true;
    return false;
}

/// o.extensions[ext] when it is an object.
std::optional<element> extension(const element& o, std::string_view ext)
{
    const auto e = o["extensions"][ext];
    if (e.error() || !e.value_unsafe().is_object()) return std::nullopt;
    return e.value_unsafe();
}

void drop_extension_name(std::vector<std::string>& names, std::string_view ext)
{
    names.erase(std::remove(names.begin(), names.end(), ext), names.end());
}

class Decoder {
public:
    Decoder(const element& doc, const std::vector<bool>& placeholders, tinygltf::Model& model, const std::string& name)
        : doc_(doc), placeholders_(placeholders), m_(model), name_(name)
    {
    }

    void run()
    {
        if (lists(doc_, "extensionsUsed", kMeshopt)) meshopt();
        bool draco = false;
        for (std::size_t i = 0; i < m_.meshes.size(); ++i)
            for (std::size_t p = 0; p < m_.meshes[i].primitives.size(); ++p) draco |= draco_primitive(i, p);
        if (draco || lists(doc_, "extensionsUsed", kDraco)) {
            drop_extension_name(m_.extensionsUsed, kDraco);
            drop_extension_name(m_.extensionsRequired, kDraco);
        }
    }

private:
    [[noreturn]] void fail(const std::string& path, const std::string& what) const
    {
        throw SceneError(name_ + ": " + path + ": " + what);
    }

    /// A non-negative integer field of o (the schema checked the type).
    Size uint_field(const element& o, const char* key, Size fallback, const std::string& where) const
    {
        const std::optional<element> v = member(o, key);
        if (!v) return fallback;
        if (!v->is_uint64()) fail(where + "." + key, "must be a non-negative integer");
        return v->get_uint64().value_unsafe();
    }

    std::string string_field(const element& o, const char* key, const char* fallback) const
    {
        const std::optional<element> v = member(o, key);
        return v && v->is_string() ? std::string(v->get_string().value_unsafe()) : std::string(fallback);
    }

    // --- EXT_meshopt_compression -------------------------------------------

    struct MeshoptView {
        std::size_t view = 0;
        Size source = 0, offset = 0, length = 0, stride = 0, count = 0;
        Size decoded = 0;  ///< stride x count, the parent view's byteLength
        std::string mode, filter;
    };

    /// Every compressed view is checked (layout, bounds, budget) before any
    /// is decoded, so a file is refused before memory is spent on it.
    void meshopt()
    {
        const std::vector<element> views = items(doc_, "bufferViews"), buffers = items(doc_, "buffers");
        std::vector<MeshoptView> compressed;
        std::vector<bool> fallback(buffers.size(), false), filled(buffers.size(), false);
        for (std::size_t b = 0; b < buffers.size(); ++b)
            if (const std::optional<element> e = extension(buffers[b], kMeshopt)) {
                const std::optional<element> f = member(*e, "fallback");
                fallback[b] = f && f->is_bool() && f->get_bool().value_unsafe();
            }
        Size total = 0;
        const auto spend = [&](Size bytes, std::size_t i) {
            if (__builtin_add_overflow(total, bytes, &total) || total > kMaxDecodedBytes)
                fail(at("bufferViews", i), "the compressed buffer views (and the placeholder buffers they fill) would decode to more than " +
                                               std::to_string(kMaxDecodedBytes) + " bytes (4 GiB, glTF's limit for a buffer)");
        };
        for (std::size_t i = 0; i < views.size() && i < m_.bufferViews.size(); ++i) {
            const std::optional<element> e = extension(views[i], kMeshopt);
            if (!e) continue;
            compressed.push_back(meshopt_view(i, *e, fallback));
            spend(compressed.back().decoded, i);
            const std::size_t target = std::size_t(m_.bufferViews[i].buffer);
            if (target < placeholders_.size() && placeholders_[target] && !filled[target]) {
                filled[target] = true;
                spend(uint_field(buffers[target], "byteLength", 0, at("buffers", target)), i);
            }
        }
        // Only compressed views may refer to a buffer without data.
        for (std::size_t i = 0; i < m_.bufferViews.size(); ++i) {
            const std::size_t b = std::size_t(m_.bufferViews[i].buffer);
            if (b < placeholders_.size() && placeholders_[b] && !extension(views[i], kMeshopt))
                fail(at("bufferViews", i) + ".buffer", at("buffers", b) + " has no data (a EXT_meshopt_compression fallback buffer " +
                                                           "without a uri); only compressed buffer views may refer to it");
        }
        for (std::size_t b = 0; b < filled.size(); ++b)
            if (filled[b]) m_.buffers[b].data.assign(std::size_t(uint_field(buffers[b], "byteLength", 0, at("buffers", b))), 0);
        for (const MeshoptView& c : compressed) meshopt_decode(c);
        for (tinygltf::Buffer& b : m_.buffers) b.extensions.erase(std::string(kMeshopt));
        drop_extension_name(m_.extensionsUsed, kMeshopt);
        drop_extension_name(m_.extensionsRequired, kMeshopt);
    }

    /// The extension's layout rules (EXT_meshopt_compression, "JSON schema
    /// updates") and bounds, at bufferViews[i].
    MeshoptView meshopt_view(std::size_t i, const element& e, const std::vector<bool>& fallback) const
    {
        const std::string view_path = at("bufferViews", i), where = view_path + ".extensions." + std::string(kMeshopt);
        MeshoptView c;
        c.view = i;
        c.source = uint_field(e, "buffer", ~Size(0), where);
        c.offset = uint_field(e, "byteOffset", 0, where);
        c.length = uint_field(e, "byteLength", 0, where);
        c.stride = uint_field(e, "byteStride", 0, where);
        c.count = uint_field(e, "count", 0, where);
        c.mode = string_field(e, "mode", "");
        c.filter = string_field(e, "filter", "NONE");
        if (c.source >= m_.buffers.size())
            fail(where + ".buffer", "index " + std::to_string(c.source) + " out of range (" + std::to_string(m_.buffers.size()) + " defined)");
        const std::size_t source = std::size_t(c.source);
        if ((source < placeholders_.size() && placeholders_[source]) || (source < fallback.size() && fallback[source]))
            fail(where + ".buffer", at("buffers", source) + " is a fallback buffer; the compressed data must be in another buffer");
        const Size have = m_.buffers[source].data.size();
        if (c.offset > have || c.length > have - c.offset)
            fail(where, "byteOffset " + std::to_string(c.offset) + " + byteLength " + std::to_string(c.length) + " exceeds " +
                            at("buffers", source) + " (" + std::to_string(have) + " bytes)");
        const bool attributes = c.mode == "ATTRIBUTES";
        const std::string s = std::to_string(c.stride);
        if (attributes) {
            if (c.stride == 0 || c.stride % 4 != 0 || c.stride > 256)
                fail(where + ".byteStride", "is " + s + "; ATTRIBUTES need a multiple of 4, at most 256");
        } else {
            if (c.stride != 2 && c.stride != 4) fail(where + ".byteStride", "is " + s + "; " + c.mode + " need 2 or 4");
            if (c.filter != "NONE") fail(where + ".filter", "must be NONE with mode " + c.mode);
            if (c.mode == "TRIANGLES" && c.count % 3 != 0)
                fail(where + ".count", std::to_string(c.count) + " is not a multiple of 3 (mode TRIANGLES)");
        }
        if (c.filter == "OCTAHEDRAL" && c.stride != 4 && c.stride != 8) fail(where + ".byteStride", "is " + s + "; OCTAHEDRAL needs 4 or 8");
        if (c.filter == "QUATERNION" && c.stride != 8) fail(where + ".byteStride", "is " + s + "; QUATERNION needs 8");
        const tinygltf::BufferView& v = m_.bufferViews[i];
        if (attributes && v.byteStride != 0 && v.byteStride != c.stride)
            fail(view_path + ".byteStride", std::to_string(v.byteStride) + " differs from the extension's byteStride " + s);
        Size bytes = 0;
        if (__builtin_mul_overflow(c.stride, c.count, &bytes) || bytes != v.byteLength)
            fail(view_path + ".byteLength", std::to_string(v.byteLength) + " is not the extension's byteStride " + s + " x count " +
                                                std::to_string(c.count) + " (EXT_meshopt_compression)");
        // The parent view lies in its buffer: the file's data, or a placeholder
        // of the declared size (its bounds were checked against that size).
        const std::size_t target = std::size_t(v.buffer);
        const bool placeholder = target < placeholders_.size() && placeholders_[target];
        if (!placeholder && (v.byteOffset > m_.buffers[target].data.size() || bytes > m_.buffers[target].data.size() - v.byteOffset))
            fail(view_path, "byteOffset " + std::to_string(v.byteOffset) + " + byteLength " + std::to_string(bytes) + " exceeds " +
                                at("buffers", target) + " (" + std::to_string(m_.buffers[target].data.size()) + " bytes)");
        c.decoded = bytes;
        return c;
    }

    void meshopt_decode(const MeshoptView& c)
    {
        tinygltf::BufferView& v = m_.bufferViews[c.view];
        const unsigned char* src = m_.buffers[std::size_t(c.source)].data.data() + c.offset;
        const std::size_t count = std::size_t(c.count), stride = std::size_t(c.stride), length = std::size_t(c.length);
        // Decoded apart, then copied: the compressed bytes may lie in the
        // buffer the view decodes into.
        std::vector<unsigned char> out(count * stride);
        int rc = 0;
        if (c.mode == "ATTRIBUTES") rc = meshopt_decodeVertexBuffer(out.data(), count, stride, src, length);
        else if (c.mode == "TRIANGLES") rc = meshopt_decodeIndexBuffer(out.data(), count, stride, src, length);
        else rc = meshopt_decodeIndexSequence(out.data(), count, stride, src, length);
        if (rc != 0)
            fail(at("bufferViews", c.view), "EXT_meshopt_compression data (" + std::to_string(length) + " bytes of " +
                                                at("buffers", std::size_t(c.source)) + ", mode " + c.mode +
                                                ") cannot be decoded (meshoptimizer error " + std::to_string(rc) + ")");
        if (c.filter == "OCTAHEDRAL") meshopt_decodeFilterOct(out.data(), count, stride);
        else if (c.filter == "QUATERNION") meshopt_decodeFilterQuat(out.data(), count, stride);
        else if (c.filter == "EXPONENTIAL") meshopt_decodeFilterExp(out.data(), count, stride);
        std::memcpy(m_.buffers[std::size_t(v.buffer)].data.data() + v.byteOffset, out.data(), out.size());
        v.extensions.erase(std::string(kMeshopt));
    }

    // --- KHR_draco_mesh_compression ----------------------------------------

    /// An accessor the Draco data fills, and from what: a unique attribute id,
    /// or -1 for the indices.
    struct Target {
        std::string path;  ///< where the primitive names it, for messages
        int accessor = -1;
        std::int64_t id = -1;
    };

    const tinygltf::Accessor& accessor(int a, const std::string& path) const
    {
        if (a < 0 || std::size_t(a) >= m_.accessors.size())
            fail(path, "index " + std::to_string(a) + " out of range (" + std::to_string(m_.accessors.size()) + " defined)");
        return m_.accessors[std::size_t(a)];
    }

    /// Decodes meshes[mi].primitives[pi] when it is compressed; false when not.
    bool draco_primitive(std::size_t mi, std::size_t pi)
    {
        tinygltf::Primitive& prim = m_.meshes[mi].primitives[pi];
        const auto it = prim.extensions.find(std::string(kDraco));
        if (it == prim.extensions.end()) return false;
        const std::string path = at("meshes", mi) + "." + at("primitives", pi), where = path + ".extensions." + std::string(kDraco);
        const tinygltf::Value& ext = it->second;  // bufferView and attributes: ids, by the schema
        if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES)
            fail(path + ".mode", prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP
                                     ? "TRIANGLE_STRIP with KHR_draco_mesh_compression is not read (hbig decodes Draco triangle lists)"
                                     : "must be TRIANGLES (4) with KHR_draco_mesh_compression");
        if (prim.indices < 0) fail(path, "has no indices (a Draco-compressed primitive's triangles are its indices)");
        std::vector<Target> targets;
        targets.push_back({path + ".indices", prim.indices, -1});
        const tinygltf::Value& attributes = ext.Get("attributes");
        for (const std::string& key : attributes.Keys()) {
            const auto a = prim.attributes.find(key);
            if (a == prim.attributes.end()) fail(where + ".attributes." + key, "is not among the primitive's attributes");
            targets.push_back({path + ".attributes." + key, a->second, attributes.Get(key).GetNumberAsInt()});
        }
        // Sizes first: every accessor within the budget, the indices a
        // triangle list.
        for (const Target& t : targets) {
            const tinygltf::Accessor& a = accessor(t.accessor, t.path);
            const std::string ap = at("accessors", std::size_t(t.accessor));
            const int components = tinygltf::GetNumComponentsInType(std::uint32_t(a.type));
            if (components < 1 || components > 4) fail(ap + ".type", "must be SCALAR or VEC2..VEC4 for Draco data");
            if (Size(a.count) * Size(components) > kMaxDecodedComponents)
                fail(ap, std::to_string(a.count) + " elements decoded from Draco data is more than " + std::to_string(kMaxDecodedComponents) +
                             " components");
        }
        const tinygltf::Accessor& indices = m_.accessors[std::size_t(prim.indices)];
        const std::string ip = at("accessors", std::size_t(prim.indices));
        if (indices.type != TINYGLTF_TYPE_SCALAR ||
            (indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
             indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
            fail(ip, "must be SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT (the primitive's indices)");
        if (indices.count % 3 != 0) fail(ip + ".count", std::to_string(indices.count) + " indices is not a whole number of triangles");

        const int view = ext.Get("bufferView").GetNumberAsInt();
        if (view < 0 || std::size_t(view) >= m_.bufferViews.size())
            fail(where + ".bufferView", "index " + std::to_string(view) + " out of range (" + std::to_string(m_.bufferViews.size()) + " defined)");
        const tinygltf::BufferView& v = m_.bufferViews[std::size_t(view)];
        const std::string vp = at("bufferViews", std::size_t(view));
        if (v.buffer < 0 || std::size_t(v.buffer) >= m_.buffers.size()) fail(vp + ".buffer", "index out of range");
        const std::vector<unsigned char>& data = m_.buffers[std::size_t(v.buffer)].data;
        if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset)
            fail(vp, "byteOffset " + std::to_string(v.byteOffset) + " + byteLength " + std::to_string(v.byteLength) + " exceeds buffers[" +
                         std::to_string(v.buffer) + "] (" + std::to_string(data.size()) + " bytes)");
        const unsigned char* bytes = data.data() + v.byteOffset;
        const std::string undecodable = "KHR_draco_mesh_compression data (" + vp + ") cannot be decoded";

        // The counts in the Draco header, before the decoder allocates for them.
        std::string why;
        const std::optional<DracoCounts> counts = draco_counts(bytes, v.byteLength, &why);
        if (!counts) fail(path, undecodable + " (" + why + ")");
        check_counts(*counts, targets, path);

        std::unique_ptr<draco::Mesh> mesh;
        try {
            draco::DecoderBuffer in;
            in.Init(reinterpret_cast<const char*>(bytes), v.byteLength);
            draco::Decoder decoder;
            draco::StatusOr<std::unique_ptr<draco::Mesh>> decoded = decoder.DecodeMeshFromBuffer(&in);
            if (!decoded.ok()) fail(path, undecodable + " (" + decoded.status().error_msg_string() + ")");
            mesh = std::move(decoded).value();
        } catch (const std::bad_alloc&) {
            fail(path, undecodable + " (out of memory)");
        }
        if (!mesh) fail(path, undecodable);
        check_counts({mesh->num_faces(), mesh->num_points(), true}, targets, path);
        fill(*mesh, targets, std::size_t(view), where);
        prim.extensions.erase(it);
        return true;
    }

    /// Triangles and points of a Draco mesh; exact says whether points is
    /// the point count (else a lower bound: edgebreaker's vertices before
    /// attribute seams split them).
    struct DracoCounts {
        Size faces = 0, points = 0;
        bool exact = false;
    };

    /// Each accessor's count against the Draco mesh's: 3 indices a triangle,
    /// one element a point.
    void check_counts(const DracoCounts& c, const std::vector<Target>& targets, const std::string& path) const
    {
        for (const Target& t : targets) {
            const tinygltf::Accessor& a = m_.accessors[std::size_t(t.accessor)];
            const std::string ap = at("accessors", std::size_t(t.accessor));
            if (t.id < 0) {
                if (Size(a.count) != 3 * c.faces)
                    fail(ap, "count " + std::to_string(a.count) + ", but the Draco data of " + path + " holds " + std::to_string(c.faces) +
                                 " triangles (" + std::to_string(3 * c.faces) + " indices)");
            } else if (c.exact ? Size(a.count) != c.points : Size(a.count) < c.points) {
                fail(ap, "count " + std::to_string(a.count) + ", but the Draco data of " + path + " holds " + (c.exact ? "" : "at least ") +
                             std::to_string(c.points) + " points");
            }
        }
    }

    /// Reads the header and connectivity counts of a Draco mesh (Draco
    /// bitstream 2.0 to 2.2; KHR_draco_mesh_compression is written against
    /// 2.2), skipping its metadata.
    static std::optional<DracoCounts> draco_counts(const unsigned char* p, std::size_t n, std::string* why)
    {
        std::size_t pos = 0;
        bool ok = true;
        const auto byte = [&]() -> Size {
            if (pos >= n) {
                ok = false;
                return 0;
            }
            return p[pos++];
        };
        const auto fixed = [&](int bytes) {
            Size v = 0;
            for (int k = 0; k < bytes; ++k) v |= byte() << (8 * k);
            return v;
        };
        const auto varint = [&]() {  // Draco's 32-bit varint: 7 bits a byte, at most 5 bytes
            Size v = 0;
            for (int k = 0; k < 5; ++k) {
                const Size b = byte();
                v |= (b & 0x7f) << (7 * k);
                if (!(b & 0x80)) break;
                if (k == 4) ok = false;
            }
            if (v > 0xffffffffu) ok = false;
            return v;
        };
        const auto truncated = [&]() {
            *why = "truncated Draco header";
            return std::nullopt;
        };
        if (n < 5 || std::memcmp(p, "DRACO", 5) != 0) {
            *why = "no Draco signature";
            return std::nullopt;
        }
        pos = 5;
        const Size major = byte(), minor = byte(), type = byte(), method = byte(), flags = fixed(2);
        if (!ok) return truncated();
        if (major != 2 || minor > 2) {
            *why = "Draco bitstream version " + std::to_string(major) + "." + std::to_string(minor) + " (hbig reads 2.0 to 2.2)";
            return std::nullopt;
        }
        if (type != 1) {
            *why = type == 0 ? "a Draco point cloud, not a mesh" : "unknown Draco geometry type " + std::to_string(type);
            return std::nullopt;
        }
        if (method > 1) {
            *why = "unknown Draco encoding method " + std::to_string(method);
            return std::nullopt;
        }
        if (flags & 0x8000) {
            // Metadata: per attribute its unique id and a metadata, then the
            // geometry's. A metadata is its entries (name, value) and a count
            // of named sub-metadata, which follow depth first: one after
            // another, each a name and a metadata of its own.
            const auto name = [&] { pos += std::size_t(byte()); };
            const auto body = [&]() -> Size {
                const Size entries = varint();
                for (Size e = 0; e < entries && ok; ++e) {
                    name();
                    const Size size = varint();
                    if (size == 0 || pos > n || size > n - pos) ok = false;
                    else pos += std::size_t(size);
                }
                return varint();
            };
            const auto metadata = [&] {
                for (Size pending = body(); pending > 0 && ok; --pending) {
                    name();
                    pending += body();
                }
            };
            const Size attribute_metadata = varint();
            for (Size k = 0; k < attribute_metadata && ok; ++k) {
                varint();
                metadata();
            }
            metadata();
            if (!ok || pos > n) return truncated();
        }
        DracoCounts c;
        const bool v22 = minor == 2;
        if (method == 0) {
            c.faces = v22 ? varint() : fixed(4);
            c.points = v22 ? varint() : fixed(4);
            c.exact = true;
        } else {
            byte();                // traversal decoder type
            if (!v22) varint();    // new vertices (bitstreams before 2.2)
            c.points = varint();   // encoded vertices: at most the points
            c.faces = varint();
        }
        if (!ok) return truncated();
        return c;
    }

    /// The decoded mesh into each target accessor: one new buffer for the
    /// primitive, one buffer view an accessor, in the accessor's own
    /// component type and type (which must be the Draco attribute's).
    void fill(const draco::Mesh& mesh, const std::vector<Target>& targets, std::size_t view, const std::string& where)
    {
        tinygltf::Buffer out;
        std::vector<std::pair<int, std::pair<std::size_t, std::size_t>>> blocks;  // accessor, (offset, length)
        for (const Target& t : targets) {
            const std::pair<std::size_t, std::int64_t> source(view, t.id);
            if (const auto seen = filled_.find(t.accessor); seen != filled_.end()) {
                if (seen->second != source)
                    fail(at("accessors", std::size_t(t.accessor)), "is filled from two different Draco sources (" + t.path + " and another primitive)");
                continue;
            }
            filled_[t.accessor] = source;
            const std::size_t offset = (out.data.size() + 3) & ~std::size_t(3);
            out.data.resize(offset);
            if (t.id < 0) write_indices(mesh, t, out.data);
            else write_attribute(mesh, t, where, out.data);
            blocks.push_back({t.accessor, {offset, out.data.size() - offset}});
        }
        const int buffer = int(m_.buffers.size());
        m_.buffers.push_back(std::move(out));
        for (const auto& [a, block] : blocks) {
            tinygltf::BufferView v;
            v.buffer = buffer;
            v.byteOffset = block.first;
            v.byteLength = block.second;
            m_.bufferViews.push_back(v);
            tinygltf::Accessor& acc = m_.accessors[std::size_t(a)];
            acc.bufferView = int(m_.bufferViews.size() - 1);
            acc.byteOffset = 0;
            acc.sparse = {};
        }
    }

    void write_indices(const draco::Mesh& mesh, const Target& t, std::vector<unsigned char>& out) const
    {
        const tinygltf::Accessor& a = m_.accessors[std::size_t(t.accessor)];
        const std::size_t size = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType)));
        const Size limit = size == 1 ? 0xff : size == 2 ? 0xffff : 0xffffffffu;
        const std::size_t start = out.size();
        out.resize(start + std::size_t(mesh.num_faces()) * 3 * size);
        unsigned char* p = out.data() + start;
        for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f)
            for (int c = 0; c < 3; ++c) {
                const std::uint32_t index = mesh.face(f)[c].value();
                if (index >= mesh.num_points() || index > limit)
                    fail(at("accessors", std::size_t(t.accessor)), "Draco index " + std::to_string(index) + " does not fit (" +
                                                                      std::to_string(mesh.num_points()) + " points, " +
                                                                      std::to_string(size) + "-byte indices)");
                std::memcpy(p, &index, size);  // little-endian
                p += size;
            }
    }

    static draco::DataType draco_type(int component_type)
    {
        switch (component_type) {
            case TINYGLTF_COMPONENT_TYPE_BYTE: return draco::DT_INT8;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return draco::DT_UINT8;
            case TINYGLTF_COMPONENT_TYPE_SHORT: return draco::DT_INT16;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return draco::DT_UINT16;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return draco::DT_UINT32;
            case TINYGLTF_COMPONENT_TYPE_FLOAT: return draco::DT_FLOAT32;
            default: return draco::DT_INVALID;
        }
    }

    static const char* draco_type_name(draco::DataType t)
    {
        static const char* names[] = {"INVALID", "INT8",  "UINT8",  "INT16",   "UINT16",  "INT32",
                                      "UINT32",  "INT64", "UINT64", "FLOAT32", "FLOAT64", "BOOL"};
        return t >= 0 && t < draco::DT_TYPES_COUNT ? names[t] : "INVALID";
    }

    void write_attribute(const draco::Mesh& mesh, const Target& t, const std::string& where, std::vector<unsigned char>& out) const
    {
        const tinygltf::Accessor& a = m_.accessors[std::size_t(t.accessor)];
        const std::string ap = at("accessors", std::size_t(t.accessor));
        const std::string key = t.path.substr(t.path.rfind('.') + 1);
        const draco::PointAttribute* att = mesh.GetAttributeByUniqueId(std::uint32_t(t.id));
        if (!att) fail(where + ".attributes." + key, "the Draco data has no attribute of unique id " + std::to_string(t.id));
        const int components = tinygltf::GetNumComponentsInType(std::uint32_t(a.type));
        if (att->num_components() != components || att->data_type() != draco_type(a.componentType))
            fail(ap, std::to_string(components) + " components of componentType " + std::to_string(a.componentType) +
                         ", but the Draco attribute of unique id " + std::to_string(t.id) + " holds " + std::to_string(att->num_components()) +
                         " components of " + draco_type_name(att->data_type()));
        const std::size_t element = std::size_t(components) * std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType)));
        if (att->byte_stride() < std::int64_t(element)) fail(ap, "the Draco attribute's stride is smaller than an element");
        const std::size_t start = out.size();
        out.resize(start + std::size_t(mesh.num_points()) * element);
        for (draco::PointIndex i(0); i < mesh.num_points(); ++i) {
            const draco::AttributeValueIndex value = att->mapped_index(i);
            if (value.value() >= att->size()) fail(ap, "the Draco data maps point " + std::to_string(i.value()) + " past its values");
            std::memcpy(out.data() + start + std::size_t(i.value()) * element, att->GetAddress(value), element);
        }
    }

    const element& doc_;
    const std::vector<bool>& placeholders_;
    tinygltf::Model& m_;
    const std::string& name_;
    std::map<int, std::pair<std::size_t, std::int64_t>> filled_;  ///< accessor -> (Draco buffer view, unique id or -1)
};

}  // namespace

bool TinygltfStandIns::any() const
{
    return std::find(buffers.begin(), buffers.end(), true) != buffers.end() ||
           std::find_if(index_views.begin(), index_views.end(), [](std::int64_t v) { return v >= 0; }) != index_views.end();
}

TinygltfStandIns tinygltf_stand_ins(const simdjson::dom::element& doc, bool glb_has_bin)
{
    TinygltfStandIns out;
    const std::vector<element> buffers = items(doc, "buffers"), accessors = items(doc, "accessors");
    out.buffers.assign(buffers.size(), false);
    if (lists(doc, "extensionsUsed", kMeshopt))
        for (std::size_t i = 0; i < buffers.size(); ++i)
            out.buffers[i] = buffers[i].is_object() && !member(buffers[i], "uri") && !(glb_has_bin && i == 0);
    out.index_views.assign(accessors.size(), -1);
    for (const element& mesh : items(doc, "meshes"))
        for (const element& prim : items(mesh, "primitives")) {
            const std::optional<element> draco = extension(prim, kDraco), indices = member(prim, "indices");
            if (!draco || !indices || !indices->is_uint64()) continue;
            const std::optional<element> view = member(*draco, "bufferView");
            const std::uint64_t a = indices->get_uint64().value_unsafe();
            if (!view || !view->is_uint64() || view->get_uint64().value_unsafe() >= items(doc, "bufferViews").size()) continue;
            if (a < accessors.size() && accessors[a].is_object() && !member(accessors[a], "bufferView"))
                out.index_views[a] = std::int64_t(view->get_uint64().value_unsafe());
        }
    return out;
}

const char* meshopt_placeholder_json() { return R"({"byteLength":1,"uri":"data:application/octet-stream;base64,AA=="})"; }

void decode_compressed_gltf(const simdjson::dom::element& doc, const TinygltfStandIns& stand_ins, tinygltf::Model& model,
                            const std::string& name)
{
    Decoder(doc, stand_ins.buffers, model, name).run();
}

}  // namespace hbig
