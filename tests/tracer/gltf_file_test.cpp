// The glTF file layer (scene/gltf_file.cpp, scene/gltf_schema.cpp,
// scene/gltf_nodes.cpp): nodes, scenes and lights read from the one parse
// equal what tinygltf reads from the whole file; the
// validator-verdict set in gltf_schema/ (what the glTF 2.0 schema forbids is
// refused with exit 2 and one message naming the file and glTF path, valid
// files render), and the image extensions' fallbacks (EXT_texture_webp,
// KHR_texture_basisu, MSFT_texture_dds when only used).
#include "tracer_util.h"

#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <webp/encode.h>
#include <webp/types.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

namespace hbig::test {
namespace {

using nlohmann::json;

const std::filesystem::path kCaseDir = std::filesystem::path(HBIG_SOURCE_DIR) / "tests" / "tracer" / "gltf_schema";

struct Case {
    std::string file;
    int status = 0;
    std::string message;  ///< what the message must contain after "file: "
};

std::vector<Case> read_cases()
{
    std::vector<Case> cases;
    std::ifstream in(kCaseDir / "cases.txt");
    for (std::string line; std::getline(in, line);) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream row(line);
        Case c;
        row >> c.file >> c.status;
        std::getline(row >> std::ws, c.message);
        cases.push_back(c);
    }
    return cases;
}

std::size_t count_of(const std::string& text, const std::string& what)
{
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

// Through the program: the exit status, one message naming the file and the
// glTF path, and no output (not even a temporary file) on refusal. Every
// valid case and every third refused one (each run starts the program: the
// loader test below gives every case its verdict in-process).
TEST(SchemaSet, RenderGivesTheValidatorsVerdict)
{
    const auto dir = fresh_dir();
    std::size_t refused = 0;
    for (const Case& c : read_cases()) {
        if (c.status != 0 && refused++ % 3 != 0) continue;
        SCOPED_TRACE(c.file);
        const std::filesystem::path scene = dir / c.file, out = dir / "out.exr";
        std::filesystem::copy_file(kCaseDir / c.file, scene);
        std::string err;
        const int rc = run_hbig("render " + scene.string() + " -o " + out.string() + " --res 8x8 --spp 1 --build cpu --quiet", &err);
        EXPECT_EQ(rc, c.status) << err;
        if (c.status == 0) {
            EXPECT_TRUE(std::filesystem::exists(out));
        } else {
            EXPECT_NE(err.find(scene.string() + ": " + c.message), std::string::npos) << "the message lacks '" << c.message << "': " << err;
            EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one message expected: " << err;
            EXPECT_FALSE(std::filesystem::exists(out));
            EXPECT_EQ(file_count(dir), 1u) << "a file was left behind";
        }
        std::filesystem::remove(out);
        std::filesystem::remove(scene);
    }
}

// In-process, each file and the same JSON as a GLB's JSON chunk.
TEST(SchemaSet, LoaderGivesTheSameVerdictForGltfAndGlb)
{
    const auto dir = fresh_dir();
    for (const Case& c : read_cases()) {
        std::ifstream in(kCaseDir / c.file);
        std::stringstream text;
        text << in.rdbuf();
        const std::filesystem::path glb = dir / (std::filesystem::path(c.file).stem().string() + ".glb");
        write_bytes(glb, make_glb(text.str(), {}));
        for (const std::filesystem::path& file : {kCaseDir / c.file, glb}) {
            SCOPED_TRACE(file.string());
            if (c.status == 0) {
                EXPECT_NO_THROW(load_scene(file));
                continue;
            }
            try {
                load_scene(file);
                ADD_FAILURE() << "loaded; expected '" << c.message << "'";
            } catch (const SceneError& e) {
                EXPECT_NE(std::string(e.what()).find(file.string() + ": " + c.message), std::string::npos) << e.what();
            }
        }
    }
}

TEST(SchemaSet, ManifestListsEveryFileAndBothVerdicts)
{
    const std::vector<Case> cases = read_cases();
    std::set<std::string> listed;
    std::size_t valid = 0;
    for (const Case& c : cases) {
        EXPECT_TRUE(listed.insert(c.file).second) << c.file << " is listed twice";
        EXPECT_TRUE(std::filesystem::is_regular_file(kCaseDir / c.file)) << c.file;
        EXPECT_TRUE(c.status == 0 || c.status == 2) << c.file;
        EXPECT_EQ(c.status == 0, c.message.empty()) << c.file << ": a refusal names its message, a valid file none";
        valid += c.status == 0;
    }
    for (const auto& entry : std::filesystem::directory_iterator(kCaseDir))
        if (entry.path().extension() == ".gltf") {
            EXPECT_TRUE(listed.count(entry.path().filename().string())) << entry.path() << " is not in cases.txt";
        }
    EXPECT_GE(valid, 3u);
    EXPECT_GE(cases.size() - valid, 60u);
}

// --- image extensions ----------------------------------------------------------

/// A 2x2 PNG of one colour, written by OpenImageIO.
void write_png(const std::filesystem::path& file, unsigned char r, unsigned char g, unsigned char b)
{
    const unsigned char pixels[12] = {r, g, b, r, g, b, r, g, b, r, g, b};
    std::string why;
    ASSERT_TRUE(write_test_image(file, 2, 2, 3, PixelFormat::UInt8, pixels, &why)) << why;
}

/// A triangle with UVs and a base-colour texture; the texture's JSON is given.
json textured_triangle(const json& texture, const json& images)
{
    const float v[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1};  // positions, then uvs
    std::vector<unsigned char> bin(60);
    std::memcpy(bin.data(), v, 60);
    json j = json::parse(R"({
      "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
      "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.3, 0.3, 2]}],
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
      "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
      "buffers": [{"byteLength": 60}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                    {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}]
    })");
    j["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin);
    j["textures"] = {texture};
    j["images"] = images;
    return j;
}

struct ImageExtension {
    const char* name;
    const char* file;
    std::vector<unsigned char> bytes;  ///< a few bytes with the format's signature, not a decodable image
};

/// The image extensions hbig does not decode (no decoder in Debian): their
/// textures fall back. EXT_texture_webp is read (the WebP tests below).
std::vector<ImageExtension> image_extensions()
{
    const auto bytes = [](std::string_view s) { return std::vector<unsigned char>(s.begin(), s.end()); };
    return {{"KHR_texture_basisu", "t.ktx2", bytes("\xABKTX 20\xBB\r\n\x1A\n\x01\x02\x03\x04")},
            {"MSFT_texture_dds", "t.dds", bytes("DDS |\0\0\0")}};
}

/// A 2x2 lossless WebP, libwebp-encoded: texels (row-major from the top)
/// green, blue, half-transparent white, black.
std::vector<unsigned char> webp_image()
{
    const unsigned char rgba[16] = {0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128, 0, 0, 0, 255};
    std::uint8_t* out = nullptr;
    const std::size_t n = WebPEncodeLosslessRGBA(rgba, 2, 2, 8, &out);
    std::vector<unsigned char> bytes(out, out + n);
    WebPFree(out);
    return bytes;
}

class ImageFallback : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fresh_dir();
        write_png(dir_ / "fallback.png", 255, 0, 0);
    }
    std::filesystem::path write(const json& j, const std::string& name)
    {
        write_text(dir_ / name, j.dump());
        return dir_ / name;
    }
    std::filesystem::path dir_;
};

