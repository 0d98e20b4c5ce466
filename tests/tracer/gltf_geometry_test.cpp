// glTF geometry as its authors made it (DESIGN.md §6): KHR_mesh_quantization
// component types, sparse accessors, TEXCOORD_1 and COLOR_0, strips and fans,
// morph targets, skins in the default pose and orthographic cameras; and the
// malformed cases of each refused naming the glTF path (§9).
#include "tracer_util.h"

#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"

#include <gtest/gtest.h>

#include <cstring>
#include <initializer_list>
#include <map>

namespace hbig::test {
namespace {

constexpr int kFloat = TINYGLTF_COMPONENT_TYPE_FLOAT, kByte = TINYGLTF_COMPONENT_TYPE_BYTE,
              kUbyte = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, kShort = TINYGLTF_COMPONENT_TYPE_SHORT,
              kUshort = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;

/// A model of one buffer and one scene, built up piece by piece.
class Model {
public:
    Model()
    {
        m.asset.version = "2.0";
        m.buffers.resize(1);
        m.scenes.resize(1);
        m.defaultScene = 0;
    }

    /// Appends bytes (4-aligned) to the buffer as a new buffer view.
    template <class T>
    int view(const std::vector<T>& data)
    {
        std::vector<unsigned char>& b = m.buffers[0].data;
        while (b.size() % 4) b.push_back(0);
        tinygltf::BufferView v;
        v.buffer = 0;
        v.byteOffset = b.size();
        v.byteLength = data.size() * sizeof(T);
        b.resize(b.size() + v.byteLength);
        std::memcpy(b.data() + v.byteOffset, data.data(), v.byteLength);
        m.bufferViews.push_back(v);
        return int(m.bufferViews.size() - 1);
    }

    /// An accessor of count elements (bufferView -1: none).
    int accessor(int view, int component, int type, std::size_t count, bool normalized = false)
    {
        tinygltf::Accessor a;
        a.bufferView = view;
        a.componentType = component;
        a.type = type;
        a.count = count;
        a.normalized = normalized;
        m.accessors.push_back(a);
        return int(m.accessors.size() - 1);
    }

    /// data as an accessor of type with components per element.
    template <class T>
    int data(const std::vector<T>& v, int component, int type, int components, bool normalized = false)
    {
        return accessor(view(v), component, type, v.size() / std::size_t(components), normalized);
    }
    int vec3(const std::vector<float>& v) { return data(v, kFloat, TINYGLTF_TYPE_VEC3, 3); }

    /// Makes accessor a sparse: elements indices (UNSIGNED_SHORT) replaced by values.
    template <class T>
    void sparse(int a, const std::vector<std::uint16_t>& indices, const std::vector<T>& values)
    {
        auto& s = m.accessors[std::size_t(a)].sparse;
        s.isSparse = true;
        s.count = int(indices.size());
        s.indices.bufferView = view(indices);
        s.indices.byteOffset = 0;
        s.indices.componentType = kUshort;
        s.values.bufferView = view(values);
        s.values.byteOffset = 0;
    }

    /// A mesh of one primitive; returns the primitive to fill.
    tinygltf::Primitive& mesh(std::map<std::string, int> attributes, int indices = -1, int mode = TINYGLTF_MODE_TRIANGLES)
    {
        tinygltf::Primitive p;
        p.attributes = std::move(attributes);
        p.indices = indices;
        p.mode = mode;
        m.meshes.emplace_back();
        m.meshes.back().primitives.push_back(p);
        return m.meshes.back().primitives.back();
    }

    /// A node; a root of the scene unless child.
    int node(tinygltf::Node n, bool child = false)
    {
        m.nodes.push_back(std::move(n));
        if (!child) m.scenes[0].nodes.push_back(int(m.nodes.size() - 1));
        return int(m.nodes.size() - 1);
    }
    int mesh_node(int mesh)
    {
        tinygltf::Node n;
        n.mesh = mesh;
        return node(n);
    }

    Scene load(const std::string& name = "g.gltf")
    {
        const auto file = fresh_dir() / name;
        if (m.buffers[0].data.empty()) m.buffers.clear();  // no data: no buffer (an empty data: URI is refused)
        write_gltf_model(m, file);
        return load_scene(file);
    }

