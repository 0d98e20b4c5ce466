// Tangent-space normal maps (glTF normalTexture): loading TANGENT and the
// map, generated tangents, and the shading normal they give against Lambert's
// closed form over a plane.
#include "tracer_util.h"

#include "render/camera.h"
#include "render/scene_geometry.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scene/tangents.h"

#include <gtest/gtest.h>

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

namespace hbig::test {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

/// A 2x2 16-bit PNG of one colour (16 bits: 0.5 is off by 1/131070 only).
void write_constant_png(const std::filesystem::path& file, const std::uint16_t rgb[3])
{
    std::uint16_t texels[4][3];
    for (auto& t : texels) std::memcpy(t, rgb, sizeof(t));
    std::string why;
    ASSERT_TRUE(write_test_image(file, 2, 2, 3, PixelFormat::UInt16, texels, &why)) << why;
}

/// Makes image file (in the scene's folder) material 0's normal map.
void add_normal_map(tinygltf::Model& m, const std::string& file, double scale)
{
    tinygltf::Image image;
    image.uri = file;
    m.images.push_back(image);
    tinygltf::Texture tex;
    tex.source = int(m.images.size() - 1);
    m.textures.push_back(tex);
    m.materials[0].normalTexture.index = int(m.textures.size() - 1);
    m.materials[0].normalTexture.scale = scale;
}

/// The quantized value a 16-bit texel decodes to.
std::uint16_t to_u16(float v) { return std::uint16_t(std::lround(double(v) * 65535.0)); }

TEST(NormalMap, TangentAttributeAndMapLoad)
{
    // A quad in z = 0 with TANGENT (1,0,0,1), shown by two nodes: one turned
    // 90 degrees about z, one mirrored in x. Tangents follow the upper 3x3;
    // the mirror flips the handedness.
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder quad;
    quad.add_quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0});
    g.add_mesh("quad", quad, g.add_material({"bumpy", {0.5f, 0.5f, 0.5f, 1.0f}, 0.0f, 1.0f, {}}));
    tinygltf::Model& m = g.model();
    const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    const float tangents[16] = {1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1};
    tinygltf::Primitive& prim = m.meshes[0].primitives[0];
    prim.attributes["TEXCOORD_0"] = add_float_accessor(m, uv, sizeof(uv), TINYGLTF_TYPE_VEC2, 4);
    prim.attributes["TANGENT"] = add_float_accessor(m, tangents, sizeof(tangents), TINYGLTF_TYPE_VEC4, 4);
    const std::uint16_t texel[3] = {to_u16(0.75f), to_u16(0.5f), to_u16(1.0f)};
    write_constant_png(dir / "normal.png", texel);
    add_normal_map(m, "normal.png", 0.25);
    m.nodes[0].rotation = {0.0, 0.0, std::sin(kPi / 4), std::cos(kPi / 4)};  // 90 degrees about +z
    tinygltf::Node mirrored;
    mirrored.mesh = 0;
    mirrored.scale = {-1.0, 1.0, 1.0};
    m.nodes.push_back(mirrored);
    m.scenes[0].nodes.push_back(int(m.nodes.size() - 1));
    write_gltf_model(m, dir / "bumpy.gltf");

    const Scene scene = load_scene(dir / "bumpy.gltf");
    ASSERT_EQ(scene.meshes.size(), 2u);
    const Material& mat = scene.materials[scene.meshes[0].material];
    ASSERT_TRUE(mat.normal_texture.valid());
    EXPECT_FLOAT_EQ(mat.normal_scale, 0.25f);
    // Linear, not sRGB decoded: 0.75 stays 0.75 (sRGB would give ~0.52).
    const glm::vec4 t = scene.textures[std::size_t(mat.normal_texture.texture)].sample({0.5f, 0.5f});
    EXPECT_NEAR(t.r, 0.75f, 1e-4f);
    EXPECT_NEAR(t.g, 0.5f, 1e-4f);
    EXPECT_NEAR(t.b, 1.0f, 1e-6f);
    for (const glm::vec4& v : scene.meshes[0].tangents) {  // turned: +x becomes +y
        EXPECT_NEAR(v.x, 0.0f, 1e-6f);
        EXPECT_NEAR(v.y, 1.0f, 1e-6f);
        EXPECT_NEAR(v.z, 0.0f, 1e-6f);
        EXPECT_EQ(v.w, 1.0f);
    }
    ASSERT_EQ(scene.meshes[0].tangents.size(), 4u);
    ASSERT_EQ(scene.meshes[1].tangents.size(), 4u);
    for (const glm::vec4& v : scene.meshes[1].tangents) {  // mirrored: -x, left-handed
        EXPECT_NEAR(v.x, -1.0f, 1e-6f);
        EXPECT_NEAR(v.y, 0.0f, 1e-6f);
        EXPECT_EQ(v.w, -1.0f);
    }
    // The mirrored quad's bitangent still points to the image's top (+y),
    // as the untransformed one's: w * cross(n, t) with n = +z, t = -x.
    const glm::vec3 n = scene.meshes[1].normals[0];
    const glm::vec4 tm = scene.meshes[1].tangents[0];
    const glm::vec3 b = tm.w * glm::cross(n, glm::vec3(tm));
    EXPECT_NEAR(b.y, 1.0f, 1e-6f);
}

