// Bad input (DESIGN.md §9): each malformed scene or option gets one clear
// message naming the file (and glTF path) and exit status 2; an unwritable
// output exits 1; no case leaves a partial or temporary file behind.
#include "tracer_util.h"

#include "output/exr_output.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>
#include <fstream>
#include <cstring>
#include <limits>
#include <unistd.h>

namespace hbig::test {
namespace {

using nlohmann::json;

/// One triangle: 3 float vertices (36 bytes) then 3 uint16 indices.
std::vector<unsigned char> triangle_bin(float v0x = 0.0f, std::uint16_t i2 = 2)
{
    const float v[9] = {v0x, 0, 0, 1, 0, 0, 0, 1, 0};
    const std::uint16_t idx[3] = {0, 1, i2};
    std::vector<unsigned char> b(44, 0);
    std::memcpy(b.data(), v, 36);
    std::memcpy(b.data() + 36, idx, 6);
    return b;
}

json triangle_gltf(const std::string& uri)
{
    json j = json::parse(R"({
      "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
      "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.3, 0.3, 2]}],
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
      "buffers": [{"byteLength": 44}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]
    })");
    j["buffers"][0]["uri"] = uri;
    return j;
}

std::string data_uri(const std::vector<unsigned char>& bin) { return "data:application/octet-stream;base64," + base64(bin); }

class SceneBadInput : public ::testing::Test {
protected:
    void SetUp() override { dir_ = fresh_dir(); }

    /// Renders scene; expects status and every word of `expect` in the message.
    void expect_failure(const std::filesystem::path& scene, int status, const std::vector<std::string>& expect,
                        const std::string& extra = "")
    {
        const std::size_t before = file_count(dir_);
        std::string err;
        const std::filesystem::path out = dir_ / "out.exr";
        const int rc = run_hbig("render " + scene.string() + " -o " + out.string() + " --res 8x8 --spp 1 --build cpu --quiet " + extra, &err);
        EXPECT_EQ(rc, status) << err;
        for (const std::string& e : expect) EXPECT_NE(err.find(e), std::string::npos) << "message lacks '" << e << "': " << err;
        EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one message expected: " << err;
        EXPECT_FALSE(std::filesystem::exists(out));
        EXPECT_EQ(file_count(dir_), before) << "a temporary file was left behind";
    }

    std::filesystem::path write_gltf(const json& j, const std::string& name = "scene.gltf")
    {
        write_text(dir_ / name, j.dump());
        return dir_ / name;
    }

    std::filesystem::path dir_;
};

TEST_F(SceneBadInput, ValidTriangleRenders)
{
    const auto scene = write_gltf(triangle_gltf(data_uri(triangle_bin())));
    std::string err;
    EXPECT_EQ(run_hbig("render " + scene.string() + " -o " + (dir_ / "ok.exr").string() + " --res 8x8 --spp 1 --build cpu --quiet", &err), 0)
        << err;
    EXPECT_TRUE(std::filesystem::exists(dir_ / "ok.exr"));
}

TEST_F(SceneBadInput, TruncatedGlb)
{
    json j = triangle_gltf("");
    j["buffers"][0].erase("uri");
    std::vector<unsigned char> glb = make_glb(j.dump(), triangle_bin());
    glb.resize(glb.size() * 3 / 5);
    write_bytes(dir_ / "cut.glb", glb);
    expect_failure(dir_ / "cut.glb", 2, {"cut.glb", "truncated"});
}

TEST_F(SceneBadInput, AccessorOutOfRange)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["accessors"][0]["count"] = 10;
    expect_failure(write_gltf(j), 2, {"scene.gltf", "accessors[0]", "exceeds bufferViews[0]"});
}

TEST_F(SceneBadInput, AccessorCountOverflow)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["accessors"][0]["count"] = 4611686018427387904ull;  // stride x count overflows 64 bits
    expect_failure(write_gltf(j), 2, {"scene.gltf", "accessors[0]"});
}

TEST_F(SceneBadInput, IndexOutOfRange)
{
    expect_failure(write_gltf(triangle_gltf(data_uri(triangle_bin(0.0f, 7)))), 2,
                   {"scene.gltf", "meshes[0].primitives[0].indices", "index 7"});
}

TEST_F(SceneBadInput, MissingBufferFile)
{
    expect_failure(write_gltf(triangle_gltf("missing.bin")), 2, {"scene.gltf", "buffers[0].uri", "missing.bin", "not found"});
}

