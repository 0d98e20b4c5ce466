// glTF animation (scene/gltf_animation.h): each interpolation mode against
// its closed form (STEP, LINEAR, shortest-arc slerp across the quaternion
// sign flip, CUBICSPLINE's Hermite with tangents per second, clamping
// outside the keys), a file's animations posing its nodes, morph weights,
// lights and camera through GltfScene::scene_at, the pose baked into a plain
// glTF loading to the same Scene bit for bit, and bad animation data refused
// with exit status 2 naming the JSON path.
#include "tracer_util.h"

#include "output/exr_output.h"
#include "render/sequence.h"
#include "scene/gltf_animation.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "render/session.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <cstring>
#include <numbers>

namespace hbig::test {
namespace {

using json = nlohmann::json;

AnimationSampler sampler(Interpolation mode, std::vector<float> times, std::vector<float> values, int components)
{
    AnimationSampler s;
    s.interpolation = mode;
    s.times = std::move(times);
    s.values = std::move(values);
    s.components = components;
    return s;
}

std::vector<float> at(const AnimationSampler& s, double t, bool rotation = false)
{
    std::vector<float> v(std::size_t(s.components));
    s.sample(t, rotation, v.data());
    return v;
}

TEST(AnimationSampler, StepHoldsEachKeyUntilTheNextAndClampsOutside)
{
    const AnimationSampler s = sampler(Interpolation::Step, {1, 2, 4}, {10, 20, 40}, 1);
    EXPECT_EQ(at(s, 0.0)[0], 10.0f);  // before the first key: its value
    EXPECT_EQ(at(s, 1.0)[0], 10.0f);
    EXPECT_EQ(at(s, 1.999)[0], 10.0f);
    EXPECT_EQ(at(s, 2.0)[0], 20.0f);
    EXPECT_EQ(at(s, 3.9)[0], 20.0f);
    EXPECT_EQ(at(s, 4.0)[0], 40.0f);
    EXPECT_EQ(at(s, 100.0)[0], 40.0f);  // after the last: its value
}

TEST(AnimationSampler, LinearInterpolatesEachComponent)
{
    const AnimationSampler s = sampler(Interpolation::Linear, {0, 2, 3}, {0, 0, 0, 2, -4, 6, 2, -4, 7}, 3);
    const std::vector<float> v = at(s, 0.5);
    EXPECT_FLOAT_EQ(v[0], 0.5f);
    EXPECT_FLOAT_EQ(v[1], -1.0f);
    EXPECT_FLOAT_EQ(v[2], 1.5f);
    EXPECT_FLOAT_EQ(at(s, 2.25)[2], 6.25f);
    EXPECT_EQ(at(s, -1.0), (std::vector<float>{0, 0, 0}));
    EXPECT_EQ(at(s, 9.0), (std::vector<float>{2, -4, 7}));
}

/// (x, y, z, w) of a rotation by angle about unit axis.
std::vector<float> quat(glm::vec3 axis, float angle)
{
    const glm::quat q = glm::angleAxis(angle, axis);
    return {q.x, q.y, q.z, q.w};
}

TEST(AnimationSampler, RotationsSlerpAlongTheShortestArcAcrossTheSignFlip)
{
    constexpr float kPi = std::numbers::pi_v<float>;
    const std::vector<float> q0 = quat({0, 1, 0}, 0.0f), q1 = quat({0, 1, 0}, 0.5f * kPi);
    std::vector<float> values = q0;
    values.insert(values.end(), q1.begin(), q1.end());
    const AnimationSampler s = sampler(Interpolation::Linear, {0, 1}, values, 4);
    for (const double u : {0.25, 0.5, 0.8}) {
        const std::vector<float> q = at(s, u, true);
        const std::vector<float> expected = quat({0, 1, 0}, float(u) * 0.5f * kPi);  // constant angular speed
        for (int i = 0; i < 4; ++i) EXPECT_NEAR(q[std::size_t(i)], expected[std::size_t(i)], 1e-6f) << u << " " << i;
    }
    // The same end rotation written as -q1: the shortest arc is the same 90
    // degrees, not the 270-degree way round.
    std::vector<float> flipped = q0;
    for (float c : q1) flipped.push_back(-c);
    const AnimationSampler f = sampler(Interpolation::Linear, {0, 1}, flipped, 4);
    const std::vector<float> q = at(f, 0.5, true);
    const std::vector<float> expected = quat({0, 1, 0}, 0.25f * kPi);
    const float sign = q[3] < 0 ? -1.0f : 1.0f;  // q and -q are one rotation
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(sign * q[std::size_t(i)], expected[std::size_t(i)], 1e-6f) << i;
    // Nearly equal keys (the small-angle path) stay unit.
    const std::vector<float> a = quat({1, 0, 0}, 1e-5f);
    std::vector<float> close = q0;
    close.insert(close.end(), a.begin(), a.end());
    const std::vector<float> c = at(sampler(Interpolation::Linear, {0, 1}, close, 4), 0.5, true);
    EXPECT_NEAR(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3], 1.0f, 1e-6f);
}

TEST(AnimationSampler, CubicSplineIsHermiteWithTangentsPerSecond)
{
    // f(t) = t^3 - t keyed at t = 1 and t = 3: a cubic is reproduced exactly
    // by its values and derivatives (f' = 3t^2 - 1) at the keys, the
    // tangents scaled by the interval (2 s) as the specification says.
    const auto f = [](double t) { return t * t * t - t; };
    const auto d = [](double t) { return 3 * t * t - 1; };
    // Per key: in-tangent, value, out-tangent.
    const AnimationSampler s =
        sampler(Interpolation::CubicSpline, {1, 3}, {float(d(1)), float(f(1)), float(d(1)), float(d(3)), float(f(3)), float(d(3))}, 1);
    for (const double t : {1.0, 1.5, 2.0, 2.7, 3.0}) EXPECT_NEAR(at(s, t)[0], f(t), 1e-5 * std::max(1.0, std::fabs(f(t)))) << t;
    EXPECT_EQ(at(s, 0.0)[0], float(f(1)));  // clamped to the value, not the tangent
    EXPECT_EQ(at(s, 5.0)[0], float(f(3)));
    // Rotations out of a cubic spline are renormalized.
    const std::vector<float> q0 = quat({0, 0, 1}, 0.0f), q1 = quat({0, 0, 1}, 1.0f);
    std::vector<float> v;
    for (const auto* q : {&q0, &q1}) {
        v.insert(v.end(), {0.3f, 0.3f, 0.3f, 0.3f});  // in-tangent
        v.insert(v.end(), q->begin(), q->end());
        v.insert(v.end(), {0.3f, 0.3f, 0.3f, 0.3f});  // out-tangent
    }
    const std::vector<float> r = at(sampler(Interpolation::CubicSpline, {0, 1}, v, 4), 0.4, true);
    EXPECT_NEAR(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3], 1.0f, 1e-6f);
}