TEST(NormalMap, MissingTangentsAreGeneratedAlongTheUvs)
{
    // Without TANGENT: the tangent runs along +u and the bitangent along -v
    // (the image's up), for an upright and a mirrored UV layout.
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder quads;
    quads.add_quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0});
    quads.add_quad({2, -1, 0}, {4, -1, 0}, {4, 1, 0}, {2, 1, 0});
    g.add_mesh("quads", quads, g.add_material({"bumpy", {0.5f, 0.5f, 0.5f, 1.0f}, 0.0f, 1.0f, {}}));
    tinygltf::Model& m = g.model();
    // Upright: u along +x, v down the quad; mirrored: u along -x.
    const float uv[16] = {0, 1, 1, 1, 1, 0, 0, 0, 1, 1, 0, 1, 0, 0, 1, 0};
    m.meshes[0].primitives[0].attributes["TEXCOORD_0"] = add_float_accessor(m, uv, sizeof(uv), TINYGLTF_TYPE_VEC2, 8);
    const std::uint16_t flat[3] = {to_u16(0.5f), to_u16(0.5f), to_u16(1.0f)};
    write_constant_png(dir / "normal.png", flat);
    add_normal_map(m, "normal.png", 1.0);
    write_gltf_model(m, dir / "generated.gltf");

    const Scene scene = load_scene(dir / "generated.gltf");
    ASSERT_EQ(scene.meshes.size(), 1u);
    const TriangleMesh& mesh = scene.meshes[0];
    ASSERT_EQ(mesh.tangents.size(), 8u);
    for (std::size_t k = 0; k < 8; ++k) {
        const glm::vec3 t(mesh.tangents[k]), n = mesh.normals[k];
        const glm::vec3 b = mesh.tangents[k].w * glm::cross(n, t);
        EXPECT_NEAR(glm::dot(t, n), 0.0f, 1e-6f) << "vertex " << k;
        EXPECT_NEAR(t.x, k < 4 ? 1.0f : -1.0f, 1e-6f) << "vertex " << k;
        EXPECT_EQ(mesh.tangents[k].w, k < 4 ? 1.0f : -1.0f) << "vertex " << k;
        EXPECT_NEAR(b.y, 1.0f, 1e-6f) << "vertex " << k;
    }
}

TEST(NormalMap, WithoutUvsOrOnTexCoord1TheLoaderWarns)
{
    // No UVs: nothing to orient the map by, so it is not applied. Tangents
    // come from the set the map reads: texCoord 1 needs TEXCOORD_1, and
    // texCoord 2 is read as TEXCOORD_0, as for the other textures.
    const auto dir = fresh_dir();
    for (int tex_coord : {1, 2}) {
        GltfBuilder g;
        MeshBuilder quad;
        quad.add_quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0});
        g.add_mesh("quad", quad, g.add_material({"bumpy", {0.5f, 0.5f, 0.5f, 1.0f}, 0.0f, 1.0f, {}}));
        tinygltf::Model& m = g.model();
        const std::uint16_t flat[3] = {to_u16(0.5f), to_u16(0.5f), to_u16(1.0f)};
        write_constant_png(dir / "normal.png", flat);
        add_normal_map(m, "normal.png", 1.0);
        m.materials[0].normalTexture.texCoord = tex_coord;
        write_gltf_model(m, dir / "no_uv.gltf");

        const Scene scene = load_scene(dir / "no_uv.gltf");
        ASSERT_EQ(scene.meshes.size(), 1u);
        EXPECT_TRUE(scene.meshes[0].tangents.empty());
        const auto warned = [&](const std::string& what) {
            return std::any_of(scene.warnings.begin(), scene.warnings.end(), [&](const std::string& w) {
                return w.find("no_uv.gltf") != std::string::npos && w.find(what) != std::string::npos;
            });
        };
        if (tex_coord == 2) {
            EXPECT_TRUE(warned("materials[0].normalTexture: texCoord 2 read as TEXCOORD_0"));
            EXPECT_TRUE(warned("meshes[0].primitives[0]: normal-mapped material but no TEXCOORD_0"));
        } else {
            EXPECT_TRUE(warned("meshes[0].primitives[0]: normal-mapped material but no TEXCOORD_1"));
        }
    }
}