TEST_F(ImageFallback, UsedImageExtensionFallsBackToTheTexturesSource)
{
    for (const ImageExtension& ext : image_extensions()) {
        write_bytes(dir_ / ext.file, ext.bytes);
        json j = textured_triangle({{"source", 1}, {"extensions", {{ext.name, {{"source", 0}}}}}},
                                   {{{"uri", ext.file}}, {{"uri", "fallback.png"}}});
        j["extensionsUsed"] = {ext.name};
        for (const std::string& name : {std::string(ext.name) + ".gltf", std::string(ext.name) + ".glb"}) {
            const std::filesystem::path file = name.ends_with(".glb") ? dir_ / name : write(j, name);
            if (name.ends_with(".glb")) write_bytes(file, make_glb(j.dump(), {}));
            const Scene s = load_scene(file);
            ASSERT_EQ(s.textures.size(), 1u) << name;
            EXPECT_EQ(s.materials[0].base_color_texture.texture, 0) << name;
            EXPECT_NEAR(s.textures[0].texels[0].r, 1.0f, 1e-6f) << name << ": the fallback PNG's red";
            EXPECT_NEAR(s.textures[0].texels[0].g, 0.0f, 1e-6f) << name;
            std::string all;
            for (const std::string& w : s.warnings) all += w + "\n";
            EXPECT_EQ(s.warnings.size(), 1u) << all;
            EXPECT_EQ(count_of(all, std::string(ext.name) + " is not implemented; textures use their fallback source"), 1u) << all;
            EXPECT_EQ(count_of(all, "what it adds is ignored"), 0u) << all;
        }
    }
}