    tinygltf::Model m;
};

/// Loading m throws a SceneError whose message has every word of expect.
void expect_refused(Model& m, const std::vector<std::string>& expect)
{
    try {
        m.load("bad.gltf");
        ADD_FAILURE() << "loaded; expected a refusal with " << expect[0];
    } catch (const SceneError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("bad.gltf"), std::string::npos) << what;
        for (const std::string& w : expect) EXPECT_NE(what.find(w), std::string::npos) << "message lacks '" << w << "': " << what;
    }
}

const std::vector<float> kTriangle = {0, 0, 0, 1, 0, 0, 0, 1, 0};

TEST(Quantization, AttributesDecodeAsGltfSays)
{
    Model g;
    g.m.extensionsUsed = g.m.extensionsRequired = {"KHR_mesh_quantization"};
    // POSITION as plain SHORT: the values themselves.
    const int pos = g.data(std::vector<std::int16_t>{-3, 0, 7, 300, 0, 0, 0, 2, 0}, kShort, TINYGLTF_TYPE_VEC3, 3);
    // NORMAL as normalized BYTE: c / 127, -128 clamped to -1, then unit length.
    const int nrm = g.data(std::vector<std::int8_t>{0, 127, 0, -128, 0, 0, 127, 127, 0}, kByte, TINYGLTF_TYPE_VEC3, 3, true);
    // TEXCOORD_0 as plain UNSIGNED_BYTE, TEXCOORD_1 as normalized UNSIGNED_SHORT.
    const int uv0 = g.data(std::vector<std::uint8_t>{2, 3, 0, 255, 1, 0}, kUbyte, TINYGLTF_TYPE_VEC2, 2);
    const int uv1 = g.data(std::vector<std::uint16_t>{65535, 0, 32768, 1, 0, 65535}, kUshort, TINYGLTF_TYPE_VEC2, 2, true);
    // COLOR_0 as normalized UNSIGNED_BYTE RGB: alpha 1.
    const int col = g.data(std::vector<std::uint8_t>{255, 0, 51, 0, 255, 0, 0, 0, 255}, kUbyte, TINYGLTF_TYPE_VEC3, 3, true);
    g.mesh({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv0}, {"TEXCOORD_1", uv1}, {"COLOR_0", col}});
    g.mesh_node(0);
    // POSITION as normalized BYTE and COLOR_0 as float RGBA.
    const int pos2 = g.data(std::vector<std::int8_t>{-128, -127, 64, 127, 0, 0, 0, 127, 0}, kByte, TINYGLTF_TYPE_VEC3, 3, true);
    const int col2 = g.data(std::vector<float>{0.25f, 0.5f, 0.75f, 0.5f, 1, 1, 1, 1, 0, 0, 0, 0}, kFloat, TINYGLTF_TYPE_VEC4, 4);
    g.mesh({{"POSITION", pos2}, {"COLOR_0", col2}});
    g.mesh_node(1);
    const Scene s = g.load();
    ASSERT_EQ(s.meshes.size(), 2u);
    const TriangleMesh& a = s.meshes[0];
    EXPECT_EQ(a.positions, (std::vector<glm::vec3>{{-3, 0, 7}, {300, 0, 0}, {0, 2, 0}}));
    ASSERT_EQ(a.normals.size(), 3u);
    EXPECT_EQ(a.normals[0], glm::vec3(0, 1, 0));
    EXPECT_EQ(a.normals[1], glm::vec3(-1, 0, 0));
    EXPECT_NEAR(a.normals[2].x, std::sqrt(0.5f), 1e-6f);
    EXPECT_NEAR(a.normals[2].y, std::sqrt(0.5f), 1e-6f);
    EXPECT_EQ(a.uvs, (std::vector<glm::vec2>{{2, 3}, {0, 255}, {1, 0}}));
    EXPECT_EQ(a.uvs1, (std::vector<glm::vec2>{{1, 0}, {32768.0f / 65535.0f, 1.0f / 65535.0f}, {0, 1}}));
    EXPECT_EQ(a.colors, (std::vector<glm::vec4>{{1, 0, 51.0f / 255.0f, 1}, {0, 1, 0, 1}, {0, 0, 1, 1}}));
    const TriangleMesh& b = s.meshes[1];
    EXPECT_EQ(b.positions, (std::vector<glm::vec3>{{-1, -1, 64.0f / 127.0f}, {1, 0, 0}, {0, 1, 0}}));
    EXPECT_EQ(b.colors, (std::vector<glm::vec4>{{0.25f, 0.5f, 0.75f, 0.5f}, {1, 1, 1, 1}, {0, 0, 0, 0}}));
    EXPECT_TRUE(b.uvs1.empty());
}