TEST(NormalMap, GeneratedTangentsAreOrthogonalUnitVectors)
{
    // A bent, unevenly parameterized grid with smooth normals; plus a
    // triangle with degenerate UVs, which falls back to some tangent.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> jitter(-0.2f, 0.2f);
    std::vector<glm::vec3> p, n;
    std::vector<glm::vec2> uv;
    std::vector<glm::uvec3> tris;
    constexpr int kSide = 6;
    for (int j = 0; j < kSide; ++j)
        for (int i = 0; i < kSide; ++i) {
            const float x = float(i) + jitter(rng), y = float(j) + jitter(rng);
            p.emplace_back(x, y, 0.1f * x * x);
            n.push_back(glm::normalize(glm::vec3(-0.2f * x, 0.0f, 1.0f)));
            uv.emplace_back(0.1f * float(i) + 0.02f * float(j), 1.0f - 0.15f * float(j));
        }
    for (int j = 0; j + 1 < kSide; ++j)
        for (int i = 0; i + 1 < kSide; ++i) {
            const auto v = [&](int a, int b) { return std::uint32_t(b * kSide + a); };
            tris.emplace_back(v(i, j), v(i + 1, j), v(i + 1, j + 1));
            tris.emplace_back(v(i, j), v(i + 1, j + 1), v(i, j + 1));
        }
    const std::uint32_t d = std::uint32_t(p.size());
    p.insert(p.end(), {{10, 0, 0}, {11, 0, 0}, {10, 1, 0}});
    n.insert(n.end(), 3, glm::vec3(0, 0, 1));
    uv.insert(uv.end(), 3, glm::vec2(0.5f, 0.5f));
    tris.emplace_back(d, d + 1, d + 2);

    const std::vector<glm::vec4> t = generate_tangents(p, n, uv, tris);
    ASSERT_EQ(t.size(), p.size());
    for (std::size_t k = 0; k < t.size(); ++k) {
        const glm::vec3 v(t[k]);
        EXPECT_NEAR(glm::length(v), 1.0f, 1e-5f) << "vertex " << k;
        EXPECT_NEAR(glm::dot(v, n[k]), 0.0f, 1e-5f) << "vertex " << k;
        EXPECT_TRUE(t[k].w == 1.0f || t[k].w == -1.0f) << "vertex " << k;
        if (k < d) {
            // v depends on j alone, so dP/du runs along the grid's rows,
            // (1, 0, 0.2 x) but for the jitter; -dP/dv runs along +y.
            EXPECT_GT(glm::dot(v, glm::normalize(glm::vec3(1.0f, 0.0f, 0.2f * p[k].x))), 0.8f) << "vertex " << k;
            EXPECT_EQ(t[k].w, 1.0f) << "vertex " << k;
        }
    }
    // Flat shading (no normals): orthogonal to the face normals.
    const std::vector<glm::vec4> flat = generate_tangents(p, {}, uv, tris);
    for (std::size_t k = d; k < flat.size(); ++k) EXPECT_NEAR(flat[k].z, 0.0f, 1e-6f);
}

TEST(NormalMap, NormalMappedFrame)
{
    const glm::vec3 n(0, 0, 1);
    const glm::vec4 t(1, 0, 0.3f, 1);  // not yet orthogonal: Gram-Schmidt first
    const glm::vec3 flat = normal_mapped(n, t, {0.5f, 0.5f, 1.0f}, 1.0f);
    EXPECT_NEAR(glm::distance(flat, n), 0.0f, 1e-6f);
    const glm::vec3 tilted = normal_mapped(n, t, {1.0f, 0.5f, 1.0f}, 1.0f);  // (1, 0, 1): 45 degrees to +t
    EXPECT_NEAR(tilted.x, std::sqrt(0.5f), 1e-6f);
    EXPECT_NEAR(tilted.z, std::sqrt(0.5f), 1e-6f);
    const glm::vec3 up = normal_mapped(n, t, {0.5f, 1.0f, 1.0f}, 0.5f);  // (0, 0.5, 1) along +b = cross(n, t)
    EXPECT_NEAR(up.y, 0.5f / std::sqrt(1.25f), 1e-6f);
    const glm::vec3 down = normal_mapped(n, {1, 0, 0, -1}, {0.5f, 1.0f, 1.0f}, 0.5f);  // left-handed
    EXPECT_NEAR(down.y, -0.5f / std::sqrt(1.25f), 1e-6f);
    EXPECT_EQ(normal_mapped(n, t, {0.5f, 0.5f, 0.5f}, 0.0f), n);  // zero vector: unchanged
}