// --- EXT_texture_webp ------------------------------------------------------------

TEST_F(ImageFallback, WebpImagesAreDecodedAndPreferredToTheFallbackInGltfAndGlb)
{
    // The texture's source is the red PNG, its EXT_texture_webp source the
    // WebP: the WebP's texels, exactly (lossless), and no warning.
    const std::vector<unsigned char> webp = webp_image();
    write_bytes(dir_ / "t.webp", webp);
    json j = textured_triangle({{"source", 1}, {"extensions", {{"EXT_texture_webp", {{"source", 0}}}}}},
                               {{{"uri", "t.webp"}}, {{"uri", "fallback.png"}}});
    j["extensionsUsed"] = {"EXT_texture_webp"};
    const auto check = [](const Scene& s, const std::string& what) {
        ASSERT_EQ(s.textures.size(), 1u) << what;
        ASSERT_EQ(s.textures[0].width, 2) << what;
        const std::vector<glm::vec4>& t = s.textures[0].texels;
        EXPECT_EQ(t[0], glm::vec4(0, 1, 0, 1)) << what;  // sRGB 0 and 1 decode exactly
        EXPECT_EQ(t[1], glm::vec4(0, 0, 1, 1)) << what;
        EXPECT_EQ(t[2], glm::vec4(1, 1, 1, 128.0f / 255.0f)) << what;
        EXPECT_EQ(t[3], glm::vec4(0, 0, 0, 1)) << what;
        EXPECT_TRUE(s.warnings.empty()) << what << ": " << (s.warnings.empty() ? "" : s.warnings[0]);
    };
    check(load_scene(write(j, "t.gltf")), "t.gltf");
    // A GLB with both images in buffer views of the BIN chunk: the WebP, then the PNG.
    std::ifstream in(dir_ / "fallback.png", std::ios::binary);
    const std::vector<unsigned char> png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<unsigned char> bin = webp;
    bin.resize((bin.size() + 3) / 4 * 4, 0);
    const std::size_t png_at = bin.size();
    bin.insert(bin.end(), png.begin(), png.end());
    json g = textured_triangle({{"source", 1}, {"extensions", {{"EXT_texture_webp", {{"source", 0}}}}}},
                               {{{"bufferView", 2}, {"mimeType", "image/webp"}}, {{"bufferView", 3}, {"mimeType", "image/png"}}});
    g["extensionsUsed"] = {"EXT_texture_webp"};
    g["buffers"] = {{{"byteLength", bin.size()}}, g["buffers"][0]};
    for (json& v : g["bufferViews"]) v["buffer"] = 1;
    g["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 0}, {"byteLength", webp.size()}});
    g["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", png_at}, {"byteLength", png.size()}});
    write_bytes(dir_ / "t.glb", make_glb(g.dump(), bin));
    check(load_scene(dir_ / "t.glb"), "t.glb");
}

