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
    // NaN and Inf through the reader itself.
    tinygltf::Model model;
    model.nodes.emplace_back();
    for (double bad : {std::nan(""), double(INFINITY)}) {
        for (const char* key : {"roughnessFactor", "metallicFactor", "order"}) {
            tinygltf::Value::Object ext;
            ext[key] = tinygltf::Value(bad);
            std::string why;
            EXPECT_FALSE(read_decal(model, tinygltf::Value(ext), 0, "", glm::dmat4(1.0), &why)) << key;
            EXPECT_NE(why.find("not finite"), std::string::npos) << why;
        }
    }
}

TEST(BadDecal, MalformedFieldsAreSkipped)
{
    const auto dir = fresh_dir();
    tinygltf::Model model;
    model.nodes.emplace_back();
    const auto why = [&](tinygltf::Value::Object ext) {
        std::string w;
        EXPECT_FALSE(read_decal(model, tinygltf::Value(ext), 0, "", glm::dmat4(1.0), &w));
        return w;
    };
    EXPECT_NE(why({{"baseColorFactor", tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(1.0)})}}).find("4 numbers"),
              std::string::npos);
    EXPECT_NE(why({{"order", tinygltf::Value(std::string("first"))}}).find("order"), std::string::npos);
    EXPECT_NE(why({{"order", tinygltf::Value(1.5)}}).find("integer"), std::string::npos);
    EXPECT_NE(why({{"baseColorTexture", tinygltf::Value(3)}}).find("index"), std::string::npos);
    std::string w;
    EXPECT_FALSE(read_decal(model, tinygltf::Value(2.0), 0, "", glm::dmat4(1.0), &w));
    EXPECT_NE(w.find("object"), std::string::npos);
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