TEST(Quantization, TypesOutsideTheTableAreRefused)
{
    {
        Model g;  // NORMAL must be normalized when it is an integer
        const int nrm = g.data(std::vector<std::int8_t>{0, 1, 0, 0, 1, 0, 0, 1, 0}, kByte, TINYGLTF_TYPE_VEC3, 3);
        g.mesh({{"POSITION", g.vec3(kTriangle)}, {"NORMAL", nrm}});
        g.mesh_node(0);
        expect_refused(g, {"meshes[0].primitives[0].attributes.NORMAL", "normalized BYTE"});
    }
    {
        Model g;  // COLOR_0 of signed bytes
        const int col = g.data(std::vector<std::int8_t>{1, 1, 1, 1, 1, 1, 1, 1, 1}, kByte, TINYGLTF_TYPE_VEC3, 3, true);
        g.mesh({{"POSITION", g.vec3(kTriangle)}, {"COLOR_0", col}});
        g.mesh_node(0);
        expect_refused(g, {"meshes[0].primitives[0].attributes.COLOR_0", "VEC4 or VEC3"});
    }
}

TEST(Sparse, SubstitutesExactlyTheGivenElements)
{
    Model g;
    const int pos = g.vec3({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
    g.sparse(pos, {1, 3}, std::vector<float>{5, 0, 0, 0, 7, 0});
    // Indices too: element 5 of (0 1 2 0 1 2) becomes 3.
    const int idx = g.data(std::vector<std::uint16_t>{0, 1, 2, 0, 1, 2}, kUshort, TINYGLTF_TYPE_SCALAR, 1);
    g.sparse(idx, {5}, std::vector<std::uint16_t>{3, 0});
    g.mesh({{"POSITION", pos}}, idx);
    g.mesh_node(0);
    // Without a bufferView: zeros but for the sparse values.
    const int zeros = g.accessor(-1, kFloat, TINYGLTF_TYPE_VEC3, 3);
    g.sparse(zeros, {1, 2}, std::vector<float>{2, 0, 0, 0, 3, 0});
    g.mesh({{"POSITION", zeros}});
    g.mesh_node(1);
    const Scene s = g.load();
    ASSERT_EQ(s.meshes.size(), 2u);
    EXPECT_EQ(s.meshes[0].positions, (std::vector<glm::vec3>{{0, 0, 0}, {5, 0, 0}, {1, 1, 0}, {0, 7, 0}}));
    EXPECT_EQ(s.meshes[0].triangles, (std::vector<glm::uvec3>{{0, 1, 2}, {0, 1, 3}}));
    EXPECT_EQ(s.meshes[1].positions, (std::vector<glm::vec3>{{0, 0, 0}, {2, 0, 0}, {0, 3, 0}}));
}

TEST(Sparse, BadIndicesAreRefused)
{
    {
        Model g;  // no bufferView: nothing bounds the count but the loader's limit
        const int pos = g.accessor(-1, kFloat, TINYGLTF_TYPE_VEC3, std::size_t(1) << 30);
        g.mesh({{"POSITION", pos}});
        g.mesh_node(0);
        expect_refused(g, {"accessors[0]", "without a bufferView"});
    }
    for (const auto& [indices, what] : {std::pair<std::vector<std::uint16_t>, std::string>{{0, 3}, "out of range"},
                                        {{2, 1}, "does not increase"},
                                        {{1, 1}, "does not increase"}}) {
        Model g;
        const int pos = g.vec3(kTriangle);
        g.sparse(pos, indices, std::vector<float>(6, 0.0f));
        g.mesh({{"POSITION", pos}});
        g.mesh_node(0);
        expect_refused(g, {"accessors[0].sparse.indices", what});
    }
    Model g;  // more substitutions than elements
    const int pos = g.vec3(kTriangle);
    g.sparse(pos, {0, 1, 2, 3}, std::vector<float>(12, 0.0f));
    g.mesh({{"POSITION", pos}});
    g.mesh_node(0);
    expect_refused(g, {"accessors[0].sparse.count"});
    // Values that run past their buffer view.
    Model h;
    const int p2 = h.vec3(kTriangle);
    h.sparse(p2, {0, 1}, std::vector<float>(3, 0.0f));
    h.mesh({{"POSITION", p2}});
    h.mesh_node(0);
    expect_refused(h, {"accessors[0].sparse.values", "exceeds bufferViews[2]"});
}

/// z of the face normal of triangle t (counter-clockwise seen from +z: > 0).
float face_z(const TriangleMesh& m, const glm::uvec3& t)
{
    return glm::cross(m.positions[t.y] - m.positions[t.x], m.positions[t.z] - m.positions[t.x]).z;
}

TEST(Topology, StripsAndFansGiveTheSpecsTrianglesAndWinding)
{
    Model g;
    // A zigzag strip, counter-clockwise seen from +z, and a fan around vertex 0.
    const int strip = g.vec3({0, 1, 0, 0, 0, 0, 1, 1, 0, 1, 0, 0, 2, 1, 0});
    g.mesh({{"POSITION", strip}}, -1, TINYGLTF_MODE_TRIANGLE_STRIP);
    g.mesh_node(0);
    const int fan = g.vec3({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, -1, 1, 0});
    g.mesh({{"POSITION", fan}}, -1, TINYGLTF_MODE_TRIANGLE_FAN);
    g.mesh_node(1);
    // A strip restarted by repeating index 2: the degenerate triangles go.
    const int idx = g.data(std::vector<std::uint8_t>{0, 1, 2, 2, 2, 3, 4}, kUbyte, TINYGLTF_TYPE_SCALAR, 1);
    g.mesh({{"POSITION", strip}}, idx, TINYGLTF_MODE_TRIANGLE_STRIP);
    g.mesh_node(2);
    g.mesh({{"POSITION", strip}}, -1, TINYGLTF_MODE_LINE);
    g.mesh_node(3);
    const Scene s = g.load();
    ASSERT_EQ(s.meshes.size(), 3u);
    EXPECT_EQ(s.meshes[0].triangles, (std::vector<glm::uvec3>{{0, 1, 2}, {1, 3, 2}, {2, 3, 4}}));
    EXPECT_EQ(s.meshes[1].triangles, (std::vector<glm::uvec3>{{1, 2, 0}, {2, 3, 0}, {3, 4, 0}}));
    EXPECT_EQ(s.meshes[2].triangles, (std::vector<glm::uvec3>{{0, 1, 2}, {2, 3, 4}}));
    for (const TriangleMesh& m : s.meshes)
        for (const glm::uvec3& t : m.triangles) EXPECT_GT(face_z(m, t), 0.0f) << m.path << " " << t.x << t.y << t.z;
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_NE(s.warnings[0].find("meshes[3].primitives[0]: mode 1 skipped"), std::string::npos) << s.warnings[0];
}

TEST(Morph, TargetsMoveVerticesByTheirWeights)
{
    Model g;
    const int pos = g.vec3(kTriangle);
    const int nrm = g.vec3({0, 0, 1, 0, 0, 1, 0, 0, 1});
    // Target 0: vertex 0 up by 2, normals tilted along +x. Target 1, sparse
    // and quantized (plain SHORT, no bufferView): vertex 1 along +x by 4.
    const int d0 = g.vec3({0, 2, 0, 0, 0, 0, 0, 0, 0});
    const int n0 = g.vec3({2, 0, 0, 2, 0, 0, 2, 0, 0});
    const int d1 = g.accessor(-1, kShort, TINYGLTF_TYPE_VEC3, 3);
    g.sparse(d1, {1}, std::vector<std::int16_t>{4, 0, 0, 0});
    g.m.extensionsUsed = {"KHR_mesh_quantization"};
    tinygltf::Primitive& p = g.mesh({{"POSITION", pos}, {"NORMAL", nrm}});
    p.targets = {{{"POSITION", d0}, {"NORMAL", n0}}, {{"POSITION", d1}}};
    g.m.meshes[0].weights = {0.5, 0.25};
    g.mesh_node(0);
    tinygltf::Node n;
    n.mesh = 0;
    n.weights = {0.0, 1.0};  // the node's weights win over the mesh's
    g.node(n);
    const Scene s = g.load();
    ASSERT_EQ(s.meshes.size(), 2u);
    EXPECT_EQ(s.meshes[0].positions, (std::vector<glm::vec3>{{0, 1, 0}, {2, 0, 0}, {0, 1, 0}}));
    EXPECT_NEAR(s.meshes[0].normals[2].x, std::sqrt(0.5f), 1e-6f);
    EXPECT_NEAR(s.meshes[0].normals[2].z, std::sqrt(0.5f), 1e-6f);
    EXPECT_EQ(s.meshes[1].positions, (std::vector<glm::vec3>{{0, 0, 0}, {5, 0, 0}, {0, 1, 0}}));
    EXPECT_EQ(s.meshes[1].normals[0], glm::vec3(0, 0, 1));
}

TEST(Morph, WeightCountsMustMatchTheTargets)
{
    Model g;
    tinygltf::Primitive& p = g.mesh({{"POSITION", g.vec3(kTriangle)}});
    p.targets = {{{"POSITION", g.vec3(kTriangle)}}, {{"POSITION", g.vec3(kTriangle)}}};
    tinygltf::Node n;
    n.mesh = 0;
    n.weights = {0.5, 0.5, 0.5};
    g.node(n);
    expect_refused(g, {"nodes[0].weights", "3 weights for 2 morph targets"});
    g.m.nodes[0].weights.clear();
    g.m.meshes[0].weights = {1.0};
    expect_refused(g, {"meshes[0].weights", "1 weights for 2 morph targets"});
}

/// Two joints: joints[0] at the origin, joints[1] its child at (0, 1, 0)
/// bound unrotated and posed rotated 90 degrees about +z. Vertices 0, 1, 2
/// follow joint 0, joint 1, half of each; the mesh node's own translation
/// by 100 must not count.
Model skinned_model(std::vector<std::uint8_t> joints)
{
    Model g;
    const int pos = g.vec3({1, 0, 0, 1, 1, 0, 2, 1, 0});
    const int nrm = g.vec3({1, 0, 0, 1, 0, 0, 1, 0, 0});
    const int js = g.data(joints, kUbyte, TINYGLTF_TYPE_VEC4, 4);
    const int ws = g.data(std::vector<float>{1, 0, 0, 0, 1, 0, 0, 0, 0.5f, 0.5f, 0, 0}, kFloat, TINYGLTF_TYPE_VEC4, 4);
    g.mesh({{"POSITION", pos}, {"NORMAL", nrm}, {"JOINTS_0", js}, {"WEIGHTS_0", ws}});
    tinygltf::Node root, arm, body;
    root.children = {1};
    arm.translation = {0, 1, 0};
    arm.rotation = {0, 0, std::sqrt(0.5), std::sqrt(0.5)};  // 90 degrees about +z
    body.mesh = 0;
    body.skin = 0;
    body.translation = {100, 0, 0};
    g.node(root);
    g.node(arm, true);
    g.node(body);
    std::vector<float> ibm(32, 0.0f);
    for (int k = 0; k < 4; ++k) ibm[std::size_t(5 * k)] = ibm[std::size_t(16 + 5 * k)] = 1.0f;
    ibm[16 + 13] = -1.0f;  // joints[1]'s bind pose is a translation by (0, 1, 0)
    tinygltf::Skin skin;
    skin.joints = {0, 1};
    skin.inverseBindMatrices = g.data(ibm, kFloat, TINYGLTF_TYPE_MAT4, 16);
    g.m.skins.push_back(skin);
    return g;
}

TEST(Skin, DefaultPoseMatchesTheClosedForm)
{
    Model g = skinned_model({0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0});
    const Scene s = g.load();
    ASSERT_EQ(s.meshes.size(), 1u);
    const TriangleMesh& m = s.meshes[0];
    // Joint 1's matrix is T(0,1,0) R T(0,-1,0): (1,1,0) -> (0,2,0), (2,1,0) -> (0,3,0).
    const glm::vec3 expect[3] = {{1, 0, 0}, {0, 2, 0}, {1, 2, 0}};
    for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(m.positions[std::size_t(k)][a], expect[k][a], 1e-6f) << "vertex " << k << " axis " << a;
    EXPECT_NEAR(m.normals[0].x, 1.0f, 1e-6f);
    EXPECT_NEAR(m.normals[1].y, 1.0f, 1e-6f);  // rotated with joint 1
    EXPECT_NEAR(m.normals[2].x, std::sqrt(0.5f), 1e-6f);
    EXPECT_NEAR(m.normals[2].y, std::sqrt(0.5f), 1e-6f);
}

TEST(Skin, SecondInfluenceSetAndQuantizedWeights)
{
    // WEIGHTS_0 as normalized UNSIGNED_BYTE; vertex 2's only influence is in
    // JOINTS_1 / WEIGHTS_1: joint 1 takes (2, 1, 0) to (0, 3, 0).
    Model g = skinned_model({0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0});
    tinygltf::Primitive& p = g.m.meshes[0].primitives[0];
    p.attributes["WEIGHTS_0"] = g.data(std::vector<std::uint8_t>{255, 0, 0, 0, 255, 0, 0, 0, 0, 0, 0, 0}, kUbyte, TINYGLTF_TYPE_VEC4, 4, true);
    p.attributes["JOINTS_1"] = g.data(std::vector<std::uint16_t>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0}, kUshort, TINYGLTF_TYPE_VEC4, 4);
    p.attributes["WEIGHTS_1"] = g.data(std::vector<float>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0}, kFloat, TINYGLTF_TYPE_VEC4, 4);
    const Scene s = g.load();
    ASSERT_EQ(s.meshes.size(), 1u);
    const glm::vec3 expect[3] = {{1, 0, 0}, {0, 2, 0}, {0, 3, 0}};
    for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(s.meshes[0].positions[std::size_t(k)][a], expect[k][a], 1e-6f) << "vertex " << k;
    // Half a set is refused.
    p.attributes.erase("WEIGHTS_1");
    expect_refused(g, {"meshes[0].primitives[0].attributes", "JOINTS_1 and WEIGHTS_1"});
}