TEST_F(ImageFallback, ARequiredWebpWithoutFallbackRenders)
{
    write_bytes(dir_ / "t.webp", webp_image());
    json j = textured_triangle({{"extensions", {{"EXT_texture_webp", {{"source", 0}}}}}}, {{{"uri", "t.webp"}}});
    j["extensionsUsed"] = {"EXT_texture_webp"};
    j["extensionsRequired"] = {"EXT_texture_webp"};
    const auto file = write(j, "t.gltf");
    const Scene s = load_scene(file);
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].texels[1], glm::vec4(0, 0, 1, 1));
    std::string err;
    EXPECT_EQ(run_hbig("render " + file.string() + " -o " + (dir_ / "o.exr").string() + " --res 8x8 --spp 1 --build cpu --quiet", &err), 0) << err;
}

TEST_F(ImageFallback, BrokenWebpImagesAreRefusedNamingTheImage)
{
    std::vector<unsigned char> cut = webp_image();
    cut.erase(cut.end() - 6, cut.end());  // the pixels cut short
    std::vector<unsigned char> garbage(std::begin("RIFF\x1a\0\0\0WEBPVP8L\x0d\0\0\0\x2f\0\0\0"), std::end("RIFF\x1a\0\0\0WEBPVP8L\x0d\0\0\0\x2f\0\0\0") - 1);
    // (A WebP's header gives its size, at most 16384 x 16384 by the format:
    // the image budget is checked on it before anything is decoded.)
    for (const auto& [bytes, what] : {std::pair{cut, "cannot"}, std::pair{garbage, "cannot"}}) {
        write_bytes(dir_ / "t.webp", bytes);
        json j = textured_triangle({{"source", 1}, {"extensions", {{"EXT_texture_webp", {{"source", 0}}}}}},
                                   {{{"uri", "t.webp"}}, {{"uri", "fallback.png"}}});
        j["extensionsUsed"] = {"EXT_texture_webp"};
        const auto file = write(j, "t.gltf");
        std::string err;
        EXPECT_EQ(run_hbig("render " + file.string() + " -o " + (dir_ / "o.exr").string() + " --res 8x8 --spp 1 --build cpu --quiet", &err), 2)
            << what;
        EXPECT_NE(err.find("images[0]"), std::string::npos) << what << ": " << err;
        EXPECT_NE(err.find(what), std::string::npos) << err;
        EXPECT_FALSE(std::filesystem::exists(dir_ / "o.exr"));
    }
    // The extension's source must be an image.
    json j = textured_triangle({{"source", 0}, {"extensions", {{"EXT_texture_webp", {{"source", 5}}}}}}, {{{"uri", "fallback.png"}}});
    std::string err;
    EXPECT_EQ(run_hbig("render " + write(j, "i.gltf").string() + " -o " + (dir_ / "o.exr").string() + " --res 8x8 --spp 1 --quiet", &err), 2);
    EXPECT_NE(err.find("textures[0].extensions.EXT_texture_webp.source"), std::string::npos) << err;
}

TEST_F(ImageFallback, TextureWithOnlyTheExtensionsImageRendersUntexturedWithOneWarning)
{
    for (const ImageExtension& ext : image_extensions()) {
        write_bytes(dir_ / ext.file, ext.bytes);
        // Two materials share the texture: still one warning.
        json j = textured_triangle({{"extensions", {{ext.name, {{"source", 0}}}}}}, {{{"uri", ext.file}}});
        j["materials"].push_back(j["materials"][0]);
        j["extensionsUsed"] = {ext.name};
        const auto file = write(j, std::string(ext.name) + ".gltf");
        const Scene s = load_scene(file);
        EXPECT_TRUE(s.textures.empty());
        EXPECT_EQ(s.materials[0].base_color_texture.texture, -1);
        std::string all;
        for (const std::string& w : s.warnings) all += w + "\n";
        EXPECT_EQ(count_of(all, file.string() + ": textures[0]: no image hbig can decode"), 1u) << all;
        EXPECT_EQ(count_of(all, std::string(ext.name) + " is not implemented"), 2u) << all;  // the list's and the texture's
        std::string err;
        const auto out = dir_ / (std::string(ext.name) + ".exr");
        EXPECT_EQ(run_hbig("render " + file.string() + " -o " + out.string() + " --res 8x8 --spp 1 --build cpu", &err), 0) << err;
        EXPECT_TRUE(std::filesystem::exists(out));
        EXPECT_EQ(count_of(err, "textures[0]: no image hbig can decode"), 1u) << err;
    }
}

