// Bad decals (DESIGN.md §9): invalid ones are skipped with a warning naming
// the node and never reach a grid; a missing texture file is a scene error
// (exit 2 naming the file); a decal covering the whole scene works.
#include "decal_util.h"
#include "lookup/registry.h"

#include "scene/decal_gltf.h"
#include "decal/decal_set.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>

namespace hbig::test {
namespace {

/// read_decal over the HBIG_decal object written as JSON text (the node 0,
/// unnamed, at the identity).
std::optional<DecalDesc> read(const tinygltf::Model& model, const std::string& ext, std::string* why = nullptr)
{
    simdjson::dom::parser parser;
    const simdjson::dom::element e = parser.parse(ext).value();  // the parser owns the DOM while read_decal reads it
    std::string w;
    std::optional<DecalDesc> d = read_decal(model, e, 0, "", glm::dmat4(1.0), &w);
    if (why) *why = w;
    return d;
}

/// Why read_decal refuses ext ("" when it accepts it).
std::string read_why(const tinygltf::Model& model, const std::string& ext)
{
    std::string why;
    return read(model, ext, &why) ? "" : why;
}

/// Loads m with one good decal after the bad one: the bad one must be
/// skipped with a warning that names its node and says why.
void expect_skipped(const std::filesystem::path& file, const std::string& why)
{
    const Scene s = load_scene(file);
    ASSERT_EQ(s.decals.size(), 1u) << "only the good decal stays";
    EXPECT_EQ(s.decals[0].name, "good");
    bool named = false;
    for (const std::string& w : s.warnings) named |= w.find("'bad'") != std::string::npos && w.find(why) != std::string::npos;
    EXPECT_TRUE(named) << "no warning naming 'bad' with '" << why << "' in " << (s.warnings.empty() ? "(none)" : s.warnings[0]);
    DecalRenderRequest r;
    r.size = 8;
    r.decals = "hbig";
    const RenderImage img = render_decals(file, r);
    EXPECT_EQ(img.decals.size(), 64u);
}

std::filesystem::path bad_and_good(const std::filesystem::path& dir, const DecalNode& bad, const char* name = "s.glb")
{
    tinygltf::Model m = plane_model();
    DecalNode b = bad;
    b.name = "bad";
    add_decal_node(m, b);
    add_decal_node(m, {"good", plane_decal(0, 0, 1), glm::vec4(1.0f), -1, {}, {}, 0});
    write_gltf_model(m, dir / name);
    return dir / name;
}

TEST(BadDecal, SingularTransformIsSkipped)
{
    const auto dir = fresh_dir();
    expect_skipped(bad_and_good(dir, {"", plane_decal(0, 0, 2, 0.0f), glm::vec4(1), -1, {}, {}, 0}), "singular");
    // A TRS node with a zero scale, too.
    tinygltf::Model m = plane_model();
    add_decal_node(m, {"bad", glm::mat4(1.0f), glm::vec4(1), -1, {}, {}, 0});
    m.nodes.back().matrix.clear();
    m.nodes.back().scale = {1.0, 0.0, 1.0};
    add_decal_node(m, {"good", plane_decal(0, 0, 1), glm::vec4(1.0f), -1, {}, {}, 0});
    write_gltf_model(m, dir / "trs.glb");
    expect_skipped(dir / "trs.glb", "singular");
}

TEST(BadDecal, NonFiniteFactorIsSkipped)
{
    const auto dir = fresh_dir();
    // JSON has no NaN; 1e300 is a double but no float (Inf once read as a factor).
    bad_and_good(dir, {"", plane_decal(0, 0, 2), {0.123456f, 1, 1, 1}, -1, {}, {}, 0}, "s.gltf");
    std::string text = read_file(dir / "s.gltf");
    const std::size_t at = text.find("0.12345");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, text.find_first_of(",]", at) - at, "1e300");
    std::ofstream(dir / "inf.gltf") << text;
    expect_skipped(dir / "inf.gltf", "baseColorFactor is not finite");
    // A literal beyond double range is no valid JSON: the file is refused, naming it.
    text.replace(at, 5, "1e999");
    std::ofstream(dir / "overflow.gltf") << text;
    std::string err;
    EXPECT_EQ(run_hbig("render " + (dir / "overflow.gltf").string() + " -o " + (dir / "o.exr").string(), &err), 2);
    EXPECT_NE(err.find("overflow.gltf"), std::string::npos) << err;
    // Beyond float range through the reader itself, for every numeric field.
    tinygltf::Model model;
    for (const char* key : {"roughnessFactor", "metallicFactor", "order"}) {
        const std::string why = read_why(model, std::string("{\"") + key + "\": -1e300}");
        EXPECT_NE(why.find(std::string(key) + " is not finite"), std::string::npos) << why;
    }
}

TEST(BadDecal, MalformedFieldsAreSkipped)
{
    tinygltf::Model model;
    model.textures.emplace_back();
    model.textures[0].source = 0;
    const auto why = [&](const std::string& ext) { return read_why(model, ext); };
    EXPECT_NE(why(R"({"baseColorFactor": [1.0]})").find("4 numbers"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorFactor": [1, 1, 1, 1, 1]})").find("4 numbers"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorFactor": {"r": 1}})").find("4 numbers"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorFactor": [1, "1", 1, 1]})").find("baseColorFactor must be a number"), std::string::npos);
    EXPECT_NE(why(R"({"roughnessFactor": true})").find("roughnessFactor must be a number"), std::string::npos);
    EXPECT_NE(why(R"({"order": "first"})").find("order"), std::string::npos);
    EXPECT_NE(why(R"({"order": 1.5})").find("integer"), std::string::npos);
    EXPECT_NE(why(R"({"order": 3000000000})").find("integer"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorTexture": 3})").find("index"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorTexture": {"index": 0.0}})").find("integer index"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorTexture": {"index": 1}})").find("names no texture (1 defined)"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorTexture": {"index": -1}})").find("names no texture"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorTexture": {"index": 18446744073709551615}})").find("index 18446744073709551615 names no texture"), std::string::npos);
    EXPECT_NE(why(R"({"baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"rotation": "x"}}}})")
                  .find("KHR_texture_transform.rotation"),
              std::string::npos);
    EXPECT_NE(why("2.0").find("object"), std::string::npos);
    // As tinygltf reads a Value: null, [] and {} are absent (so are such
    // entries of the factor); the rest is a valid decal.
    for (const char* ok : {R"({})", R"({"order": null, "roughnessFactor": [], "baseColorTexture": {}})",
                           R"({"baseColorFactor": [0.5, null, 1, [], 1, 1], "order": -7})",
                           R"({"baseColorTexture": {"index": 0, "texCoord": 1}, "metallicFactor": 7})"})
        EXPECT_EQ(why(ok), "") << ok;
    const std::optional<DecalDesc> d =
        read(model, R"({"baseColorFactor": [0.5, null, 1, [], 1, 0.25], "order": -7, "metallicFactor": 7,
                        "baseColorTexture": {"index": 0, "texCoord": 1}})");
    ASSERT_TRUE(d);
    EXPECT_EQ(d->decal.base_color, glm::vec4(0.5f, 1.0f, 1.0f, 0.25f));
    EXPECT_EQ(d->decal.order, -7);
    EXPECT_EQ(d->decal.metallic, 1.0f);
    EXPECT_FALSE(d->decal.roughness);
    EXPECT_EQ(d->texture, 0);
    EXPECT_EQ(d->tex_coord, 1);
}