TEST(Skin, BadJointsAreRefused)
{
    Model g = skinned_model({0, 0, 0, 0, 2, 0, 0, 0, 0, 1, 0, 0});  // joint 2 of 2
    expect_refused(g, {"meshes[0].primitives[0].attributes.JOINTS_0", "joint 2 at element 1 is out of range (2 joints)"});
    Model h = skinned_model({0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0});
    h.m.skins[0].joints = {0, 7};
    expect_refused(h, {"skins[0].joints[1]", "out of range"});
    Model k = skinned_model({0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0});
    k.m.skins[0].joints = {0, 1, 2};  // three joints, two inverse bind matrices
    expect_refused(k, {"skins[0].inverseBindMatrices", "2 matrices for 3 joints"});
}

/// An orthographic camera at z = 5 (xmag 4, ymag 2) over a 16 x 8 frame:
/// half a world unit per pixel.
Model ortho_model(double ymag)
{
    Model g;
    // A quad over x in [-1, 1.5], y in [-0.5, 1], tilted in depth: an
    // orthographic view covers the same pixels at any depth.
    const int pos = g.vec3({-1, -0.5f, -2, 1.5f, -0.5f, 1, 1.5f, 1, 1, -1, 1, -2});
    const int idx = g.data(std::vector<std::uint16_t>{0, 1, 2, 0, 2, 3}, kUshort, TINYGLTF_TYPE_SCALAR, 1);
    g.mesh({{"POSITION", pos}}, idx);
    g.mesh_node(0);
    tinygltf::Camera cam;
    cam.type = "orthographic";
    cam.orthographic.xmag = 4;
    cam.orthographic.ymag = ymag;
    cam.orthographic.znear = 0.5;
    cam.orthographic.zfar = 10.5;
    g.m.cameras.push_back(cam);
    tinygltf::Node n;
    n.camera = 0;
    n.translation = {0, 0, 5};
    g.node(n);
    return g;
}