// --- animated files -------------------------------------------------------

/// Little-endian floats appended to bin as one accessor (and its view);
/// returns the accessor's index.
int add_floats(json& j, std::vector<unsigned char>& bin, const std::vector<float>& v, const char* type)
{
    const std::size_t offset = bin.size();
    bin.resize(offset + v.size() * 4);
    std::memcpy(bin.data() + offset, v.data(), v.size() * 4);
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", v.size() * 4}});
    const int components = std::string(type) == "SCALAR" ? 1 : std::string(type) == "VEC3" ? 3 : 4;
    json acc = {{"bufferView", j["bufferViews"].size() - 1}, {"componentType", 5126}, {"count", v.size() / std::size_t(components)}, {"type", type}};
    if (std::string(type) == "SCALAR") {
        acc["min"] = {*std::min_element(v.begin(), v.end())};
        acc["max"] = {*std::max_element(v.begin(), v.end())};
    }
    if (std::string(type) == "VEC3" && j["accessors"].empty()) {  // POSITION needs its bounds
        acc["min"] = {0, 0, 0};
        acc["max"] = {1, 1, 0};
    }
    j["accessors"].push_back(acc);
    return int(j["accessors"].size() - 1);
}

/// A triangle (node 0, a mesh with one morph target lifting its first
/// vertex), a camera (node 1), a spot light (node 2), and the animation
/// "walk": node 0 translated LINEAR from (0,0,0) to (2,0,0) over 0..2 s and
/// its weight CUBICSPLINE; node 2 rotated STEP; the light's intensity and
/// the camera's yfov through KHR_animation_pointer. Written to dir/anim.gltf.
struct AnimatedFile {
    json j;
    std::vector<unsigned char> bin;
};

AnimatedFile animated_file()
{
    AnimatedFile f;
    json& j = f.j;
    j = json::parse(R"({
      "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
      "extensionsUsed": ["KHR_lights_punctual", "KHR_animation_pointer"],
      "nodes": [{"mesh": 0, "name": "tri"}, {"camera": 0, "translation": [0.3, 0.3, 4]},
                {"name": "lamp", "translation": [0, 0, 2], "extensions": {"KHR_lights_punctual": {"light": 0}}}],
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
      "extensions": {"KHR_lights_punctual": {"lights": [{"type": "spot", "intensity": 683, "spot": {"outerConeAngle": 0.7}}]}},
      "buffers": [{}], "bufferViews": [], "accessors": [], "animations": []
    })");
    const int pos = add_floats(j, f.bin, {0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3");
    const int lift = add_floats(j, f.bin, {0, 0, 1, 0, 0, 0, 0, 0, 0}, "VEC3");
    j["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}, {"targets", {{{"POSITION", lift}}}}}}}, {"weights", {0.0}}}};
    const int t2 = add_floats(j, f.bin, {0, 2}, "SCALAR");
    const int move = add_floats(j, f.bin, {0, 0, 0, 2, 0, 0}, "VEC3");
    const int wcubic = add_floats(j, f.bin, {0, 0, 0, 0, 1, 0}, "SCALAR");  // in, value, out per key
    const int t3 = add_floats(j, f.bin, {0, 1, 2}, "SCALAR");
    const glm::quat a = glm::angleAxis(0.3f, glm::vec3(1, 0, 0)), b = glm::angleAxis(-0.4f, glm::vec3(0, 1, 0));
    const int turn = add_floats(j, f.bin, {0, 0, 0, 1, a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w}, "VEC4");
    const int power = add_floats(j, f.bin, {683, 2 * 683, 683}, "SCALAR");
    const int fov = add_floats(j, f.bin, {0.8f, 0.6f}, "SCALAR");
    const auto pointer = [](const char* p) {
        return json{{"path", "pointer"}, {"extensions", {{"KHR_animation_pointer", {{"pointer", p}}}}}};
    };
    j["animations"].push_back({{"name", "walk"},
                               {"samplers",
                                {{{"input", t2}, {"output", move}},
                                 {{"input", t2}, {"output", wcubic}, {"interpolation", "CUBICSPLINE"}},
                                 {{"input", t3}, {"output", turn}, {"interpolation", "STEP"}},
                                 {{"input", t3}, {"output", power}},
                                 {{"input", t2}, {"output", fov}}}},
                               {"channels",
                                {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}},
                                 {{"sampler", 1}, {"target", {{"node", 0}, {"path", "weights"}}}},
                                 {{"sampler", 2}, {"target", {{"node", 2}, {"path", "rotation"}}}},
                                 {{"sampler", 3}, {"target", pointer("/extensions/KHR_lights_punctual/lights/0/intensity")}},
                                 {{"sampler", 4}, {"target", pointer("/cameras/0/perspective/yfov")}}}}});
    return f;
}

std::filesystem::path write(const std::filesystem::path& dir, AnimatedFile f, const char* name = "anim.gltf")
{
    f.j["buffers"][0] = {{"byteLength", f.bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(f.bin)}};
    write_text(dir / name, f.j.dump());
    return dir / name;
}