TEST_F(SceneBadInput, NanVertex)
{
    expect_failure(write_gltf(triangle_gltf(data_uri(triangle_bin(std::numeric_limits<float>::quiet_NaN())))), 2,
                   {"scene.gltf", "POSITION", "not finite"});
}

TEST_F(SceneBadInput, NanLight)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["extensionsUsed"] = {"KHR_lights_punctual"};
    j["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "point"}, {"intensity", 1e39}}};  // inf in float
    j["nodes"].push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    j["scenes"][0]["nodes"].push_back(2);
    expect_failure(write_gltf(j), 2, {"scene.gltf", "lights[0].intensity", "finite"});
}

TEST_F(SceneBadInput, LightPositionNotFinite)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "point"}, {"intensity", 1.0}}};
    j["nodes"].push_back({{"translation", {1e39, 0, 0}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    j["scenes"][0]["nodes"].push_back(2);
    expect_failure(write_gltf(j), 2, {"scene.gltf", "nodes[2]", "not finite"});
}

TEST_F(SceneBadInput, RecursiveNodeGraph)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["nodes"][0]["children"] = {2};
    j["nodes"].push_back({{"children", {0}}});
    expect_failure(write_gltf(j), 2, {"scene.gltf", "recursive"});
}

TEST_F(SceneBadInput, NodeIsItsOwnChild)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["nodes"][0]["children"] = {0};
    expect_failure(write_gltf(j), 2, {"scene.gltf", "nodes[0]", "recursive"});
}

TEST_F(SceneBadInput, AbsoluteUri)
{
    expect_failure(write_gltf(triangle_gltf("/etc/hostname")), 2, {"scene.gltf", "buffers[0].uri", "absolute"});
}

TEST_F(SceneBadInput, DotDotUri)
{
    write_bytes(dir_.parent_path() / "outside.bin", triangle_bin());
    expect_failure(write_gltf(triangle_gltf("../outside.bin")), 2, {"scene.gltf", "buffers[0].uri", "'..'"});
}

TEST_F(SceneBadInput, FileSchemeUri)
{
    expect_failure(write_gltf(triangle_gltf("file:///etc/hostname")), 2, {"scene.gltf", "buffers[0].uri"});
}

TEST_F(SceneBadInput, ZeroSizeImage)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    write_text(dir_ / "empty.png", "");
    j["images"] = {{{"uri", "empty.png"}}};
    j["textures"] = {{{"source", 0}}};
    j["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    j["meshes"][0]["primitives"][0]["material"] = 0;
    expect_failure(write_gltf(j), 2, {"scene.gltf"});
}

TEST_F(SceneBadInput, BufferViewPastBuffer)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["bufferViews"][1]["byteOffset"] = 40;
    expect_failure(write_gltf(j), 2, {"scene.gltf", "bufferViews[1]", "exceeds buffers[0]"});
}

/// triangle_gltf plus accessors[2]: TANGENT (VEC4 FLOAT x 3) after the
/// triangle, each tangent (1, 0, 0, w) but for tangent 1's x.
json tangent_gltf(float t1x = 1.0f, float w = 1.0f)
{
    std::vector<unsigned char> bin = triangle_bin();
    bin.resize(44 + 48);
    for (int k = 0; k < 3; ++k) {
        const float t[4] = {k == 1 ? t1x : 1.0f, 0, 0, w};
        std::memcpy(bin.data() + 44 + 16 * k, t, 16);
    }
    json j = triangle_gltf(data_uri(bin));
    j["buffers"][0]["byteLength"] = bin.size();
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 44}, {"byteLength", 48}});
    j["accessors"].push_back({{"bufferView", 2}, {"componentType", 5126}, {"count", 3}, {"type", "VEC4"}});
    j["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = 2;
    return j;
}

TEST_F(SceneBadInput, ValidTangentsRender)
{
    const auto scene = write_gltf(tangent_gltf());
    std::string err;
    EXPECT_EQ(run_hbig("render " + scene.string() + " -o " + (dir_ / "ok.exr").string() + " --res 8x8 --spp 1 --build cpu --quiet", &err), 0)
        << err;
}

TEST_F(SceneBadInput, TangentOfTheWrongType)
{
    json j = tangent_gltf();
    j["accessors"][2]["type"] = "VEC3";
    expect_failure(write_gltf(j), 2, {"scene.gltf", "meshes[0].primitives[0].attributes.TANGENT", "VEC4 of FLOAT"});
}