TEST(Orthographic, QuadCoversExactlyItsPixels)
{
    Model g = ortho_model(2.0);
    const auto file = fresh_dir() / "ortho.gltf";
    write_gltf_model(g.m, file);
    const Scene s = load_scene(file);
    ASSERT_EQ(s.cameras.size(), 1u);
    EXPECT_EQ(s.cameras[0].projection, Projection::Orthographic);
    RenderRequest r;
    r.frame.width = 16;
    r.frame.height = 8;
    r.frame.spp = 1;
    r.frame.jitter = false;
    r.integrator.max_depth = 0;
    const RenderImage img = render_file(file, r);
    // Pixel centres at x = -3.75 + 0.5 i, y = 1.75 - 0.5 j: columns 6..10, rows 2..4.
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 16; ++i) {
            const std::size_t p = std::size_t(j) * 16 + std::size_t(i);
            const bool inside = i >= 6 && i <= 10 && j >= 2 && j <= 4;
            EXPECT_EQ(img.rgba[4 * p + 3], inside ? 1.0f : 0.0f) << "pixel " << i << "," << j;
            if (inside) {
                const float x = -3.75f + 0.5f * float(i), z = -2.0f + 3.0f * (x + 1.0f) / 2.5f;
                EXPECT_NEAR(img.depth[p], 5.0f - z, 1e-4f) << "pixel " << i << "," << j;
            }
        }
    // world_to_ndc: x, y across the frame (y down), z linear from znear to zfar.
    const PerspectiveCamera cam(s.cameras[0], 16, 8);
    const glm::vec4 c = cam.world_to_ndc() * glm::vec4(1.5f, 1.0f, 1.0f, 1.0f);
    EXPECT_NEAR(c.x / c.w * 16.0f, 11.0f, 1e-5f);
    EXPECT_NEAR(c.y / c.w * 8.0f, 2.0f, 1e-5f);
    EXPECT_NEAR(c.z / c.w, (4.0f - 0.5f) / 10.0f, 1e-6f);
    EXPECT_NEAR(cam.depth({0, 0, -3}), 8.0f, 1e-6f);
}

