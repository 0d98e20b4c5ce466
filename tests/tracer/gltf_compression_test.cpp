// Compressed geometry (scene/gltf_compression.h): files made here with the
// encoders of the same Debian packages the loader decodes with (libdraco,
// libmeshoptimizer) load to exactly the positions, uvs and triangles of the
// uncompressed original and render as it does; broken data, counts that
// disagree and layouts the extensions forbid are refused with exit 2 and
// one message naming the file and the glTF path. Also Debian's
// assimp-testmodels Draco engine, when installed.
#include "tracer_util.h"

#include "output/exr_output.h"
#include "scene/gltf_loader.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <draco/metadata/geometry_metadata.h>
#include <gtest/gtest.h>
#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <array>
#include <cstring>
#include <fstream>

namespace hbig::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kDraco = "KHR_draco_mesh_compression";
constexpr const char* kMeshopt = "EXT_meshopt_compression";

/// An n x n grid of vertices over [0, 1]^2, gently curved in z, with uvs,
/// two triangles a cell.
struct Grid {
    std::vector<float> positions, uvs;
    std::vector<std::uint32_t> indices;
    std::size_t vertices() const { return positions.size() / 3; }
};

Grid grid(int n = 5)
{
    Grid g;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const float x = float(i) / float(n - 1), y = float(j) / float(n - 1);
            g.positions.insert(g.positions.end(), {x, y, 0.1f * x * y});
            g.uvs.insert(g.uvs.end(), {x, 1.0f - y});
        }
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            const std::uint32_t a = std::uint32_t(j * n + i), b = a + 1, c = a + std::uint32_t(n), d = c + 1;
            g.indices.insert(g.indices.end(), {a, b, d, a, d, c});
        }
    return g;
}

template <class T>
void append(std::vector<unsigned char>& bin, const T* data, std::size_t bytes)
{
    const std::size_t at = bin.size();
    bin.resize(at + bytes);
    std::memcpy(bin.data() + at, data, bytes);
    bin.resize((bin.size() + 3) & ~std::size_t(3));
}

std::string data_uri(const std::vector<unsigned char>& bin) { return "data:application/octet-stream;base64," + base64(bin); }

/// The scene around one primitive (POSITION 0, TEXCOORD_0 1, indices 2) of
/// an emissive material, seen by a camera: accessors without buffer views.
json scene_json(std::size_t vertices, std::size_t indices, int index_type = 5125)
{
    json j = json::parse(R"({
      "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
      "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.5, 0.5, 2.0]}],
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
      "materials": [{"emissiveFactor": [1, 0.5, 0.25], "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1]}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}]
    })");
    j["accessors"] = {{{"componentType", 5126}, {"count", vertices}, {"type", "VEC3"}},
                      {{"componentType", 5126}, {"count", vertices}, {"type", "VEC2"}},
                      {{"componentType", index_type}, {"count", indices}, {"type", "SCALAR"}}};
    return j;
}

/// g as a plain glTF (one buffer, three views).
json plain_json(const Grid& g)
{
    json j = scene_json(g.vertices(), g.indices.size());
    std::vector<unsigned char> bin;
    append(bin, g.positions.data(), g.positions.size() * 4);
    append(bin, g.uvs.data(), g.uvs.size() * 4);
    append(bin, g.indices.data(), g.indices.size() * 4);
    const std::size_t p = g.positions.size() * 4, u = g.uvs.size() * 4;
    j["buffers"] = {{{"byteLength", bin.size()}, {"uri", data_uri(bin)}}};
    j["bufferViews"] = {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", p}},
                        {{"buffer", 0}, {"byteOffset", p}, {"byteLength", u}},
                        {{"buffer", 0}, {"byteOffset", p + u}, {"byteLength", g.indices.size() * 4}}};
    for (int a = 0; a < 3; ++a) j["accessors"][a]["bufferView"] = a;
    return j;
}

/// Each triangle as its three positions, rotated to start at the smallest
/// (winding kept), sorted: the geometry whatever the vertex order.
std::vector<std::array<float, 9>> triangle_set(const std::vector<glm::vec3>& positions, const std::vector<glm::uvec3>& triangles)
{
    std::vector<std::array<float, 9>> out;
    for (const glm::uvec3& t : triangles) {
        std::array<std::array<float, 3>, 3> v;
        for (int c = 0; c < 3; ++c) v[c] = {positions[t[c]].x, positions[t[c]].y, positions[t[c]].z};
        const int first = int(std::min_element(v.begin(), v.end()) - v.begin());
        std::array<float, 9> tri;
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k) tri[std::size_t(3 * c + k)] = v[std::size_t((first + c) % 3)][std::size_t(k)];
        out.push_back(tri);
    }
    std::sort(out.begin(), out.end());
    return out;
}