TEST_F(SceneBadInput, TangentCountDiffersFromPositions)
{
    json j = tangent_gltf();
    j["accessors"][2]["count"] = 2;
    expect_failure(write_gltf(j), 2, {"scene.gltf", "meshes[0].primitives[0].attributes.TANGENT", "count differs from POSITION"});
}

TEST_F(SceneBadInput, NanTangent)
{
    expect_failure(write_gltf(tangent_gltf(std::numeric_limits<float>::quiet_NaN())), 2,
                   {"scene.gltf", "meshes[0].primitives[0].attributes.TANGENT", "element 1", "not finite"});
}

TEST_F(SceneBadInput, TangentHandednessNotPlusOrMinusOne)
{
    expect_failure(write_gltf(tangent_gltf(1.0f, 0.5f)), 2,
                   {"scene.gltf", "meshes[0].primitives[0].attributes.TANGENT", "must be 1 or -1"});
}

TEST_F(SceneBadInput, NormalTextureIndexOutOfRange)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["materials"] = {{{"normalTexture", {{"index", 3}}}}};
    j["meshes"][0]["primitives"][0]["material"] = 0;
    expect_failure(write_gltf(j), 2, {"scene.gltf", "materials[0].normalTexture.index", "index 3 out of range"});
}

TEST_F(SceneBadInput, NormalTextureScaleNotFinite)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["textures"] = {json::object()};
    j["materials"] = {{{"normalTexture", {{"index", 0}, {"scale", 1e39}}}}};  // inf in float
    j["meshes"][0]["primitives"][0]["material"] = 0;
    expect_failure(write_gltf(j), 2, {"scene.gltf", "materials[0].normalTexture.scale", "not finite"});
}

TEST_F(SceneBadInput, NotJson)
{
    write_text(dir_ / "junk.gltf", "this is not glTF {");
    expect_failure(dir_ / "junk.gltf", 2, {"junk.gltf", "invalid JSON"});
}

TEST_F(SceneBadInput, MissingSceneFile) { expect_failure(dir_ / "nowhere.glb", 2, {"nowhere.glb", "no such file"}); }

TEST_F(SceneBadInput, UnknownOption)
{
    const auto scene = write_gltf(triangle_gltf(data_uri(triangle_bin())));
    expect_failure(scene, 2, {"--bogus"}, "--bogus");
}

TEST_F(SceneBadInput, BadNumbers)
{
    const auto scene = write_gltf(triangle_gltf(data_uri(triangle_bin())));
    expect_failure(scene, 2, {"--res"}, "--res 0x8");
    expect_failure(scene, 2, {"--cropwindow"}, "--cropwindow 0.5,0.2,0,1");
    expect_failure(scene, 2, {"--spp"}, "--spp -3");
    expect_failure(scene, 2, {"strategy"}, "--lights grid:0");
    expect_failure(scene, 2, {"camera"}, "--camera nosuchcamera");
    expect_failure(scene, 2, {"embree-anyhit"}, "--lights embree-anyhit:4");
}