TEST(Orthographic, QuiltViewsAreParallelShiftedCopies)
{
    Camera c;
    c.projection = Projection::Orthographic;
    c.ymag = 2.0f;
    c.znear = 0.5f;
    c.zfar = 10.5f;
    c.camera_to_world[3] = glm::vec4(0, 0, 5, 1);
    // Three views 0.5 apart (one pixel of a 16 x 8 view): view 0 sits one
    // pixel to the left, so its pixel x + 1 is the centre view's pixel x.
    const std::vector<PerspectiveCamera> views = quilt_cameras(c, 16, 8, 3, 1, 0.5f);
    ASSERT_EQ(views.size(), 3u);
    for (float x : {0.5f, 7.5f, 14.5f}) {
        const Ray a = views[0].generate(x + 1.0f, 2.5f), b = views[1].generate(x, 2.5f);
        EXPECT_EQ(a.direction, glm::vec3(0, 0, -1));
        EXPECT_EQ(b.direction, glm::vec3(0, 0, -1));
        EXPECT_NEAR(a.origin.x, b.origin.x, 1e-6f);
        EXPECT_NEAR(a.origin.y, b.origin.y, 1e-6f);
        EXPECT_NEAR(a.origin.z, 5.0f, 1e-6f);
    }
    // The same point lands one pixel further right in view 0's NDC.
    const glm::vec4 p0 = views[0].world_to_ndc() * glm::vec4(1, 1, 0, 1), p1 = views[1].world_to_ndc() * glm::vec4(1, 1, 0, 1);
    EXPECT_NEAR((p0.x - p1.x) * 16.0f, 1.0f, 1e-5f);
    EXPECT_NEAR(p0.z, p1.z, 1e-7f);
}

TEST(Orthographic, BadProjectionsAreRefused)
{
    Model g = ortho_model(0.0);
    expect_refused(g, {"cameras[0].orthographic.ymag", "nonzero"});
    Model h = ortho_model(2.0);
    h.m.cameras[0].orthographic.zfar = 0.5;
    expect_refused(h, {"cameras[0].orthographic", "znear < zfar"});
}

}  // namespace
}  // namespace hbig::test