class Compression : public ::testing::Test {
protected:
    void SetUp() override { dir_ = fresh_dir(); }
    fs::path write(const json& j, const std::string& name)
    {
        write_text(dir_ / name, j.dump());
        return dir_ / name;
    }
    /// Exit 2 from `hbig render`, one line naming the file and holding parts.
    void expect_refused(const fs::path& file, const std::vector<std::string>& parts)
    {
        std::string err;
        const int rc = run_hbig("render " + file.string() + " -o " + (dir_ / "o.exr").string() + " --res 8x8 --spp 1 --build cpu --quiet", &err);
        EXPECT_EQ(rc, 2) << err;
        EXPECT_NE(err.find(file.string() + ": "), std::string::npos) << err;
        for (const std::string& p : parts) EXPECT_NE(err.find(p), std::string::npos) << "'" << p << "' missing: " << err;
        EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
        EXPECT_FALSE(fs::exists(dir_ / "o.exr"));
    }
    fs::path dir_;
};

// --- EXT_meshopt_compression ------------------------------------------------------

struct MeshoptFile {
    json j;
    std::vector<unsigned char> compressed;  ///< buffer 0
    /// The indices as meshopt decodes them (the TRIANGLES codec may rotate a
    /// triangle's indices, keeping its winding).
    std::vector<std::uint32_t> indices;
};

/// g with its three views compressed (POSITION and TEXCOORD_0 as
/// ATTRIBUTES, the indices as TRIANGLES or INDICES of index_size bytes)
/// into buffer 0, their parent views in buffer 1, a fallback placeholder
/// without data.
MeshoptFile meshopt_file(const Grid& g, const char* index_mode = "TRIANGLES", std::size_t index_size = 4)
{
    MeshoptFile f;
    f.j = scene_json(g.vertices(), g.indices.size(), index_size == 2 ? 5123 : 5125);
    f.j["extensionsUsed"] = {kMeshopt};
    f.j["extensionsRequired"] = {kMeshopt};
    const auto compress = [&](std::vector<unsigned char> bytes) {
        const std::size_t at = f.compressed.size();
        f.compressed.insert(f.compressed.end(), bytes.begin(), bytes.end());
        f.compressed.resize((f.compressed.size() + 3) & ~std::size_t(3));
        return std::make_pair(at, bytes.size());
    };
    const auto vertices = [&](const std::vector<float>& v, std::size_t stride) {
        std::vector<unsigned char> out(meshopt_encodeVertexBufferBound(v.size() * 4 / stride, stride));
        out.resize(meshopt_encodeVertexBuffer(out.data(), out.size(), v.data(), v.size() * 4 / stride, stride));
        return compress(out);
    };
    const auto [p_at, p_len] = vertices(g.positions, 12);
    const auto [u_at, u_len] = vertices(g.uvs, 8);
    std::vector<unsigned char> idx;
    if (std::string(index_mode) == "TRIANGLES") {
        idx.resize(meshopt_encodeIndexBufferBound(g.indices.size(), g.vertices()));
        idx.resize(meshopt_encodeIndexBuffer(idx.data(), idx.size(), g.indices.data(), g.indices.size()));
    } else {
        idx.resize(meshopt_encodeIndexSequenceBound(g.indices.size(), g.vertices()));
        idx.resize(meshopt_encodeIndexSequence(idx.data(), idx.size(), g.indices.data(), g.indices.size()));
    }
    f.indices.resize(g.indices.size());
    if (std::string(index_mode) == "TRIANGLES")
        EXPECT_EQ(meshopt_decodeIndexBuffer(f.indices.data(), f.indices.size(), 4, idx.data(), idx.size()), 0);
    else
        EXPECT_EQ(meshopt_decodeIndexSequence(f.indices.data(), f.indices.size(), 4, idx.data(), idx.size()), 0);
    const auto [i_at, i_len] = compress(idx);
    const std::size_t p = g.positions.size() * 4, u = g.uvs.size() * 4, i = g.indices.size() * index_size;
    f.j["buffers"] = {{{"byteLength", f.compressed.size()}, {"uri", data_uri(f.compressed)}},
                      {{"byteLength", p + u + i}, {"extensions", {{kMeshopt, {{"fallback", true}}}}}}};
    const auto ext = [](std::size_t at, std::size_t len, std::size_t stride, std::size_t count, const char* mode) {
        return json{{kMeshopt, {{"buffer", 0}, {"byteOffset", at}, {"byteLength", len}, {"byteStride", stride}, {"count", count}, {"mode", mode}}}};
    };
    f.j["bufferViews"] = {
        {{"buffer", 1}, {"byteOffset", 0}, {"byteLength", p}, {"byteStride", 12}, {"extensions", ext(p_at, p_len, 12, g.vertices(), "ATTRIBUTES")}},
        {{"buffer", 1}, {"byteOffset", p}, {"byteLength", u}, {"byteStride", 8}, {"extensions", ext(u_at, u_len, 8, g.vertices(), "ATTRIBUTES")}},
        {{"buffer", 1}, {"byteOffset", p + u}, {"byteLength", i}, {"extensions", ext(i_at, i_len, index_size, g.indices.size(), index_mode)}}};
    for (int a = 0; a < 3; ++a) f.j["accessors"][a]["bufferView"] = a;
    return f;
}