TEST_F(SceneBadInput, UnwritableOutput)
{
    const auto scene = write_gltf(triangle_gltf(data_uri(triangle_bin())));
    std::string err;
    const std::string out = (dir_ / "no_such_dir" / "out.exr").string();
    EXPECT_EQ(run_hbig("render " + scene.string() + " -o " + out + " --res 8x8 --spp 1 --quiet", &err), 1) << err;
    EXPECT_NE(err.find(out), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(SceneBadInput, FrameTooLargeForTheMachine)
{
    const double memory = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
    if (memory > 100.0 * double(1 << 30)) GTEST_SKIP() << "this machine could hold a 32768x32768 frame";
    const auto scene = write_gltf(triangle_gltf(data_uri(triangle_bin())));
    std::string err;
    const std::filesystem::path out = dir_ / "huge.exr";
    EXPECT_EQ(run_hbig("render " + scene.string() + " -o " + out.string() + " --res 32768x32768 --quiet", &err), 1) << err;
    EXPECT_NE(err.find("GiB"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(SceneBadInput, RequiredExtensionThatIsNotImplementedIsRefusedByName)
{
    // (KHR_draco_mesh_compression and EXT_meshopt_compression are read:
    // tests/tracer/gltf_compression_test.cpp.)
    for (const char* ext : {"KHR_materials_anisotropy", "KHR_technique_webgl"}) {
        json j = triangle_gltf(data_uri(triangle_bin()));
        j["extensionsUsed"] = {ext};
        j["extensionsRequired"] = {ext};
        expect_failure(write_gltf(j, std::string(ext) + ".gltf"), 2, {std::string(ext) + ".gltf", "extensionsRequired[0]", ext});
    }
    // Before anything else is read: an accessor the unknown extension would
    // fill has no buffer view, which would otherwise be the message.
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["accessors"][0].erase("bufferView");
    j["extensionsUsed"] = {"KHR_lights_punctual", "KHR_technique_webgl"};
    j["extensionsRequired"] = {"KHR_lights_punctual", "KHR_technique_webgl"};
    expect_failure(write_gltf(j, "technique.gltf"), 2, {"extensionsRequired[1]", "KHR_technique_webgl"});
}

TEST_F(SceneBadInput, ExtensionListsOfTheWrongTypeAreRefused)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["extensionsRequired"] = "KHR_lights_punctual";
    expect_failure(write_gltf(j, "a.gltf"), 2, {"a.gltf", "extensionsRequired", "array"});
    j.erase("extensionsRequired");
    j["extensionsUsed"] = {"KHR_lights_punctual", 7};
    expect_failure(write_gltf(j, "b.gltf"), 2, {"b.gltf", "extensionsUsed[1]", "string"});
}

TEST_F(SceneBadInput, ImplementedRequiredExtensionsRenderAndUnknownUsedOnesWarnOnceEach)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["extensionsUsed"] = {"KHR_lights_punctual", "KHR_materials_anisotropy", "KHR_materials_specular", "KHR_materials_anisotropy",
                           "KHR_materials_iridescence", "KHR_materials_clearcoat", "KHR_materials_transmission"};
    j["extensionsRequired"] = {"KHR_lights_punctual", "KHR_materials_specular", "KHR_materials_transmission"};
    const auto scene = write_gltf(j);
    std::string err;
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + (dir_ / "ok.exr").string() + " --res 8x8 --spp 1 --build cpu", &err), 0)
        << err;
    EXPECT_TRUE(std::filesystem::exists(dir_ / "ok.exr"));
    const auto count = [&](const std::string& what) {
        std::size_t n = 0;
        for (std::size_t at = err.find(what); at != std::string::npos; at = err.find(what, at + 1)) ++n;
        return n;
    };
    EXPECT_EQ(count("warning: " + scene.string() + ": extensionsUsed: KHR_materials_anisotropy is not implemented"), 1u) << err;
    EXPECT_EQ(count("extensionsUsed: KHR_materials_iridescence is not implemented"), 1u) << err;
    EXPECT_EQ(count("KHR_materials_clearcoat is not"), 0u) << err;
    EXPECT_EQ(count("KHR_materials_transmission is not"), 0u) << err;
    EXPECT_EQ(count("KHR_lights_punctual is not"), 0u) << err;
    EXPECT_EQ(count("KHR_materials_specular is not"), 0u) << err;
}


// --- numeric admission (README "Numeric bounds"): what Embree cannot trace
// is refused naming the glTF path; radiance that would overflow is clamped.

TEST_F(SceneBadInput, CameraBeyondTheAdmittedCoordinates)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["nodes"][1]["translation"] = {0.0, 1e19, 2.0};
    expect_failure(write_gltf(j), 2, {"scene.gltf", "nodes[1]", "camera position", "beyond"});
    j["nodes"][1]["translation"] = {0.0, 1e300, 2.0};  // infinite as a float
    expect_failure(write_gltf(j), 2, {"scene.gltf", "nodes[1]", "camera position", "not finite"});
}

TEST_F(SceneBadInput, VertexBeyondTheAdmittedCoordinates)
{
    // -3.4e38 is a finite float; a mesh node scaled by 1e30 moves 1 to 1e30.
    expect_failure(write_gltf(triangle_gltf(data_uri(triangle_bin(-3.4e38f)))), 2, {"scene.gltf", "nodes[0]", "vertex", "beyond"});
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["nodes"][0]["scale"] = {1e30, 1e30, 1e30};
    expect_failure(write_gltf(j), 2, {"scene.gltf", "nodes[0]", "vertex", "beyond"});
}