TEST(AnimatedFile, ScenesAtTimesFollowEveryChannel)
{
    const auto dir = fresh_dir();
    const GltfScene file(write(dir, animated_file()));
    ASSERT_EQ(file.animations().animations().size(), 1u);
    EXPECT_EQ(file.animations().find("walk"), 0u);
    EXPECT_EQ(file.animations().find("0"), 0u);
    EXPECT_THROW(file.animations().find("run"), Error);
    EXPECT_EQ(file.animations().range({}), (std::pair<double, double>{0.0, 2.0}));
    // The rest pose: what load_scene gives, the animation not played.
    const Scene rest = file.scene();
    EXPECT_EQ(rest.meshes[0].positions[1], glm::vec3(1, 0, 0));
    EXPECT_EQ(rest.lights[0].intensity, glm::vec3(1.0f));
    const Scene s = file.scene_at(0.5);
    // Translation 0.25 x (2, 0, 0); weight h01(0.25) = -2u^3 + 3u^2 lifts vertex 0.
    const float w = float(-2 * 0.015625 + 3 * 0.0625);
    EXPECT_FLOAT_EQ(s.meshes[0].positions[1].x, 1.5f);
    EXPECT_FLOAT_EQ(s.meshes[0].positions[0].x, 0.5f);
    EXPECT_NEAR(s.meshes[0].positions[0].z, w, 1e-6f);
    // STEP: the second key's rotation holds from t = 1; before, the first's.
    EXPECT_NEAR(s.lights[0].direction.z, -1.0f, 1e-6f);
    const Scene later = file.scene_at(1.5);
    const glm::vec3 down = glm::angleAxis(0.3f, glm::vec3(1, 0, 0)) * glm::vec3(0, 0, -1);
    EXPECT_NEAR(later.lights[0].direction.y, down.y, 1e-6f);
    // Pointer channels: intensity 1.5 x 683 cd at t = 0.5 (LINEAR), yfov.
    EXPECT_FLOAT_EQ(s.lights[0].intensity.r, 1.5f);
    EXPECT_FLOAT_EQ(s.cameras[0].yfov, 0.75f);
    EXPECT_FLOAT_EQ(file.scene_at(7.0).cameras[0].yfov, 0.6f);  // clamped to the last key
}

/// a and b hold the same floats, bit for bit (signed zeros too).
bool same_bits(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b)
{
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::vec3)) == 0);
}

/// f posed at time t and baked: the pose's TRS, weights and pointer values
/// written as numbers, the animations removed.
AnimatedFile baked(const AnimatedFile& f, const GltfScene& file, double t)
{
    const ScenePose pose = file.animations().pose(t, {});
    AnimatedFile out = f;
    out.j.erase("animations");
    for (const ScenePose::Node& n : pose.nodes) {
        json& node = out.j["nodes"][n.index];
        if (n.transform) {
            node["translation"] = {n.trs.translation.x, n.trs.translation.y, n.trs.translation.z};
            node["rotation"] = {n.trs.rotation.x, n.trs.rotation.y, n.trs.rotation.z, n.trs.rotation.w};
            node["scale"] = {n.trs.scale.x, n.trs.scale.y, n.trs.scale.z};
        }
        if (n.weights) node["weights"] = n.weight_values;
    }
    for (const ScenePose::Light& l : pose.lights)
        if (l.intensity) out.j["extensions"]["KHR_lights_punctual"]["lights"][l.index]["intensity"] = *l.intensity;
    for (const auto& [camera, yfov] : pose.camera_yfov) out.j["cameras"][camera]["perspective"]["yfov"] = yfov;
    return out;
}

TEST(AnimatedFile, APoseBakedIntoAPlainGltfLoadsToTheSameSceneBitForBit)
{
    const auto dir = fresh_dir();
    const AnimatedFile f = animated_file();
    const GltfScene file(write(dir, f));
    for (const double t : {0.0, 0.37, 1.0, 1.91, 2.5}) {
        const Scene posed = file.scene_at(t);
        const Scene s = load_scene(write(dir, baked(f, file, t), "baked.gltf"));
        ASSERT_EQ(s.meshes.size(), posed.meshes.size());
        for (std::size_t m = 0; m < s.meshes.size(); ++m) {
            EXPECT_TRUE(same_bits(s.meshes[m].positions, posed.meshes[m].positions)) << t;
            EXPECT_TRUE(same_bits(s.meshes[m].normals, posed.meshes[m].normals)) << t;
        }
        ASSERT_EQ(s.lights.size(), 1u);
        EXPECT_EQ(s.lights[0].position, posed.lights[0].position) << t;
        EXPECT_EQ(s.lights[0].direction, posed.lights[0].direction) << t;
        EXPECT_EQ(s.lights[0].intensity, posed.lights[0].intensity) << t;
        EXPECT_EQ(s.cameras[0].yfov, posed.cameras[0].yfov) << t;
        EXPECT_EQ(s.cameras[0].camera_to_world, posed.cameras[0].camera_to_world) << t;
    }
}

/// file with one change to its JSON, written; `hbig render` must exit 2 with every word of expect.
void expect_refused(const std::filesystem::path& dir, AnimatedFile f, const std::vector<std::string>& expect)
{
    const auto file = write(dir, std::move(f), "bad.gltf");
    std::string err;
    EXPECT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "bad.exr").string() + " --res 8x8 --spp 1 --quiet", &err), 2) << err;
    for (const std::string& e : expect) EXPECT_NE(err.find(e), std::string::npos) << "missing '" << e << "' in: " << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.exr"));
}