/// g with f's indices (as meshopt decodes them), after checking that they
/// are g's triangles, each at most rotated.
Grid with_decoded_indices(const Grid& g, const MeshoptFile& f)
{
    EXPECT_EQ(f.indices.size(), g.indices.size());
    for (std::size_t t = 0; t + 2 < g.indices.size() && t + 2 < f.indices.size(); t += 3) {
        const std::uint32_t* a = &g.indices[t];
        const std::uint32_t* b = &f.indices[t];
        bool rotated = false;
        for (int r = 0; r < 3; ++r) rotated |= b[0] == a[r] && b[1] == a[(r + 1) % 3] && b[2] == a[(r + 2) % 3];
        EXPECT_TRUE(rotated) << "triangle " << t / 3;
    }
    Grid out = g;
    out.indices = f.indices;
    return out;
}

void expect_grid(const Scene& s, const Grid& g, const std::string& what)
{
    ASSERT_EQ(s.meshes.size(), 1u) << what;
    const TriangleMesh& m = s.meshes[0];
    ASSERT_EQ(m.positions.size(), g.vertices()) << what;
    ASSERT_EQ(m.uvs.size(), g.vertices()) << what;
    for (std::size_t k = 0; k < g.vertices(); ++k) {
        EXPECT_EQ(m.positions[k], glm::vec3(g.positions[3 * k], g.positions[3 * k + 1], g.positions[3 * k + 2])) << what << " vertex " << k;
        EXPECT_EQ(m.uvs[k], glm::vec2(g.uvs[2 * k], g.uvs[2 * k + 1])) << what << " vertex " << k;
    }
    ASSERT_EQ(m.triangles.size(), g.indices.size() / 3) << what;
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
        EXPECT_EQ(m.triangles[t], glm::uvec3(g.indices[3 * t], g.indices[3 * t + 1], g.indices[3 * t + 2])) << what << " triangle " << t;
}

TEST_F(Compression, MeshoptDecodesToTheUncompressedData)
{
    const Grid g = grid();
    const Scene plain = load_scene(write(plain_json(g), "plain.gltf"));
    expect_grid(plain, g, "plain");
    for (const auto& [mode, size] : {std::pair<const char*, std::size_t>{"TRIANGLES", 4}, {"TRIANGLES", 2}, {"INDICES", 4}, {"INDICES", 2}}) {
        const std::string what = std::string(mode) + " of " + std::to_string(size) + " bytes";
        const MeshoptFile f = meshopt_file(g, mode, size);
        const Scene s = load_scene(write(f.j, "meshopt.gltf"));
        expect_grid(s, with_decoded_indices(g, f), what);
        EXPECT_TRUE(s.warnings.empty()) << what << ": " << s.warnings[0];
        // In a GLB: the compressed data in the BIN chunk, the placeholder buffers[1].
        json glb = f.j;
        glb["buffers"][0].erase("uri");
        write_bytes(dir_ / "meshopt.glb", make_glb(glb.dump(), f.compressed));
        expect_grid(load_scene(dir_ / "meshopt.glb"), with_decoded_indices(g, f), what + " (GLB)");
    }
    // Rendered as the uncompressed file is (with the same triangles).
    const MeshoptFile f = meshopt_file(g);
    expect_same_image(render_file(write(f.j, "meshopt.gltf"), plane_request()),
                      render_file(write(plain_json(with_decoded_indices(g, f)), "rotated.gltf"), plane_request()), "meshopt");
}