TEST(BadDecal, UnknownTextureIsSkipped)
{
    const auto dir = fresh_dir();
    expect_skipped(bad_and_good(dir, {"", plane_decal(0, 0, 2), glm::vec4(1), 7, {}, {}, 0}), "names no texture");
}

TEST(BadDecal, MissingTextureFileIsASceneError)
{
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model();
    const int tex = add_quadrant_texture(m);
    add_decal_node(m, {"d", plane_decal(0, 0, 2), glm::vec4(1), tex, {}, {}, 0});
    write_gltf_model(m, dir / "embedded.gltf");
    // The image as a file beside the scene, which is not there.
    std::ofstream(dir / "s.gltf") << std::regex_replace(read_file(dir / "embedded.gltf"), std::regex("data:image/png;base64,[^\"]*"),
                                                        "missing.png");
    try {
        load_scene(dir / "s.gltf");
        FAIL() << "a missing image file must not load";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos) << e.what();
    }
    std::string err;
    EXPECT_EQ(run_hbig("render " + (dir / "s.gltf").string() + " -o " + (dir / "o.exr").string() + " --res 8x8 --spp 1", &err), 2);
    EXPECT_NE(err.find("missing.png"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.exr"));
}

TEST(BadDecal, WholeSceneDecalCoversEverything)
{
    const auto dir = fresh_dir();
    for (float scale : {30.0f, 1e6f, 1e30f}) {
        tinygltf::Model m = plane_model();
        add_decal_node(m, {"everything", plane_decal(0, 0, scale, scale), {0, 1, 0, 1}, -1, {}, {}, 0});
        write_gltf_model(m, dir / "s.glb");
        const Scene s = load_scene(dir / "s.glb");
        ASSERT_EQ(s.decals.size(), 1u) << scale;
        for (const std::string& strategy : studied_strategies(EntryUse::Decals, /*exact_only=*/true)) {
            DecalRenderRequest r;
            r.size = 12;
            r.decals = strategy;
            const RenderImage img = render_decals(dir / "s.glb", r);
            for (std::size_t p = 0; p < img.decals.size(); ++p) {
                ASSERT_EQ(img.decals[p], 1.0f) << strategy << " scale " << scale << " pixel " << p;
                ASSERT_EQ(img.albedo[p * 3 + 1], 1.0f);
            }
        }
    }
}

TEST(BadDecal, TransformBeyondFloatRangeIsSkipped)
{
    Decal d;
    const glm::dmat4 huge(glm::dvec4(1e300, 0, 0, 0), glm::dvec4(0, 1e300, 0, 0), glm::dvec4(0, 0, 1e300, 0), glm::dvec4(0, 0, 0, 1));
    const std::optional<std::string> why = set_decal_transform(d, huge);
    ASSERT_TRUE(why);
    EXPECT_NE(why->find("float range"), std::string::npos) << *why;
    glm::dmat4 projective(1.0);
    projective[0][3] = 0.5;
    EXPECT_TRUE(set_decal_transform(d, projective));
}

}  // namespace
}  // namespace hbig::test