TEST(AnimatedFile, BadAnimationDataIsRefusedNamingItsJsonPath)
{
    const auto dir = fresh_dir();
    {
        AnimatedFile f = animated_file();  // times not increasing: overwrite t3's last key
        const int t3 = f.j["animations"][0]["samplers"][2]["input"];
        const std::size_t offset = f.j["bufferViews"][f.j["accessors"][t3]["bufferView"].get<int>()]["byteOffset"];
        const float one = 1.0f;
        std::memcpy(f.bin.data() + offset + 8, &one, 4);
        f.j["accessors"][t3]["max"] = {1.0};
        expect_refused(dir, f, {"bad.gltf", "animations[0].samplers[2].input", "increase strictly"});
    }
    {
        AnimatedFile f = animated_file();  // a NaN value
        const int out = f.j["animations"][0]["samplers"][0]["output"];
        const std::size_t offset = f.j["bufferViews"][f.j["accessors"][out]["bufferView"].get<int>()]["byteOffset"];
        const float nan = std::nanf("");
        std::memcpy(f.bin.data() + offset + 4, &nan, 4);
        expect_refused(dir, f, {"animations[0].samplers[0].output", "not finite"});
    }
    {
        AnimatedFile f = animated_file();  // output count that does not match: CUBICSPLINE read as LINEAR
        f.j["animations"][0]["samplers"][1].erase("interpolation");
        expect_refused(dir, f, {"animations[0].samplers[1].output", "6 elements for 2 keys (expected 2)"});
    }
    {
        AnimatedFile f = animated_file();  // a target node that does not exist
        f.j["animations"][0]["channels"][0]["target"]["node"] = 9;
        expect_refused(dir, f, {"animations[0].channels[0].target.node", "out of range"});
    }
    {
        AnimatedFile f = animated_file();  // a pointer to a light that does not exist
        f.j["animations"][0]["channels"][3]["target"]["extensions"]["KHR_animation_pointer"]["pointer"] =
            "/extensions/KHR_lights_punctual/lights/4/intensity";
        expect_refused(dir, f, {"animations[0].channels[3].target.extensions.KHR_animation_pointer.pointer", "no light 4"});
    }
    {
        AnimatedFile f = animated_file();  // an animated node with a matrix
        f.j["nodes"][2].erase("translation");
        f.j["nodes"][2]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 2, 1};
        expect_refused(dir, f, {"animations[0].channels[2].target", "has a matrix"});
    }
    {
        AnimatedFile f = animated_file();  // two channels on one target
        f.j["animations"][0]["channels"][1]["target"]["path"] = "translation";
        expect_refused(dir, f, {"animations[0].channels[1].target", "second channel"});
    }
    {
        AnimatedFile f = animated_file();
        f.j["animations"][0]["samplers"][0]["interpolation"] = "BEZIER";
        expect_refused(dir, f, {"animations[0].samplers[0].interpolation", "LINEAR, STEP or CUBICSPLINE"});
    }
    {
        AnimatedFile f = animated_file();  // weights of a node without morph targets
        f.j["animations"][0]["channels"][1]["target"]["node"] = 2;
        expect_refused(dir, f, {"animations[0].channels[1].target", "no morph targets"});
    }
}

TEST(AnimatedFile, APointerAtAnUnreadPropertyIsIgnoredWithOneWarning)
{
    const auto dir = fresh_dir();
    AnimatedFile f = animated_file();
    f.j["animations"][0]["channels"][3]["target"]["extensions"]["KHR_animation_pointer"]["pointer"] = "/materials/0/alphaCutoff";
    const GltfScene file(write(dir, f));
    EXPECT_EQ(file.animations().animations()[0].channels.size(), 4u);
    const Scene s = file.scene();
    std::size_t warned = 0;
    for (const std::string& w : s.warnings) warned += w.find("/materials/0/alphaCutoff") != std::string::npos;
    EXPECT_EQ(warned, 1u);
}

TEST(AnimatedFile, RoundTripsThroughTheModelWithItsPointerChannels)
{
    // hbig scene scatter reads and writes whole models: the animations,
    // pointer channels (no target.node) included, come back as they were.
    const auto dir = fresh_dir();
    const auto file = write(dir, animated_file());
    write_gltf_model(load_gltf_model(file), dir / "again.gltf");
    const GltfScene again(dir / "again.gltf");
    const GltfScene first(file);
    for (const double t : {0.3, 1.4}) {
        const Scene a = again.scene_at(t), b = first.scene_at(t);
        EXPECT_EQ(a.meshes[0].positions, b.meshes[0].positions);
        EXPECT_EQ(a.lights[0].intensity, b.lights[0].intensity);
        EXPECT_EQ(a.cameras[0].yfov, b.cameras[0].yfov);
    }
}

// --- sequences --------------------------------------------------------------

TEST(Sequence, FrameListsAndNamesAreWhatRenderManagersWrite)
{
    EXPECT_EQ(parse_frames("12"), (std::vector<int>{12}));
    EXPECT_EQ(parse_frames("1-4"), (std::vector<int>{1, 2, 3, 4}));
    EXPECT_EQ(parse_frames("1-9x4"), (std::vector<int>{1, 5, 9}));
    EXPECT_EQ(parse_frames("3,0-2,10-12x2"), (std::vector<int>{3, 0, 1, 2, 10, 12}));
    for (const char* bad : {"", "a", "5-2", "1-4x0", "1,,2", "-3", "1-", "2,2", "1-3,3", "1-4x", "1.5", "99999999999"})
        EXPECT_THROW(parse_frames(bad), Error) << bad;
    EXPECT_EQ(frame_path("shot.####.exr", 12), "shot.0012.exr");
    EXPECT_EQ(frame_path("shot.##.exr", 12345), "shot.12345.exr");  // padded at least to the run
    EXPECT_EQ(frame_path("still.exr", 3), "still.exr");
    EXPECT_EQ(frame_path("#.exr", 0), "0.exr");
    EXPECT_THROW(frame_path("a##b#.exr", 1), Error);
    EXPECT_NE(frame_seed(0, 1), frame_seed(0, 2));
    EXPECT_NE(frame_seed(0, 1), frame_seed(1, 1));
    EXPECT_EQ(frame_seed(7, 24), frame_seed(7, 24));
}

/// The RGBA of an EXR.
std::vector<float> rgba(const std::filesystem::path& file)
{
    const ExrImage img = read_exr(file.string());
    std::vector<float> out;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (const char* c : {"R", "G", "B", "A"}) out.push_back(img.at(x, y, c));
    return out;
}