TEST_F(Compression, MeshoptOnlyUsedPrefersTheCompressedData)
{
    // The fallback holds other data (zeros): what loads is the compressed.
    const Grid g = grid();
    MeshoptFile f = meshopt_file(g);
    f.j.erase("extensionsRequired");
    const std::size_t length = f.j["buffers"][1]["byteLength"];
    f.j["buffers"][1]["uri"] = data_uri(std::vector<unsigned char>(length, 0));
    const Scene s = load_scene(write(f.j, "used.gltf"));
    expect_grid(s, with_decoded_indices(g, f), "only used");
    EXPECT_TRUE(s.warnings.empty());
}

TEST_F(Compression, MeshoptExponentialFilterDecodes)
{
    // Positions through the exponential filter (16-bit mantissas): they load
    // as the filter decodes them, which is within its precision of the grid.
    Grid g = grid();
    std::vector<float> filtered(g.positions.size());
    meshopt_encodeFilterExp(filtered.data(), g.vertices(), 12, 16, g.positions.data());
    std::vector<float> expected = filtered;
    meshopt_decodeFilterExp(expected.data(), g.vertices(), 12);
    for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_NEAR(expected[k], g.positions[k], 1e-4f);
    Grid stored = g;
    stored.positions = filtered;
    MeshoptFile f = meshopt_file(stored);
    f.j["bufferViews"][0]["extensions"][kMeshopt]["filter"] = "EXPONENTIAL";
    Grid want = with_decoded_indices(g, f);
    want.positions = expected;
    expect_grid(load_scene(write(f.j, "exp.gltf")), want, "EXPONENTIAL");
}

TEST_F(Compression, MeshoptBadDataIsRefusedNamingTheBufferView)
{
    const Grid g = grid();
    const MeshoptFile f = meshopt_file(g);
    {
        SCOPED_TRACE("parent byteLength is not byteStride x count");
        json j = f.j;
        j["bufferViews"][1]["byteLength"] = std::size_t(j["bufferViews"][1]["byteLength"]) - 8;
        expect_refused(write(j, "stride.gltf"), {"bufferViews[1].byteLength", "is not the extension's byteStride 8 x count 25"});
    }
    {
        SCOPED_TRACE("parent byteStride differs");
        json j = f.j;
        j["bufferViews"][0]["byteStride"] = 16;
        expect_refused(write(j, "parent_stride.gltf"), {"bufferViews[0].byteStride", "differs from the extension's byteStride 12"});
    }
    {
        SCOPED_TRACE("ATTRIBUTES stride not a multiple of 4");
        json j = f.j;
        j["bufferViews"][1]["extensions"][kMeshopt]["byteStride"] = 6;
        expect_refused(write(j, "six.gltf"), {"bufferViews[1].extensions.EXT_meshopt_compression.byteStride", "multiple of 4"});
    }
    {
        SCOPED_TRACE("index stride 3");
        json j = f.j;
        j["bufferViews"][2]["extensions"][kMeshopt]["byteStride"] = 3;
        expect_refused(write(j, "three.gltf"), {"bufferViews[2].extensions.EXT_meshopt_compression.byteStride", "need 2 or 4"});
    }
    {
        SCOPED_TRACE("truncated compressed data");
        json j = f.j;
        j["bufferViews"][0]["extensions"][kMeshopt]["byteLength"] = 20;
        expect_refused(write(j, "truncated.gltf"), {"bufferViews[0]: EXT_meshopt_compression data", "cannot be decoded"});
    }
    {
        SCOPED_TRACE("corrupt header");
        MeshoptFile bad = f;
        const std::size_t at = bad.j["bufferViews"][2]["extensions"][kMeshopt]["byteOffset"];
        bad.compressed[at] = 0x7f;
        bad.j["buffers"][0]["uri"] = data_uri(bad.compressed);
        expect_refused(write(bad.j, "corrupt.gltf"), {"bufferViews[2]: EXT_meshopt_compression data", "cannot be decoded"});
    }
    {
        SCOPED_TRACE("compressed range past its buffer");
        json j = f.j;
        j["bufferViews"][1]["extensions"][kMeshopt]["byteOffset"] = 1 << 20;
        expect_refused(write(j, "past.gltf"), {"bufferViews[1].extensions.EXT_meshopt_compression", "exceeds buffers[0]"});
    }
    {
        SCOPED_TRACE("an uncompressed view of the placeholder");
        json j = f.j;
        j["bufferViews"][1].erase("extensions");
        expect_refused(write(j, "plain_view.gltf"), {"bufferViews[1].buffer", "buffers[1] has no data"});
    }
    {
        SCOPED_TRACE("more than the budget, before anything is allocated");
        json j = f.j;
        const std::uint64_t count = std::uint64_t(1) << 30;
        j["buffers"][1]["byteLength"] = count * 16;
        j["bufferViews"][0]["byteStride"] = 16;
        j["bufferViews"][0]["byteLength"] = count * 16;
        j["bufferViews"][0]["extensions"][kMeshopt]["byteStride"] = 16;
        j["bufferViews"][0]["extensions"][kMeshopt]["count"] = count;
        expect_refused(write(j, "huge.gltf"), {"bufferViews[0]", "more than 4294967296 bytes"});
    }
    {
        SCOPED_TRACE("unknown mode");
        json j = f.j;
        j["bufferViews"][0]["extensions"][kMeshopt]["mode"] = "VERTICES";
        expect_refused(write(j, "mode.gltf"), {"bufferViews[0].extensions.EXT_meshopt_compression.mode"});
    }
}