TEST_F(ImageFallback, TextureSourceOfAnUndecodableFormatRendersUntextured)
{
    const ImageExtension ktx2 = image_extensions()[0];
    write_bytes(dir_ / "photo.bin", ktx2.bytes);  // no telling name: the signature says KTX2
    const Scene s = load_scene(write(textured_triangle({{"source", 0}}, {{{"uri", "photo.bin"}}}), "t.gltf"));
    EXPECT_EQ(s.materials[0].base_color_texture.texture, -1);
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_NE(s.warnings[0].find("textures[0]: no image hbig can decode (source images[0] is image/ktx2)"), std::string::npos) << s.warnings[0];
}

TEST_F(ImageFallback, RequiredImageExtensionIsRefusedByName)
{
    for (const ImageExtension& ext : image_extensions()) {
        write_bytes(dir_ / ext.file, ext.bytes);
        json j = textured_triangle({{"source", 1}, {"extensions", {{ext.name, {{"source", 0}}}}}},
                                   {{{"uri", ext.file}}, {{"uri", "fallback.png"}}});
        j["extensionsUsed"] = {ext.name};
        j["extensionsRequired"] = {ext.name};
        const auto file = write(j, std::string(ext.name) + ".gltf");
        try {
            load_scene(file);
            ADD_FAILURE() << ext.name << " required but loaded";
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("extensionsRequired[0]: the file requires " + std::string(ext.name)), std::string::npos)
                << e.what();
        }
    }
}

TEST_F(ImageFallback, UndecodablePngIsStillRefused)
{
    write_text(dir_ / "broken.png", "\x89PNG\r\n\x1a\n but nothing after");
    std::string err;
    const auto file = write(textured_triangle({{"source", 0}}, {{{"uri", "broken.png"}}}), "t.gltf");
    EXPECT_EQ(run_hbig("render " + file.string() + " -o " + (dir_ / "o.exr").string() + " --res 8x8 --spp 1 --build cpu --quiet", &err), 2);
    EXPECT_NE(err.find(file.string() + ": "), std::string::npos) << err;
    EXPECT_NE(err.find("image[0]"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "o.exr"));
}

TEST_F(ImageFallback, WebpDataUriIsRefusedClearly)
{
    json j = textured_triangle({{"source", 0}}, {{{"uri", "data:image/webp;base64," + base64(webp_image())}}});
    try {
        load_scene(write(j, "t.gltf"));
        ADD_FAILURE() << "loaded";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("images[0].uri: a data: URI of type 'image/webp' cannot be read"), std::string::npos) << e.what();
    }
}

// --- accessors without a bufferView ---------------------------------------------