TEST(Sequence, FrameKEqualsTheStaticRenderOfItsPoseBakedIntoAPlainGltf)
{
    const auto dir = fresh_dir();
    const AnimatedFile f = animated_file();
    const auto file = write(dir, f);
    const std::string common = " --res 48x36 --spp 4 --max-depth 1 --quiet --build cpu --threads 2";
    std::string err;
    ASSERT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "shot.###.exr").string() +
                           " --frames 0-30x10 --fps 16 --frame-seeds same --seed 7 --stats " + (dir / "s.json").string() + common,
                       &err),
              0)
        << err;
    EXPECT_EQ(file_count(dir), 1u + 4u + 1u);  // the scene, four frames, the stats: no temporary file left
    const GltfScene scene(file);
    for (const int k : {0, 10, 20, 30}) {
        const auto still = write(dir, baked(f, scene, k / 16.0), "baked.gltf");
        ASSERT_EQ(run_hbig("render " + still.string() + " -o " + (dir / "still.exr").string() + " --seed 7" + common, &err), 0) << err;
        char name[32];
        std::snprintf(name, sizeof name, "shot.%03d.exr", k);
        EXPECT_EQ(rgba(dir / name), rgba(dir / "still.exr")) << "frame " << k;
        const ExrImage img = read_exr((dir / name).string());
        int frame = -1;
        float time = -1;
        for (const auto& [key, v] : img.attributes.ints)
            if (key == "hbig:frame") frame = v;
        for (const auto& [key, v] : img.attributes.floats)
            if (key == "hbig:time") time = v;
        EXPECT_EQ(frame, k);
        EXPECT_FLOAT_EQ(time, float(k / 16.0));
    }
    // The frames differ (the triangle moves) and the stats hold each and the total.
    EXPECT_NE(rgba(dir / "shot.000.exr"), rgba(dir / "shot.030.exr"));
    std::ifstream in(dir / "s.json");
    const json stats = json::parse(in);
    ASSERT_EQ(stats["frames"].size(), 4u);
    EXPECT_EQ(stats["frames"][2]["frame"], 20);
    EXPECT_GT(stats["frames"][1]["time_ms"]["pose"].get<double>(), 0.0);
    EXPECT_EQ(stats["total"]["rendered"], 4);
    EXPECT_GT(stats["total"]["time_ms"]["load"].get<double>(), 0.0);
}

TEST(Sequence, AFrameAloneEqualsItselfInItsSequenceAndSeedsDifferPerFrame)
{
    const auto dir = fresh_dir();
    const auto file = write(dir, animated_file());
    const std::string common = " --res 32x24 --spp 2 --quiet --build cpu --threads 2 --fps 24";
    std::string err;
    ASSERT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "s.#.exr").string() + " --frames 3-5" + common, &err), 0) << err;
    ASSERT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "alone.exr").string() + " --frames 4" + common, &err), 0) << err;
    EXPECT_EQ(rgba(dir / "alone.exr"), rgba(dir / "s.4.exr"));
    // Decorrelated: frame 4 with frame 3's seed is another image of the same pose.
    const auto seed_of = [](const std::filesystem::path& p) {
        for (const auto& [k, v] : read_exr(p.string()).attributes.strings)
            if (k == "hbig:seed") return v;
        return std::string();
    };
    EXPECT_EQ(seed_of(dir / "s.4.exr"), std::to_string(frame_seed(0, 4)));
    EXPECT_NE(seed_of(dir / "s.3.exr"), seed_of(dir / "s.4.exr"));
}

TEST(Sequence, SkipExistingKeepsCompleteFramesAndRendersTheRest)
{
    const auto dir = fresh_dir();
    const auto file = write(dir, animated_file());
    const std::string cmd = "render " + file.string() + " -o " + (dir / "s.##.exr").string() +
                            " --frames 1-3 --res 16x16 --spp 1 --build cpu --threads 2 --skip-existing";
    std::string err;
    ASSERT_EQ(run_hbig(cmd, &err), 0) << err;
    const auto before = std::filesystem::last_write_time(dir / "s.02.exr");
    std::filesystem::remove(dir / "s.01.exr");
    write_text(dir / "s.03.exr", "not an exr: a killed task's leftover");
    ASSERT_EQ(run_hbig(cmd, &err), 0) << err;
    EXPECT_NE(err.find("s.02.exr is complete, skipped"), std::string::npos) << err;
    EXPECT_EQ(std::filesystem::last_write_time(dir / "s.02.exr"), before);
    EXPECT_NE(err.find("frame 3 (3 of 3)"), std::string::npos) << err;  // progress names the frame
    EXPECT_NO_THROW(read_exr((dir / "s.01.exr").string()));
    EXPECT_NO_THROW(read_exr((dir / "s.03.exr").string()));
}

TEST(Sequence, BadSequencesAreRefusedBeforeAnythingRenders)
{
    const auto dir = fresh_dir();
    const auto file = write(dir, animated_file());
    const auto refused = [&](const std::string& args, const std::string& expect) {
        std::string err;
        EXPECT_EQ(run_hbig("render " + file.string() + " " + args + " --res 8x8 --spp 1 --quiet", &err), 2) << args << ": " << err;
        EXPECT_NE(err.find(expect), std::string::npos) << args << ": " << err;
    };
    refused("-o " + (dir / "a.##.exr").string() + " --frames 5-2", "runs backwards");
    refused("-o " + (dir / "a.exr").string() + " --frames 1-3", "need a run of #");
    refused("-o " + (dir / "a##b#.exr").string() + " --frames 1-3", "not two");
    refused("-o " + (dir / "a.#.exr").string() + " --frames 1 --animation run", "no such animation (animations: walk)");
    refused("-o " + (dir / "a.exr").string() + " --animation walk", "needs --frames");
    EXPECT_EQ(file_count(dir), 1u);  // nothing written but the scene
}