TEST_F(Compression, KhrMeshoptRequiredIsRefusedByName)
{
    // KHR_meshopt_compression adds a vertex codec and a filter that Debian's
    // libmeshoptimizer 0.18 does not decode: not implemented (docs/gltf.md).
    MeshoptFile f = meshopt_file(grid());
    f.j["extensionsUsed"] = {"KHR_meshopt_compression"};
    f.j["extensionsRequired"] = {"KHR_meshopt_compression"};
    expect_refused(write(f.j, "khr.gltf"), {"extensionsRequired[0]", "KHR_meshopt_compression, which hbig does not implement"});
}

// --- KHR_draco_mesh_compression ---------------------------------------------------

struct DracoFile {
    json j;
    std::vector<unsigned char> bytes;  ///< the Draco data, buffers[0]
    // What the Draco data decodes to (by the test's own decoder): per point
    // positions and uvs, and the triangles.
    std::vector<glm::vec3> positions;
    std::vector<glm::vec2> uvs;
    std::vector<glm::uvec3> triangles;
};

/// g compressed with Draco: edgebreaker or sequential, positions quantized
/// to quantization bits (0: lossless), optionally with attribute metadata.
DracoFile draco_file(const Grid& g, int method, int quantization = 0, bool metadata = false)
{
    draco::TriangleSoupMeshBuilder builder;
    const int faces = int(g.indices.size() / 3);
    builder.Start(faces);
    const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    const int uv = builder.AddAttribute(draco::GeometryAttribute::TEX_COORD, 2, draco::DT_FLOAT32);
    for (int f = 0; f < faces; ++f) {
        const std::uint32_t* t = &g.indices[std::size_t(3 * f)];
        builder.SetAttributeValuesForFace(pos, draco::FaceIndex(f), &g.positions[3 * t[0]], &g.positions[3 * t[1]], &g.positions[3 * t[2]]);
        builder.SetAttributeValuesForFace(uv, draco::FaceIndex(f), &g.uvs[2 * t[0]], &g.uvs[2 * t[1]], &g.uvs[2 * t[2]]);
    }
    if (metadata) {
        auto m = std::make_unique<draco::AttributeMetadata>();
        m->AddEntryString("name", "the grid's uvs");
        builder.AddAttributeMetadata(uv, std::move(m));
    }
    std::unique_ptr<draco::Mesh> mesh = builder.Finalize();
    draco::Encoder encoder;
    encoder.SetEncodingMethod(method);
    if (quantization > 0) encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, quantization);
    draco::EncoderBuffer out;
    EXPECT_TRUE(encoder.EncodeMeshToBuffer(*mesh, &out).ok());
    DracoFile f;
    f.bytes.assign(out.data(), out.data() + out.size());

    draco::DecoderBuffer in;
    in.Init(out.data(), out.size());
    draco::Decoder decoder;
    std::unique_ptr<draco::Mesh> decoded = decoder.DecodeMeshFromBuffer(&in).value();
    const draco::PointAttribute* p = decoded->GetAttributeByUniqueId(mesh->attribute(pos)->unique_id());
    const draco::PointAttribute* u = decoded->GetAttributeByUniqueId(mesh->attribute(uv)->unique_id());
    for (draco::PointIndex i(0); i < decoded->num_points(); ++i) {
        glm::vec3 v;
        glm::vec2 t;
        p->GetMappedValue(i, &v[0]);
        u->GetMappedValue(i, &t[0]);
        f.positions.push_back(v);
        f.uvs.push_back(t);
    }
    for (draco::FaceIndex i(0); i < decoded->num_faces(); ++i)
        f.triangles.emplace_back(decoded->face(i)[0].value(), decoded->face(i)[1].value(), decoded->face(i)[2].value());

    f.j = scene_json(f.positions.size(), 3 * f.triangles.size());
    f.j["extensionsUsed"] = {kDraco};
    f.j["extensionsRequired"] = {kDraco};
    f.j["buffers"] = {{{"byteLength", f.bytes.size()}, {"uri", data_uri(f.bytes)}}};
    f.j["bufferViews"] = {{{"buffer", 0}, {"byteLength", f.bytes.size()}}};
    f.j["meshes"][0]["primitives"][0]["extensions"] = {
        {kDraco, {{"bufferView", 0},
                  {"attributes", {{"POSITION", mesh->attribute(pos)->unique_id()}, {"TEXCOORD_0", mesh->attribute(uv)->unique_id()}}}}}};
    return f;
}