TEST_F(ImageFallback, ATexcoordAccessorWithoutABufferViewReadsAsZerosAndSamplesTexelZero)
{
    // glTF: an accessor without a bufferView is all zeros (sparse values
    // aside). The triangle's TEXCOORD_0 then reads (0, 0) at every vertex,
    // which with magFilter NEAREST is texel (0, 0) exactly; with the
    // default (bilinear) filter and REPEAT, uv (0, 0) is the corner the four
    // corner texels share, so it is their mean, as glTF's filtering says.
    const unsigned char px[12] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};  // red, green / blue, white
    std::string why;
    ASSERT_TRUE(write_test_image(dir_ / "four.png", 2, 2, 3, PixelFormat::UInt8, px, &why)) << why;
    json j = textured_triangle({{"source", 0}, {"sampler", 0}}, {{{"uri", "four.png"}}});
    j["accessors"][1].erase("bufferView");
    j["samplers"] = {{{"magFilter", 9728}}};  // NEAREST
    const Scene nearest = load_scene(write(j, "nearest.gltf"));
    EXPECT_EQ(nearest.meshes[0].uvs, (std::vector<glm::vec2>(3, glm::vec2(0.0f))));
    EXPECT_EQ(nearest.textures[0].sample({0.0f, 0.0f}), glm::vec4(1, 0, 0, 1));
    j["samplers"] = {json::object()};
    const Scene linear = load_scene(write(j, "linear.gltf"));
    const glm::vec4 mean = linear.textures[0].sample({0.0f, 0.0f});
    EXPECT_NEAR(mean.r, 0.5f, 1e-6f);
    EXPECT_NEAR(mean.g, 0.5f, 1e-6f);
    EXPECT_NEAR(mean.b, 0.5f, 1e-6f);
    // Sparse values over the zeros: vertex 2 alone moves.
    const float uv2[2] = {0.75f, 0.25f};
    const std::uint8_t index = 2;
    std::vector<unsigned char> bin(12);
    std::memcpy(bin.data(), &index, 1);
    std::memcpy(bin.data() + 4, uv2, 8);
    j["buffers"].push_back({{"byteLength", 12}, {"uri", "data:application/octet-stream;base64," + base64(bin)}});
    j["bufferViews"].push_back({{"buffer", 1}, {"byteOffset", 0}, {"byteLength", 1}});
    j["bufferViews"].push_back({{"buffer", 1}, {"byteOffset", 4}, {"byteLength", 8}});
    j["accessors"][1]["sparse"] = {{"count", 1}, {"indices", {{"bufferView", 2}, {"componentType", 5121}}}, {"values", {{"bufferView", 3}}}};
    const Scene sparse = load_scene(write(j, "sparse.gltf"));
    EXPECT_EQ(sparse.meshes[0].uvs, (std::vector<glm::vec2>{{0, 0}, {0, 0}, {0.75f, 0.25f}}));
}

// --- nodes, scenes and lights from the one parse (scene/gltf_nodes.h) --------

/// The triangle of the verdict set with nodes, lights and scenes that use
/// every field tinygltf reads, in every JSON type, and root extras that
/// grow when written back (1e5 is written 100000.0) when long.
std::string every_field_gltf(std::size_t root_extras)
{
    std::ifstream in(kCaseDir / "valid_triangle.gltf");
    json j = json::parse(in);
    json lights = json::array();
    lights.push_back({{"type", "point"}, {"name", "p\"\\\u00e9\n"}, {"color", {0.5, 1, 0.25}}, {"intensity", 3}, {"range", 2.5}});
    lights.push_back({{"type", "spot"},
                      {"spot", {{"innerConeAngle", 0.1}, {"outerConeAngle", 0.7}, {"extras", {{"k", "v"}}}}},
                      {"extras", {{"n", nullptr}, {"list", {1, 2.5, "x", true, json::array(), json::object()}}}}});
    lights.push_back({{"type", "directional"}, {"extensions", {{"EXT_unknown", {{"a", {{"b", -7}}}}}, {"EXT_empty", json::object()}}}});
    j["extensions"]["KHR_lights_punctual"] = {{"lights", lights}, {"note", "kept"}};
    json& nodes = j["nodes"];
    const std::size_t first = nodes.size();
    nodes.push_back({{"name", "a"}, {"translation", {1, 2, 3}}, {"rotation", {0, 0, 0, 1}}, {"scale", {1, 2, 1}},
                     {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}, {"children", {first + 1, first + 2}}});
    nodes.push_back({{"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 4, 5, 6, 1}},
                     {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}, {"extras", "text"}});
    nodes.push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}, {"extras", {{"big", 4294967296LL}, {"f", 1e-300}}}});
    nodes.push_back({{"name", "unused"}, {"weights", {0.5, 0.25}}});
    j["scenes"][0]["nodes"].push_back(first);
    j["scenes"][0]["name"] = "main";
    j["scenes"][0]["extras"] = {{"s", 1}};
    j["scenes"].push_back({{"nodes", {first + 3}}});
    std::string text = j.dump();
    std::string extras;
    for (std::size_t i = 0; i < root_extras; ++i) extras += (i ? ",1e5" : "1e5");
    text.insert(text.size() - 1, ",\"extras\":[" + extras + "]");
    return text;
}