TEST(ShotScene, AnimateDriftsTheLightsOnClosedPathsSweepsTheSpotsAndMovesTheCamera)
{
    const auto dir = fresh_dir();
    const auto lit = many_lights_scene(dir);  // the Cornell box with 2,048 scattered lights and its own
    tinygltf::Model model = load_gltf_model(lit);
    const Scene rest = load_scene(lit);
    ShotOptions o;
    o.seconds = 4.0f;
    o.spots = 3;
    o.dolly = 0.3f;
    o.drift = 0.05f;
    EXPECT_EQ(animate_scene(model, rest, o), 2049u + 3u);
    write_gltf_model(model, dir / "shot.glb");
    const GltfScene shot(dir / "shot.glb");
    ASSERT_EQ(shot.animations().animations().size(), 1u);
    EXPECT_EQ(shot.animations().animations()[0].name, "shot");
    EXPECT_EQ(shot.animations().range({}), (std::pair<double, double>{0.0, 4.0}));
    const Scene start = shot.scene_at(0.0), quarter = shot.scene_at(1.0), end = shot.scene_at(4.0);
    ASSERT_EQ(start.lights.size(), rest.lights.size() + 3);
    std::size_t moved = 0;
    for (std::size_t i = 0; i < rest.lights.size(); ++i) {
        EXPECT_LT(glm::length(start.lights[i].position - rest.lights[i].position), 1e-5f) << i;  // frame 0 is the scene as it was
        EXPECT_LT(glm::length(end.lights[i].position - rest.lights[i].position), 1e-4f) << i;    // the paths close
        EXPECT_LT(glm::length(quarter.lights[i].position - rest.lights[i].position), 3.0f * o.drift) << i;
        moved += glm::length(quarter.lights[i].position - rest.lights[i].position) > 1e-4f;
    }
    EXPECT_GT(moved, rest.lights.size() * 9 / 10);
    for (std::size_t i = rest.lights.size(); i < start.lights.size(); ++i) {  // the spots sweep from straight down
        EXPECT_EQ(start.lights[i].type, LightType::Spot);
        EXPECT_NEAR(start.lights[i].direction.y, -1.0f, 1e-5f);
        EXPECT_GT(std::acos(std::min(1.0f, -quarter.lights[i].direction.y)), 1e-3f) << i;
        EXPECT_LT(std::acos(std::min(1.0f, -quarter.lights[i].direction.y)), 2.0f * o.sweep + 1e-3f) << i;
    }
    const glm::vec3 c0(start.cameras[0].camera_to_world[3]), c1(end.cameras[0].camera_to_world[3]);
    EXPECT_NEAR(glm::length(c1 - c0), o.dolly, 1e-4f);
    EXPECT_NEAR(c1.y, c0.y, 1e-5f);  // along the view, horizontally
}

/// model (the file shot was read from) posed at time t, its animated nodes'
/// TRS written as numbers and the animations removed.
tinygltf::Model baked_model(const tinygltf::Model& model, const GltfScene& shot, double t)
{
    const ScenePose pose = shot.animations().pose(t, {});
    tinygltf::Model still = model;
    still.animations.clear();
    for (const ScenePose::Node& n : pose.nodes) {
        tinygltf::Node& node = still.nodes[n.index];
        node.translation = {n.trs.translation.x, n.trs.translation.y, n.trs.translation.z};
        node.rotation = {n.trs.rotation.x, n.trs.rotation.y, n.trs.rotation.z, n.trs.rotation.w};
        node.scale = {n.trs.scale.x, n.trs.scale.y, n.trs.scale.z};
    }
    return still;
}

TEST(ShotScene, AFrameOfTheShotEqualsTheStillRenderOfItsBakedPose)
{
    // Lights, spots and the camera move, the geometry does not: the Embree
    // scene is made once and never rebuilt, and frame k is still the image
    // of the pose written into a plain glTF.
    const auto dir = fresh_dir();
    const auto lit = many_lights_scene(dir);
    tinygltf::Model model = load_gltf_model(lit);
    ShotOptions o;
    o.seconds = 2.0f;
    o.spots = 2;
    o.dolly = 0.2f;
    o.drift = 0.05f;
    animate_scene(model, load_scene(lit), o);
    write_gltf_model(model, dir / "shot.glb");
    const std::string common = " --res 32x32 --spp 2 --max-depth 1 --quiet --build cpu --threads 2 --frame-seeds same --seed 3";
    std::string err;
    ASSERT_EQ(run_hbig("render " + (dir / "shot.glb").string() + " -o " + (dir / "f.##.exr").string() + " --frames 0,12,30 --fps 24 --stats " +
                           (dir / "s.json").string() + common,
                       &err),
              0)
        << err;
    std::ifstream in(dir / "s.json");
    const json stats = json::parse(in);
    EXPECT_EQ(stats["frames"][1]["meshes_moved"], 0);
    EXPECT_EQ(stats["frames"][1]["bvh_rebuilt"], false);
    const GltfScene shot(dir / "shot.glb");
    for (const int k : {12, 30}) {
        write_gltf_model(baked_model(model, shot, k / 24.0), dir / "still.glb");
        ASSERT_EQ(run_hbig("render " + (dir / "still.glb").string() + " -o " + (dir / "still.exr").string() + common, &err), 0) << err;
        char name[16];
        std::snprintf(name, sizeof name, "f.%02d.exr", k);
        EXPECT_EQ(rgba(dir / name), rgba(dir / "still.exr")) << "frame " << k;
    }
    EXPECT_NE(rgba(dir / "f.00.exr"), rgba(dir / "f.30.exr"));
}

TEST(PreparedSceneUpdate, MovedMeshesAreRewrittenInPlaceAndRenderAsAFreshBuild)
{
    const auto dir = fresh_dir();
    write_gltf_model(make_cornell(), dir / "cornell.glb");
    const Scene a = load_scene(dir / "cornell.glb");
    Scene b = a;
    ASSERT_GT(b.meshes.size(), 3u);
    for (glm::vec3& p : b.meshes[2].positions) p += glm::vec3(0.05f, 0.02f, -0.03f);  // one mesh moves
    b.lights[0].position.x += 0.1f;
    auto updated = std::make_shared<PreparedScene>(a, 2);
    const PreparedScene::Update u = updated->update(b);
    EXPECT_EQ(u.meshes_moved, 1u);
    EXPECT_FALSE(u.rebuilt);
    EXPECT_EQ(updated->update(b).meshes_moved, 0u);  // the same pose again: nothing to do
    Scene c = b;
    c.meshes.pop_back();  // another topology: built anew
    auto other = std::make_shared<PreparedScene>(a, 2);
    EXPECT_TRUE(other->update(c).rebuilt);
    RenderRequest r;
    r.frame.width = r.frame.height = 24;
    r.frame.spp = 2;
    RenderJob job = render_job(dir / "cornell.glb", r);
    job.scene = updated;
    const RenderImage from_update = render(job).image;
    job.scene = std::make_shared<const PreparedScene>(b, 2);
    expect_same_image(from_update, render(job).image, "updated against fresh");
    job.scene = other;
    expect_same_image(render(job).image, [&] {
        job.scene = std::make_shared<const PreparedScene>(c, 2);
        return render(job).image;
    }(), "rebuilt against fresh");
}