/// The diffuse plane y = 0 of the render suite's closed-form test (albedo
/// rho, no specular), with uv = ((x + 20) / 40, (z + 20) / 40), so the
/// generated tangent is +x and the bitangent -z; a point light of intensity
/// I at height h (range 8), a camera looking down at it. normal_png empty:
/// no normal map. tangent: written as TANGENT when w != 0.
std::filesystem::path bumpy_plane(const std::filesystem::path& dir, const std::string& normal_png, double scale, float rho,
                                  float intensity, float h, glm::vec4 tangent = glm::vec4(0.0f))
{
    GltfBuilder g;
    MeshBuilder plane;
    plane.add_quad({-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, {-20, 0, -20});
    MaterialDesc mat{"diffuse", {rho, rho, rho, 1.0f}, 0.0f, 1.0f, {}};
    mat.specular = 0.0f;
    g.add_mesh("plane", plane, g.add_material(mat));
    g.add_camera("top", {0.0f, 6.0f, 3.0f}, {0.0f, 0.0f, 0.0f}, 1.2f, 1.0f);
    g.add_point_light("lamp", {0.0f, h, 0.0f}, {1, 1, 1}, intensity, 8.0f);
    tinygltf::Model& m = g.model();
    const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    m.meshes[0].primitives[0].attributes["TEXCOORD_0"] = add_float_accessor(m, uv, sizeof(uv), TINYGLTF_TYPE_VEC2, 4);
    if (!normal_png.empty()) add_normal_map(m, normal_png, scale);
    if (tangent.w != 0.0f) {
        const glm::vec4 t[4] = {tangent, tangent, tangent, tangent};
        m.meshes[0].primitives[0].attributes["TANGENT"] = add_float_accessor(m, t, sizeof(t), TINYGLTF_TYPE_VEC4, 4);
    }
    const std::string name = normal_png.empty() ? "plane.gltf" : tangent.w != 0.0f ? "plane_tangents.gltf" : "plane_mapped.gltf";
    write_gltf_model(m, dir / name);
    return dir / name;
}

RenderRequest exact_request()
{
    RenderRequest r;
    r.frame.width = r.frame.height = 48;
    r.frame.spp = 1;
    r.frame.jitter = false;  // every sample through the pixel centre: no noise at all
    r.integrator.max_depth = 0;
    return r;
}

TEST(NormalMap, ConstantMapTiltsLambertByAKnownAngle)
{
    // A constant map n_ts = (2c - 1) * (s, s, 1), c the texel as decoded;
    // with t = +x, b = -z, n = +y the world shading normal is
    // normalize(n_ts.x, n_ts.z, -n_ts.y). Lambert with it: L = rho / pi * I *
    // max(0, ns . wi) / d^2 * window, and 0 where the camera sees the
    // shading normal from behind.
    const auto dir = fresh_dir();
    constexpr float rho = 0.5f, intensity = 3.0f, h = 1.5f, range = 8.0f, scale = 0.8f;
    const std::uint16_t q[3] = {to_u16(0.70f), to_u16(0.40f), to_u16(0.95f)};
    write_constant_png(dir / "tilt.png", q);
    const RenderImage img = render_file(bumpy_plane(dir, "tilt.png", scale, rho, intensity, h), exact_request());
    const glm::vec3 c = glm::vec3(q[0], q[1], q[2]) / 65535.0f;
    const glm::vec3 nts = (2.0f * c - 1.0f) * glm::vec3(scale, scale, 1.0f);
    const glm::vec3 ns = glm::normalize(glm::vec3(nts.x, nts.z, -nts.y));
    const float tilt = std::acos(ns.y);
    EXPECT_NEAR(tilt, 0.37836f, 1e-4f) << "the map tilts the normal by 21.68 degrees";

    const Scene scene = load_scene(dir / "plane_mapped.gltf");
    const PerspectiveCamera cam(scene.cameras[0], 48, 48);
    int checked = 0, shadowed = 0;
    for_each_plane_pixel(cam, 48, 19.0f, [&](int x, int y, const Ray& ray, glm::vec3 p) {
        const glm::vec3 v = glm::vec3(0, h, 0) - p;
        const float d2 = glm::dot(v, v), qd = d2 / (range * range);
        const float window = std::clamp(1.0f - qd * qd, 0.0f, 1.0f);
        const float cos_i = glm::dot(ns, v / std::sqrt(d2)), cos_o = glm::dot(ns, -ray.direction);
        if (std::fabs(cos_i) < 1e-3f || std::fabs(cos_o) < 1e-3f) return;  // the terminator: no honest answer
        const float expected = cos_o > 0 ? rho / kPi * intensity * std::max(cos_i, 0.0f) / d2 * window : 0.0f;
        const std::size_t i = std::size_t(y) * 48 + std::size_t(x);
        EXPECT_NEAR(img.rgba[i * 4], expected, 2e-5f + 1e-4f * expected) << "pixel " << x << "," << y;
        // The N layer holds the tilted normal.
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(img.normal[i * 3 + std::size_t(a)], ns[a], 1e-5f) << "pixel " << x << "," << y;
        ++checked;
        shadowed += expected == 0.0f && window > 0.0f ? 1 : 0;
    });
    EXPECT_GT(checked, 1000);
    EXPECT_GT(shadowed, 10);  // the tilt turns part of the lit plane away from the light
}

TEST(NormalMap, FlatMapGivesTheImageWithoutOne)
{
    // (0.5, 0.5, 1): 16-bit texels decode 0.5 as 32768 / 65535, a tilt of
    // 2e-5 radians, so the images agree to that, not bit for bit.
    const auto dir = fresh_dir();
    const std::uint16_t flat[3] = {to_u16(0.5f), to_u16(0.5f), to_u16(1.0f)};
    write_constant_png(dir / "flat.png", flat);
    const RenderImage plain = render_file(bumpy_plane(dir, "", 1.0, 0.5f, 3.0f, 1.5f), exact_request());
    const RenderImage mapped = render_file(bumpy_plane(dir, "flat.png", 1.0, 0.5f, 3.0f, 1.5f), exact_request());
    ASSERT_EQ(plain.rgba.size(), mapped.rgba.size());
    int lit = 0;
    for (std::size_t k = 0; k < plain.rgba.size(); ++k) {
        EXPECT_NEAR(mapped.rgba[k], plain.rgba[k], 1e-7f + 1e-4f * plain.rgba[k]) << "value " << k;
        lit += plain.rgba[k] > 0.01f ? 1 : 0;
    }
    EXPECT_GT(lit, 1000);
}

TEST(NormalMap, TangentAttributeRendersAsTheGeneratedFrame)
{
    // The plane's TANGENT (1, 0, 0, 1) is the frame the generator finds;
    // (-1, 0, 0, -1), a mirrored layout, reverses the tangent and keeps the
    // bitangent: only the map's x turns around.
    const auto dir = fresh_dir();
    const std::uint16_t q[3] = {to_u16(0.70f), to_u16(0.40f), to_u16(0.95f)};
    write_constant_png(dir / "tilt.png", q);
    const RenderImage generated = render_file(bumpy_plane(dir, "tilt.png", 1.0, 0.5f, 3.0f, 1.5f), exact_request());
    const RenderImage given = render_file(bumpy_plane(dir, "tilt.png", 1.0, 0.5f, 3.0f, 1.5f, {1, 0, 0, 1}), exact_request());
    ASSERT_EQ(generated.rgba.size(), given.rgba.size());
    for (std::size_t k = 0; k < given.rgba.size(); ++k)
        EXPECT_NEAR(given.rgba[k], generated.rgba[k], 1e-7f + 1e-5f * generated.rgba[k]) << "value " << k;
    const RenderImage reversed = render_file(bumpy_plane(dir, "tilt.png", 1.0, 0.5f, 3.0f, 1.5f, {-1, 0, 0, -1}), exact_request());
    const glm::vec3 c = glm::vec3(q[0], q[1], q[2]) / 65535.0f;
    const glm::vec3 nts = 2.0f * c - 1.0f;
    const glm::vec3 ns = glm::normalize(glm::vec3(-nts.x, nts.z, -nts.y));  // t = -x, b = -cross(y, -x) = -z
    const std::size_t centre = (std::size_t(24) * 48 + 24) * 3;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(reversed.normal[centre + std::size_t(a)], ns[a], 1e-5f);
}

}  // namespace
}  // namespace hbig::test