/// The decoded data of f as a plain file (as the extension's implementation
/// note says a generator writes the uncompressed fallback).
Grid decoded_grid(const DracoFile& f)
{
    Grid g;
    for (const glm::vec3& v : f.positions) g.positions.insert(g.positions.end(), {v.x, v.y, v.z});
    for (const glm::vec2& t : f.uvs) g.uvs.insert(g.uvs.end(), {t.x, t.y});
    for (const glm::uvec3& t : f.triangles) g.indices.insert(g.indices.end(), {t.x, t.y, t.z});
    return g;
}

TEST_F(Compression, DracoDecodesToTheUncompressedData)
{
    const Grid g = grid();
    const Scene plain = load_scene(write(plain_json(g), "plain.gltf"));
    for (const auto& [method, metadata] : {std::pair{draco::MESH_EDGEBREAKER_ENCODING, false}, {draco::MESH_SEQUENTIAL_ENCODING, true}}) {
        const std::string what = method == draco::MESH_EDGEBREAKER_ENCODING ? "edgebreaker" : "sequential, with metadata";
        const DracoFile f = draco_file(g, method, 0, metadata);
        const Scene s = load_scene(write(f.j, "draco.gltf"));
        EXPECT_TRUE(s.warnings.empty()) << what << ": " << s.warnings[0];
        // The loader's data is the decoder's, exactly, and lossless Draco
        // keeps the geometry: the same triangles (up to vertex order).
        expect_grid(s, decoded_grid(f), what);
        EXPECT_EQ(triangle_set(s.meshes[0].positions, s.meshes[0].triangles),
                  triangle_set(plain.meshes[0].positions, plain.meshes[0].triangles))
            << what;
        // Every uv is the original uv of the same position.
        for (std::size_t k = 0; k < s.meshes[0].positions.size(); ++k) {
            const auto it = std::find(plain.meshes[0].positions.begin(), plain.meshes[0].positions.end(), s.meshes[0].positions[k]);
            ASSERT_NE(it, plain.meshes[0].positions.end()) << what;
            EXPECT_EQ(s.meshes[0].uvs[k], plain.meshes[0].uvs[std::size_t(it - plain.meshes[0].positions.begin())]) << what;
        }
        // And renders as the same file written uncompressed does.
        const fs::path uncompressed = write(plain_json(decoded_grid(f)), "decoded.gltf");
        expect_same_image(render_file(dir_ / "draco.gltf", plane_request()), render_file(uncompressed, plane_request()), what);
    }
}

TEST_F(Compression, DracoQuantizedPositionsAreWithinTheQuantizationStep)
{
    const Grid g = grid();
    const DracoFile f = draco_file(g, draco::MESH_EDGEBREAKER_ENCODING, 11);
    const Scene s = load_scene(write(f.j, "quantized.gltf"));
    expect_grid(s, decoded_grid(f), "quantized");
    // 11 bits over the largest extent (1): a step of 1/2047, half of it the error.
    const float step = 1.0f / 2047.0f;
    for (const glm::vec3& v : s.meshes[0].positions) {
        float best = INFINITY;
        for (std::size_t k = 0; k < g.vertices(); ++k)
            best = std::min(best, glm::length(v - glm::vec3(g.positions[3 * k], g.positions[3 * k + 1], g.positions[3 * k + 2])));
        EXPECT_LE(best, step) << v.x << " " << v.y << " " << v.z;
    }
}