TEST(AnimatedFile, AnAnimatedJointMovesItsSkinAndCountsAsMovingGeometry)
{
    // A triangle skinned entirely to joint node 1, whose translation is
    // animated from (0, 0, 0) to (0, 2, 0) over 1 s: the vertices follow.
    const auto dir = fresh_dir();
    AnimatedFile f;
    json& j = f.j;
    j = json::parse(R"({
      "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
      "nodes": [{"mesh": 0, "skin": 0}, {"name": "bone"}, {"camera": 0, "translation": [0.3, 0.3, 4]}],
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
      "skins": [{"joints": [1]}],
      "buffers": [{}], "bufferViews": [], "accessors": [], "animations": []
    })");
    const int pos = add_floats(j, f.bin, {0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3");
    const int weights = add_floats(j, f.bin, {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}, "VEC4");
    // JOINTS_0: unsigned bytes, joint 0 for every vertex (12 zero bytes).
    const std::size_t offset = f.bin.size();
    f.bin.resize(offset + 12, 0);
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", 12}});
    j["accessors"].push_back({{"bufferView", j["bufferViews"].size() - 1}, {"componentType", 5121}, {"count", 3}, {"type", "VEC4"}});
    const int joints = int(j["accessors"].size() - 1);
    j["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}, {"JOINTS_0", joints}, {"WEIGHTS_0", weights}}}}}}}};
    const int times = add_floats(j, f.bin, {0, 1}, "SCALAR");
    const int lift = add_floats(j, f.bin, {0, 0, 0, 0, 2, 0}, "VEC3");
    j["animations"].push_back({{"samplers", {{{"input", times}, {"output", lift}}}},
                               {"channels", {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}}}}});
    const GltfScene file(write(dir, f));
    EXPECT_TRUE(file.moves_geometry());  // the joint has no mesh, but a skin's vertices follow it
    const Scene s = file.scene_at(0.25);
    ASSERT_EQ(s.meshes.size(), 1u);
    EXPECT_FLOAT_EQ(s.meshes[0].positions[0].y, 0.5f);
    EXPECT_FLOAT_EQ(s.meshes[0].positions[2].y, 1.5f);
    EXPECT_FLOAT_EQ(s.meshes[0].positions[1].x, 1.0f);
    // A light-only animation moves no geometry.
    AnimatedFile lights = animated_file();
    json& channels = lights.j["animations"][0]["channels"];
    for (std::size_t c = channels.size(); c-- > 0;)
        if (channels[c]["target"].contains("node") && channels[c]["target"]["node"] == 0) channels.erase(c);
    EXPECT_FALSE(GltfScene(write(dir, lights, "lights.gltf")).moves_geometry());
    EXPECT_TRUE(GltfScene(write(dir, animated_file(), "all.gltf")).moves_geometry());
}

TEST(ShotScene, DecalsSlideInTheirPlanesOnClosedPaths)
{
    const auto dir = fresh_dir();
    write_gltf_model(make_cornell(), dir / "cornell.glb");
    tinygltf::Model model = load_gltf_model(dir / "cornell.glb");
    scatter_decals(model, load_scene(dir / "cornell.glb"), 12, 5);
    write_gltf_model(model, dir / "decals.glb");
    const Scene rest = load_scene(dir / "decals.glb");
    ASSERT_EQ(rest.decals.size(), 12u);
    ShotOptions o;
    o.seconds = 2.0f;
    o.spots = 0;
    o.decal_drift = 0.02f;
    EXPECT_EQ(animate_scene(model, rest, o), 1u + 12u);  // the box's light and the decals
    write_gltf_model(model, dir / "shot.glb");
    const GltfScene shot(dir / "shot.glb");
    EXPECT_FALSE(shot.moves_geometry());  // decals are no mesh: the Embree scene stays
    const Scene start = shot.scene_at(0.0), quarter = shot.scene_at(0.5), end = shot.scene_at(2.0);
    ASSERT_EQ(start.decals.size(), 12u);
    for (std::size_t i = 0; i < 12; ++i) {
        const glm::vec3 c0 = glm::vec3(glm::inverse(rest.decals[i].world_to_local)[3]);
        const glm::vec3 c = glm::vec3(glm::inverse(start.decals[i].world_to_local)[3]);
        const glm::vec3 q = glm::vec3(glm::inverse(quarter.decals[i].world_to_local)[3]);
        const glm::vec3 e = glm::vec3(glm::inverse(end.decals[i].world_to_local)[3]);
        EXPECT_LT(glm::length(c - c0), 1e-5f) << i;  // the matrix as TRS: the same decal
        EXPECT_LT(glm::length(e - c0), 1e-5f) << i;  // the path closes
        EXPECT_GT(glm::length(q - c0), 1e-5f) << i;
        // In its plane: the move is perpendicular to the projector axis.
        EXPECT_NEAR(glm::dot(q - c0, rest.decals[i].projector_axis), 0.0f, 1e-5f) << i;
        EXPECT_LT(glm::length(start.decals[i].projector_axis - rest.decals[i].projector_axis), 1e-5f) << i;
    }
}

TEST(Sequence, LightsAndDecalsThatStayKeepTheirEntrySetsAndTheImagesStayExact)
{
    // Only the camera's yfov is animated: from the second frame on the light
    // sampler is not rebuilt, and each frame is still its baked still.
    const auto dir = fresh_dir();
    AnimatedFile f = animated_file();
    json& channels = f.j["animations"][0]["channels"];
    for (std::size_t c = channels.size(); c-- > 0;)
        if (!channels[c]["target"].contains("extensions") ||
            channels[c]["target"]["extensions"]["KHR_animation_pointer"]["pointer"] != "/cameras/0/perspective/yfov")
            channels.erase(c);
    ASSERT_EQ(channels.size(), 1u);
    const auto file = write(dir, f);
    const std::string common = " --res 32x24 --spp 2 --quiet --build cpu --threads 2 --frame-seeds same --seed 5";
    std::string err;
    ASSERT_EQ(run_hbig("render " + file.string() + " -o " + (dir / "c.##.exr").string() + " --frames 0,10,20 --fps 10 --stats " +
                           (dir / "s.json").string() + common,
                       &err),
              0)
        << err;
    std::ifstream in(dir / "s.json");
    const json stats = json::parse(in);
    EXPECT_EQ(stats["frames"][0]["entry_sets_reused"], false);
    EXPECT_EQ(stats["frames"][1]["entry_sets_reused"], true);
    EXPECT_EQ(stats["frames"][2]["entry_sets_reused"], true);
    const GltfScene scene(file);
    for (const int k : {10, 20}) {
        const auto still = write(dir, baked(f, scene, k / 10.0), "baked.gltf");
        ASSERT_EQ(run_hbig("render " + still.string() + " -o " + (dir / "still.exr").string() + common, &err), 0) << err;
        EXPECT_EQ(rgba(dir / ("c." + std::to_string(k) + ".exr")), rgba(dir / "still.exr")) << "frame " << k;
    }
    EXPECT_NE(rgba(dir / "c.10.exr"), rgba(dir / "c.20.exr"));  // the yfov moved
}