/// The whole file read by tinygltf alone, as before gltf_nodes.
tinygltf::Model tinygltf_model(const std::string& text)
{
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string err, warn;
    EXPECT_TRUE(loader.LoadASCIIFromString(&model, &err, &warn, text.data(), unsigned(text.size()), "")) << err;
    return model;
}

void expect_same_model(const tinygltf::Model& got, const tinygltf::Model& want)
{
    ASSERT_EQ(got.nodes.size(), want.nodes.size());
    for (std::size_t i = 0; i < want.nodes.size(); ++i) EXPECT_TRUE(got.nodes[i] == want.nodes[i]) << "nodes[" << i << "]";
    ASSERT_EQ(got.lights.size(), want.lights.size());
    for (std::size_t i = 0; i < want.lights.size(); ++i) EXPECT_TRUE(got.lights[i] == want.lights[i]) << "lights[" << i << "]";
    ASSERT_EQ(got.scenes.size(), want.scenes.size());
    for (std::size_t i = 0; i < want.scenes.size(); ++i) EXPECT_TRUE(got.scenes[i] == want.scenes[i]) << "scenes[" << i << "]";
    EXPECT_TRUE(got.meshes == want.meshes);
    EXPECT_TRUE(got.accessors == want.accessors);
    EXPECT_TRUE(got.buffers == want.buffers);
    EXPECT_TRUE(got.cameras == want.cameras);
    EXPECT_TRUE(got.extras == want.extras);
    EXPECT_EQ(got.defaultScene, want.defaultScene);
    EXPECT_EQ(got.extensionsUsed, want.extensionsUsed);
    // The root's KHR_lights_punctual keeps all but its lights (in model.lights).
    ASSERT_TRUE(got.extensions.count("KHR_lights_punctual"));
    EXPECT_TRUE(got.extensions.at("KHR_lights_punctual").Get("note") == want.extensions.at("KHR_lights_punctual").Get("note"));
    EXPECT_FALSE(got.extensions.at("KHR_lights_punctual").Has("lights"));
}

TEST(GltfNodes, NodesScenesAndLightsEqualTinygltfsOwnReadingInGltfAndGlb)
{
    const auto dir = fresh_dir();
    // 0: the JSON tinygltf reads is shorter than the file's (written in
    // place in the GLB); 4,000: longer (the GLB is copied).
    for (std::size_t extras : {std::size_t(0), std::size_t(4000)}) {
        const std::string text = every_field_gltf(extras);
        const tinygltf::Model want = tinygltf_model(text);
        ASSERT_EQ(want.nodes.size(), 6u);
        ASSERT_EQ(want.lights.size(), 3u);
        write_text(dir / "every.gltf", text);
        write_bytes(dir / "every.glb", make_glb(text, {}));
        for (const char* file : {"every.gltf", "every.glb"}) {
            SCOPED_TRACE(std::string(file) + ", root extras " + std::to_string(extras));
            expect_same_model(load_gltf_model(dir / file), want);
        }
    }
}