TEST_F(Compression, DracoOnlyUsedPrefersTheCompressedData)
{
    // The accessors keep uncompressed data (zeros): the Draco data wins.
    const Grid g = grid();
    DracoFile f = draco_file(g, draco::MESH_EDGEBREAKER_ENCODING);
    f.j.erase("extensionsRequired");
    const std::size_t n = f.positions.size(), i = 3 * f.triangles.size();
    std::vector<unsigned char> zeros(n * 20 + i * 4, 0);
    f.j["buffers"].push_back({{"byteLength", zeros.size()}, {"uri", data_uri(zeros)}});
    f.j["bufferViews"].push_back({{"buffer", 1}, {"byteOffset", 0}, {"byteLength", n * 12}});
    f.j["bufferViews"].push_back({{"buffer", 1}, {"byteOffset", n * 12}, {"byteLength", n * 8}});
    f.j["bufferViews"].push_back({{"buffer", 1}, {"byteOffset", n * 20}, {"byteLength", i * 4}});
    for (int a = 0; a < 3; ++a) f.j["accessors"][a]["bufferView"] = a + 1;
    const Scene s = load_scene(write(f.j, "used.gltf"));
    expect_grid(s, decoded_grid(f), "only used");
    EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
}

TEST_F(Compression, DracoBadDataIsRefusedNamingThePrimitiveOrAccessor)
{
    const Grid g = grid();
    const DracoFile f = draco_file(g, draco::MESH_EDGEBREAKER_ENCODING);
    const std::string prim = "meshes[0].primitives[0]";
    const auto with_bytes = [&](std::vector<unsigned char> bytes) {
        json j = f.j;
        j["buffers"][0] = {{"byteLength", bytes.size()}, {"uri", data_uri(bytes)}};
        j["bufferViews"][0]["byteLength"] = bytes.size();
        return j;
    };
    {
        SCOPED_TRACE("truncated body");
        const std::vector<unsigned char> cut(f.bytes.begin(), f.bytes.begin() + std::ptrdiff_t(f.bytes.size() / 2));
        expect_refused(write(with_bytes(cut), "truncated.gltf"), {prim + ": KHR_draco_mesh_compression data (bufferViews[0]) cannot be decoded"});
    }
    {
        SCOPED_TRACE("truncated header");
        const std::vector<unsigned char> cut(f.bytes.begin(), f.bytes.begin() + 9);
        expect_refused(write(with_bytes(cut), "header.gltf"), {prim + ": KHR_draco_mesh_compression data", "truncated Draco header"});
    }
    {
        SCOPED_TRACE("not Draco");
        std::vector<unsigned char> bad = f.bytes;
        bad[0] = 'X';
        expect_refused(write(with_bytes(bad), "magic.gltf"), {prim + ": KHR_draco_mesh_compression data", "no Draco signature"});
    }
    {
        SCOPED_TRACE("corrupt body");
        std::vector<unsigned char> bad = f.bytes;
        for (std::size_t k = 16; k < bad.size(); ++k) bad[k] = std::uint8_t(0xff - bad[k]);
        expect_refused(write(with_bytes(bad), "corrupt.gltf"), {prim + ": KHR_draco_mesh_compression data (bufferViews[0]) cannot be decoded"});
    }
    {
        SCOPED_TRACE("POSITION count differs");
        json j = f.j;
        j["accessors"][0]["count"] = f.positions.size() + 1;
        j["accessors"][1]["count"] = f.positions.size() + 1;
        expect_refused(write(j, "points.gltf"), {"accessors[0]: count " + std::to_string(f.positions.size() + 1), "points"});
    }
    {
        SCOPED_TRACE("indices count differs");
        json j = f.j;
        j["accessors"][2]["count"] = 3 * f.triangles.size() - 3;
        expect_refused(write(j, "faces.gltf"), {"accessors[2]: count " + std::to_string(3 * f.triangles.size() - 3),
                                                 "holds " + std::to_string(f.triangles.size()) + " triangles"});
    }
    {
        SCOPED_TRACE("count past the budget, before decoding");
        json j = f.j;
        j["accessors"][0]["count"] = std::uint64_t(1) << 29;
        expect_refused(write(j, "huge.gltf"), {"accessors[0]", "more than 268435456 components"});
    }
    {
        SCOPED_TRACE("component type differs from the Draco attribute's");
        json j = f.j;
        j["accessors"][1]["componentType"] = 5123;
        j["accessors"][1]["normalized"] = true;
        expect_refused(write(j, "type.gltf"), {"accessors[1]", "the Draco attribute of unique id", "FLOAT32"});
    }
    {
        SCOPED_TRACE("an attribute id the data lacks");
        json j = f.j;
        j["meshes"][0]["primitives"][0]["extensions"][kDraco]["attributes"]["TEXCOORD_0"] = 7;
        expect_refused(write(j, "id.gltf"), {prim + ".extensions.KHR_draco_mesh_compression.attributes.TEXCOORD_0", "unique id 7"});
    }
    {
        SCOPED_TRACE("an attribute the primitive lacks");
        json j = f.j;
        j["meshes"][0]["primitives"][0]["extensions"][kDraco]["attributes"]["NORMAL"] = 2;
        expect_refused(write(j, "normal.gltf"), {prim + ".extensions.KHR_draco_mesh_compression.attributes.NORMAL", "not among"});
    }
    {
        SCOPED_TRACE("no indices");
        json j = f.j;
        j["meshes"][0]["primitives"][0].erase("indices");
        expect_refused(write(j, "unindexed.gltf"), {prim + ": has no indices"});
    }
    {
        SCOPED_TRACE("schema: bufferView missing");
        json j = f.j;
        j["meshes"][0]["primitives"][0]["extensions"][kDraco].erase("bufferView");
        expect_refused(write(j, "schema.gltf"), {prim + ".extensions.KHR_draco_mesh_compression.bufferView", "required"});
    }
}