TEST(Sequence, MovingLightsAndDecalsRebuildInPlaceAndEveryFrameIsItsBakedStill)
{
    // Lights drift, spots sweep, decals slide: every frame rebuilds the light
    // sampler and the decal set into the memory of the last frame's
    // (LightSampler::update, DecalSet::rebuild), and each frame is still the
    // image of its pose baked into a plain glTF, bit for bit, for every
    // sampler (the light BVH's, which is made anew each frame, too) and
    // with the GPU builder.
    const auto dir = fresh_dir();
    const auto lit = many_lights_scene(dir);
    tinygltf::Model model = load_gltf_model(lit);
    scatter_decals(model, load_scene(lit), 40, 11);
    write_gltf_model(model, dir / "decals.glb");
    ShotOptions o;
    o.seconds = 2.0f;
    o.spots = 2;
    o.drift = 0.05f;
    o.decal_drift = 0.03f;
    animate_scene(model, load_scene(dir / "decals.glb"), o);
    write_gltf_model(model, dir / "shot.glb");
    const GltfScene shot(dir / "shot.glb");
    for (const int k : {9, 20}) write_gltf_model(baked_model(model, shot, k / 24.0), dir / ("still" + std::to_string(k) + ".glb"));
    struct Case {
        const char* options;
        bool in_place;
    };
    for (const Case& c : {Case{"", true}, Case{" --light-sampling slc", true}, Case{" --light-sampling all", true},
                          Case{" --light-sampling one --light-samples 2", true}, Case{" --light-sampling bvh", false},
                          Case{" --build gpu", true}}) {
        const std::string common = std::string(" --res 32x32 --spp 2 --max-depth 1 --quiet --threads 2 --frame-seeds same --seed 4") +
                                   (std::string(c.options).find("--build") == std::string::npos ? " --build cpu" : "") + c.options;
        std::string err;
        ASSERT_EQ(run_hbig("render " + (dir / "shot.glb").string() + " -o " + (dir / "m.##.exr").string() + " --frames 0,9,20 --stats " +
                               (dir / "s.json").string() + common,
                           &err),
                  0)
            << c.options << ": " << err;
        std::ifstream in(dir / "s.json");
        const json stats = json::parse(in);
        for (const int f : {1, 2}) {
            EXPECT_EQ(stats["frames"][f]["entry_sets_reused"], false) << c.options;
            EXPECT_EQ(stats["frames"][f]["lights_rebuilt_in_place"], c.in_place) << c.options;
            EXPECT_EQ(stats["frames"][f]["decals"], 40) << c.options;
        }
        for (const int k : {9, 20}) {
            ASSERT_EQ(run_hbig("render " + (dir / ("still" + std::to_string(k) + ".glb")).string() + " -o " + (dir / "still.exr").string() +
                                   common,
                               &err),
                      0)
                << err;
            char name[16];
            std::snprintf(name, sizeof name, "m.%02d.exr", k);
            EXPECT_EQ(rgba(dir / name), rgba(dir / "still.exr")) << c.options << ": frame " << k;
        }
        EXPECT_NE(rgba(dir / "m.09.exr"), rgba(dir / "m.20.exr")) << c.options;
    }
}

TEST(ShotScene, DecalsThatStayKeepTheirSetAsTheCameraMoves)
{
    const auto dir = fresh_dir();
    write_gltf_model(make_cornell(), dir / "cornell.glb");
    tinygltf::Model model = load_gltf_model(dir / "cornell.glb");
    scatter_decals(model, load_scene(dir / "cornell.glb"), 24, 7);
    write_gltf_model(model, dir / "decals.glb");
    ShotOptions o;
    o.seconds = 1.0f;
    o.spots = 0;
    o.drift = 0.0f;        // the light's channel holds it still
    o.decal_drift = 0.0f;  // the decals stay (no channel)
    o.dolly = 0.15f;
    animate_scene(model, load_scene(dir / "decals.glb"), o);
    write_gltf_model(model, dir / "shot.glb");
    const std::string common = " --res 32x32 --spp 2 --max-depth 1 --quiet --build cpu --threads 2 --frame-seeds same --seed 9";
    std::string err;
    ASSERT_EQ(run_hbig("render " + (dir / "shot.glb").string() + " -o " + (dir / "d.##.exr").string() + " --frames 0,12 --stats " +
                           (dir / "s.json").string() + common,
                       &err),
              0)
        << err;
    std::ifstream in(dir / "s.json");
    const json stats = json::parse(in);
    EXPECT_EQ(stats["frames"][1]["entry_sets_reused"], true);
    EXPECT_EQ(stats["frames"][1]["decals"], 24) << stats["frames"][1].dump();
    const GltfScene shot(dir / "shot.glb");
    write_gltf_model(baked_model(model, shot, 12 / 24.0), dir / "still.glb");
    ASSERT_EQ(run_hbig("render " + (dir / "still.glb").string() + " -o " + (dir / "still.exr").string() + common, &err), 0) << err;
    EXPECT_EQ(rgba(dir / "d.12.exr"), rgba(dir / "still.exr"));
    EXPECT_NE(rgba(dir / "d.00.exr"), rgba(dir / "d.12.exr"));
}

}  // namespace
}  // namespace hbig::test