TEST(GltfNodes, WrittenModelsReadBackTheSameInGltfAndGlb)
{
    const auto dir = fresh_dir();
    write_text(dir / "every.gltf", every_field_gltf(0));
    const tinygltf::Model model = load_gltf_model(dir / "every.gltf");
    for (const char* file : {"out.gltf", "out.glb"}) {
        SCOPED_TRACE(file);
        write_gltf_model(model, dir / file);
        const tinygltf::Model back = load_gltf_model(dir / file);
        ASSERT_EQ(back.nodes.size(), model.nodes.size());
        for (std::size_t i = 0; i < model.nodes.size(); ++i) EXPECT_TRUE(back.nodes[i] == model.nodes[i]) << "nodes[" << i << "]";
        ASSERT_EQ(back.lights.size(), model.lights.size());
        for (std::size_t i = 0; i < model.lights.size(); ++i) EXPECT_TRUE(back.lights[i] == model.lights[i]) << "lights[" << i << "]";
        EXPECT_TRUE(back.scenes == model.scenes);
        EXPECT_TRUE(back.meshes == model.meshes);
        EXPECT_TRUE(back.buffers[0].data == model.buffers[0].data);
        EXPECT_EQ(back.defaultScene, model.defaultScene);
        EXPECT_TRUE(back.extensions.at("KHR_lights_punctual").Get("note") == model.extensions.at("KHR_lights_punctual").Get("note"));
        EXPECT_NE(std::find(back.extensionsUsed.begin(), back.extensionsUsed.end(), "KHR_lights_punctual"), back.extensionsUsed.end());
    }
}

TEST(GltfNodes, ASceneOfManyLightsLoadsEveryLightAtItsNode)
{
    std::ifstream in(kCaseDir / "valid_triangle.gltf");
    json j = json::parse(in);
    constexpr int kLights = 20000;  // more than one block of the parallel read
    json lights = json::array();
    for (int i = 0; i < kLights; ++i) {
        lights.push_back({{"type", "point"}, {"intensity", 1 + i}});
        j["nodes"].push_back({{"translation", {i * 0.001, 0.5, -1}}, {"extensions", {{"KHR_lights_punctual", {{"light", kLights - 1 - i}}}}}});
        j["scenes"][0]["nodes"].push_back(j["nodes"].size() - 1);
    }
    j["extensions"]["KHR_lights_punctual"] = {{"lights", lights}};
    j["extensionsUsed"] = {"KHR_lights_punctual"};
    const auto dir = fresh_dir();
    write_text(dir / "many.gltf", j.dump());
    const Scene scene = load_scene(dir / "many.gltf");
    ASSERT_EQ(scene.lights.size(), std::size_t(kLights));
    for (int i = 0; i < kLights; ++i) {
        // Node order: node i holds light kLights - 1 - i.
        EXPECT_FLOAT_EQ(scene.lights[std::size_t(i)].position.x, float(i * 0.001)) << i;
        EXPECT_EQ(scene.lights[std::size_t(i)].intensity.r, float((kLights - i) / kLumensPerWatt)) << i;  // candela to W/sr
    }
}

TEST(GltfNodes, ALongArrayCheckedInParallelNamesItsFirstBadItem)
{
    std::ifstream in(kCaseDir / "valid_triangle.gltf");
    json j = json::parse(in);
    for (int i = 0; i < 9000; ++i) j["nodes"].push_back({{"translation", {i, 0, 0}}});
    j["nodes"][7000]["mesh"] = "zero";  // both wrong; the lower index is the one named
    j["nodes"][4100]["scale"] = {1, 1};
    const auto dir = fresh_dir();
    write_text(dir / "long.gltf", j.dump());
    for (int run = 0; run < 3; ++run) {
        try {
            load_scene(dir / "long.gltf");
            ADD_FAILURE() << "loaded";
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("long.gltf: nodes[4100].scale: must have 3 items (has 2)"), std::string::npos) << e.what();
        }
    }
}

TEST(GltfNodes, InvalidJsonNamesTheByte)
{
    const auto dir = fresh_dir();
    write_text(dir / "bad.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [1, 2,, 3]}");
    try {
        load_scene(dir / "bad.gltf");
        ADD_FAILURE() << "loaded";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.gltf: invalid JSON at byte 46"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace hbig::test