TEST_F(SceneBadInput, LightBeyondTheAdmittedCoordinates)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["extensionsUsed"] = {"KHR_lights_punctual"};
    j["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "point"}, {"intensity", 1.0}, {"range", 2e19}}};
    j["nodes"].push_back({{"translation", {1e19, 0, 0}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    j["scenes"][0]["nodes"].push_back(2);
    expect_failure(write_gltf(j), 2, {"scene.gltf", "nodes[2]", "light position", "beyond"});
}

TEST_F(SceneBadInput, QuiltOffsetBeyondWhatRaysCanStartFrom)
{
    expect_failure(write_gltf(triangle_gltf(data_uri(triangle_bin()))), 2, {"--view-offset"}, "--views 2x2 --view-offset 1e20");
}

TEST_F(SceneBadInput, SceneTooLargeForTheDefaultCamera)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["nodes"][0]["translation"] = {-9e17, -9e17, 0.0};  // vertices within +-9e17: admitted, but
    j["nodes"][0]["scale"] = {1.8e18, 1.8e18, 1.0};        // the framing camera stands 2.5e18 away
    j["nodes"].erase(1);
    j["scenes"][0]["nodes"] = {0};
    j.erase("cameras");
    expect_failure(write_gltf(j), 2, {"scene.gltf", "default camera"});
}

TEST_F(SceneBadInput, HugeRadianceIsClampedWithAWarningNotInfinite)
{
    // Emission 3e38 x strength 10 and a light of intensity 1e38 without a
    // range: finite in the file, infinite once multiplied or summed.
    json j = triangle_gltf(data_uri(triangle_bin()));
    j["extensionsUsed"] = {"KHR_lights_punctual", "KHR_materials_emissive_strength"};
    j["materials"] = {{{"emissiveFactor", {1.0, 1.0, 1.0}},
                       {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 3e38}}}}}}};
    j["meshes"][0]["primitives"][0]["material"] = 0;
    j["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "point"}, {"intensity", 1e38}}};
    j["nodes"].push_back({{"translation", {0.3, 0.3, 1.0}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    j["scenes"][0]["nodes"].push_back(2);
    const auto scene = write_gltf(j);
    std::string err;
    const auto out = dir_ / "hot.exr";
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + out.string() + " --res 8x8 --spp 4 --build cpu", &err), 0) << err;
    EXPECT_NE(err.find("materials[0].emissiveFactor: radiance"), std::string::npos) << err;
    EXPECT_NE(err.find("nodes[2].extensions.KHR_lights_punctual.intensity: radiance"), std::string::npos) << err;
    const ExrImage img = read_exr(out.string());
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (const char* c : {"R", "G", "B", "A"}) EXPECT_TRUE(std::isfinite(img.at(x, y, c))) << c << " at " << x << "," << y;
}

TEST_F(SceneBadInput, JsonNestedTooDeepIsRefusedNotACrash)
{
    json j = triangle_gltf(data_uri(triangle_bin()));
    std::string text = j.dump();
    text.pop_back();  // the closing brace
    text += R"(,"extras":)" + std::string(20000, '[') + std::string(20000, ']') + "}";
    write_text(dir_ / "deep.gltf", text);
    expect_failure(dir_ / "deep.gltf", 2, {"deep.gltf", "nested deeper than 512"});
    // Brackets inside strings do not count.
    j["extras"] = {{"note", std::string(2000, '[')}};
    std::string err;
    EXPECT_EQ(run_hbig("render " + write_gltf(j, "strings.gltf").string() + " -o " + (dir_ / "s.exr").string() +
                           " --res 8x8 --spp 1 --build cpu --quiet",
                       &err),
              0)
        << err;
}


TEST_F(SceneBadInput, SymlinkLeavingTheSceneFolder)
{
    // The link is inside the folder; what it names is not.
    const auto outside = dir_.parent_path() / (dir_.filename().string() + "_outside.bin");
    write_bytes(outside, triangle_bin());
    std::filesystem::create_symlink(outside, dir_ / "link.bin");
    expect_failure(write_gltf(triangle_gltf("link.bin")), 2, {"scene.gltf", "buffers[0].uri", "outside the scene's folder"});
    std::filesystem::remove(outside);
    // A link that stays inside is fine.
    write_bytes(dir_ / "real.bin", triangle_bin());
    std::filesystem::create_symlink("real.bin", dir_ / "inside.bin");
    std::string err;
    EXPECT_EQ(run_hbig("render " + write_gltf(triangle_gltf("inside.bin"), "in.gltf").string() + " -o " + (dir_ / "in.exr").string() +
                           " --res 8x8 --spp 1 --build cpu --quiet",
                       &err),
              0)
        << err;
}


/// A PNG header declaring w x h pixels of a colour type (6 RGBA, 0 grey) and
/// no pixel data: enough for stb's size query, a bomb for a decoder.
std::vector<unsigned char> png_header(std::uint32_t w, std::uint32_t h, unsigned char color_type = 6)
{
    std::vector<unsigned char> b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
    for (std::uint32_t v : {w, h})
        for (int k = 3; k >= 0; --k) b.push_back(static_cast<unsigned char>(v >> (8 * k)));
    b.insert(b.end(), {8, color_type, 0, 0, 0, 0, 0, 0, 0});  // 8 bits, then the CRC (stb does not check it)
    return b;
}

TEST_F(SceneBadInput, ImagesPastThePixelBudgetAreRefusedAndUnusedOnesNotDecoded)
{
    write_bytes(dir_ / "bomb.png", png_header(20000, 20000, 0));  // grey: stb itself would try (under 2^30 bytes)
    json j = triangle_gltf(data_uri(triangle_bin()));
    // 16 declared 8192^2 images that no material reads: not decoded, so the
    // file loads at once (decoding them would take 4 GiB and fail).
    write_bytes(dir_ / "big.png", png_header(8192, 8192));
    for (int k = 0; k < 16; ++k) j["images"].push_back({{"uri", "big.png"}});
    std::string err;
    EXPECT_EQ(run_hbig("render " + write_gltf(j, "unused.gltf").string() + " -o " + (dir_ / "u.exr").string() +
                           " --res 8x8 --spp 1 --build cpu --quiet",
                       &err),
              0)
        << err;
    // One that a material reads, past 2^28 pixels: refused before decoding.
    j["images"] = {{{"uri", "bomb.png"}}};
    j["textures"] = {{{"source", 0}}};
    j["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    j["meshes"][0]["primitives"][0]["material"] = 0;
    expect_failure(write_gltf(j, "bomb.gltf"), 2, {"bomb.gltf", "images[0]", "20000x20000", "pixels"});
}


TEST_F(SceneBadInput, FuzzRegressionsGiveTheirStatusAndMessage)
{
    // tests/tracer/fuzz_regressions/cases.txt: FILE STATUS TEXT.
    const std::filesystem::path folder = std::filesystem::path(HBIG_SOURCE_DIR) / "tests/tracer/fuzz_regressions";
    std::ifstream cases(folder / "cases.txt");
    std::string line;
    int checked = 0;
    while (std::getline(cases, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream in(line);
        std::string file, text;
        int status = -1;
        in >> file >> status;
        std::getline(in >> std::ws, text);
        std::string err;
        const auto out = dir_ / "replay.exr";
        const int rc = run_hbig("render " + (folder / file).string() + " -o " + out.string() + " --res 8x8 --spp 1 --build cpu", &err);
        EXPECT_EQ(rc, status) << file << ": " << err;
        EXPECT_NE(err.find(text), std::string::npos) << file << ": " << err;
        if (status != 0) {
            EXPECT_FALSE(std::filesystem::exists(out)) << file;
        }
        std::filesystem::remove(out);
        ++checked;
    }
    EXPECT_GE(checked, 10);
}


TEST_F(SceneBadInput, AMeshInstancedPastTheTriangleBudgetIsRefusedUpFront)
{
    // 1,024 triangles drawn by 262,145 nodes: past 2^28 triangles, about 34
    // GiB flattened; refused before the first instance is read.
    std::vector<unsigned char> bin(1024 * 9 * sizeof(float), 0);
    for (std::size_t t = 0; t < 1024; ++t) {
        const float v[9] = {float(t), 0, 0, float(t) + 1, 0, 0, float(t), 1, 0};
        std::memcpy(bin.data() + t * sizeof(v), v, sizeof(v));
    }
    json j = json::parse(R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [{"children": []}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
      "buffers": [{"byteLength": 36864}], "bufferViews": [{"buffer": 0, "byteLength": 36864}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3072, "type": "VEC3"}]})");
    j["buffers"][0]["uri"] = data_uri(bin);
    json& children = j["nodes"][0]["children"];
    for (int k = 1; k <= 262145; ++k) {
        children.push_back(k);
        j["nodes"].push_back({{"mesh", 0}});
    }
    expect_failure(write_gltf(j, "instanced.gltf"), 2, {"instanced.gltf", "nodes", "would flatten to more than"});
}

}  // namespace
}  // namespace hbig::test