// --- Debian's assimp-testmodels -------------------------------------------------

TEST(AssimpTestModels, DracoEngineLoadsAndRenders)
{
    const fs::path dir = "/usr/share/assimp/models/glTF2/draco";
    if (!fs::exists(dir / "2CylinderEngine.gltf")) {
        // CI installs the package and sets HBIG_REQUIRE_TESTMODELS: there a missing file fails.
        if (std::getenv("HBIG_REQUIRE_TESTMODELS")) FAIL() << "HBIG_REQUIRE_TESTMODELS is set but assimp-testmodels is not installed";
        GTEST_SKIP() << "assimp-testmodels is not installed (tools/setup.sh --testmodels)";
    }
    // Copied: the scene's folder must hold its buffers (and the output).
    const fs::path out = fresh_dir();
    for (const char* file : {"2CylinderEngine.gltf", "2CylinderEngine.bin"}) fs::copy_file(dir / file, out / file);
    std::ifstream in(out / "2CylinderEngine.gltf");
    const json j = json::parse(in);
    // As many triangles as the indices say, each instance counted.
    std::vector<std::size_t> per_mesh;
    for (const json& m : j["meshes"]) {
        std::size_t n = 0;
        for (const json& p : m["primitives"]) {
            EXPECT_TRUE(p["extensions"].contains(kDraco));
            n += std::size_t(j["accessors"][std::size_t(p["indices"])]["count"]) / 3;
        }
        per_mesh.push_back(n);
    }
    std::size_t expected = 0;
    for (const json& n : j["nodes"])
        if (n.contains("mesh")) expected += per_mesh[std::size_t(n["mesh"])];
    const Scene s = load_scene(out / "2CylinderEngine.gltf");
    EXPECT_EQ(s.triangle_count(), expected);
    EXPECT_GT(expected, 10000u);
    std::string err;
    const fs::path exr = out / "engine.exr";
    EXPECT_EQ(run_hbig("render " + (out / "2CylinderEngine.gltf").string() + " -o " + exr.string() + " --res 32x32 --spp 1 --build cpu --env-color 1,1,1 --quiet",
                       &err),
              0)
        << err;
    ASSERT_TRUE(fs::exists(exr));
    // The engine fills the frame hbig fits to its bounds: most pixels see
    // it, lit by the environment (every value finite).
    const ExrImage img = read_exr(exr.string());
    std::size_t covered = 0, lit = 0;
    const std::size_t pixels = std::size_t(img.width) * std::size_t(img.height);
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
        const float a = img.at(i, j, "A"), r = img.at(i, j, "R");
        ASSERT_TRUE(std::isfinite(r)) << "pixel " << i << "," << j;
        if (a > 0.0f) ++covered;
        if (r > 0.0f) ++lit;
        }
    EXPECT_GT(covered, pixels / 4) << covered << " of " << pixels;
    EXPECT_GT(lit, covered / 2) << lit << " of " << covered;
}

}  // namespace
}  // namespace hbig::test
