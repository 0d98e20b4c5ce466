#include "scenegen/mesh_builder.h"

#include "scene/scene.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace hbig {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

}  // namespace

std::uint32_t MeshBuilder::vertex(glm::vec3 p, glm::vec3 n)
{
    positions_.push_back(p);
    normals_.push_back(n);
    return std::uint32_t(positions_.size() - 1);
}

void MeshBuilder::add_quad(glm::vec3 p0, glm::vec3 p1, glm::vec3 p2, glm::vec3 p3)
{
    const glm::vec3 n = glm::normalize(glm::cross(p1 - p0, p3 - p0));
    const std::uint32_t a = vertex(p0, n), b = vertex(p1, n), c = vertex(p2, n), d = vertex(p3, n);
    indices_.insert(indices_.end(), {a, b, c, a, c, d});
}

void MeshBuilder::add_triangle(glm::vec3 p0, glm::vec3 p1, glm::vec3 p2)
{
    const glm::vec3 n = glm::normalize(glm::cross(p1 - p0, p2 - p0));
    const std::uint32_t a = vertex(p0, n), b = vertex(p1, n), c = vertex(p2, n);
    indices_.insert(indices_.end(), {a, b, c});
}

void MeshBuilder::add_sphere(glm::vec3 centre, float radius, int segments, int rings)
{
    const auto point = [&](int i, int j) {
        const float phi = 2.0f * kPi * float(i) / float(segments), theta = kPi * float(j) / float(rings);
        return centre + radius * glm::vec3(std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi));
    };
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < segments; ++i) {
            const glm::vec3 a = point(i, j), b = point(i, j + 1), c = point(i + 1, j + 1), d = point(i + 1, j);
            if (j > 0) add_triangle(a, b, d);
            if (j < rings - 1) add_triangle(b, c, d);
        }
}

void MeshBuilder::add_box(glm::vec3 l, glm::vec3 h)
{
    add_quad({l.x, l.y, h.z}, {h.x, l.y, h.z}, {h.x, h.y, h.z}, {l.x, h.y, h.z});  // +z
    add_quad({h.x, l.y, l.z}, {l.x, l.y, l.z}, {l.x, h.y, l.z}, {h.x, h.y, l.z});  // -z
    add_quad({h.x, l.y, h.z}, {h.x, l.y, l.z}, {h.x, h.y, l.z}, {h.x, h.y, h.z});  // +x
    add_quad({l.x, l.y, l.z}, {l.x, l.y, h.z}, {l.x, h.y, h.z}, {l.x, h.y, l.z});  // -x
    add_quad({l.x, h.y, h.z}, {h.x, h.y, h.z}, {h.x, h.y, l.z}, {l.x, h.y, l.z});  // +y
    add_quad({l.x, l.y, l.z}, {h.x, l.y, l.z}, {h.x, l.y, h.z}, {l.x, l.y, h.z});  // -y
}

void MeshBuilder::add_cylinder(glm::vec3 base, float radius, float height, int segments, int rings)
{
    const std::uint32_t first = std::uint32_t(positions_.size());
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i <= segments; ++i) {
            const float a = 2.0f * kPi * float(i) / float(segments);
            const glm::vec3 n(std::cos(a), 0.0f, -std::sin(a));
            vertex(base + radius * n + glm::vec3(0.0f, height * float(j) / float(rings), 0.0f), n);
        }
    const std::uint32_t row = std::uint32_t(segments + 1);
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < segments; ++i) {
            const std::uint32_t a = first + std::uint32_t(j) * row + std::uint32_t(i);
            indices_.insert(indices_.end(), {a, a + 1, a + row + 1, a, a + row + 1, a + row});
        }
}

void MeshBuilder::add_arch(glm::vec3 spring, float w, float r, float t, int segments)
{
    // The front face: quads between the intrados circle and the square's
    // boundary, both reached along the same ray from the centre; segments
    // is a multiple of 4, so rays at 45 and 135 degrees hit the corners.
    const float half = 0.5f * w;
    const auto boundary = [&](float a) {
        const glm::vec2 d(std::cos(a), std::sin(a));
        const float s = std::min(std::fabs(d.x) > 1e-6f ? half / std::fabs(d.x) : 1e30f,
                                 std::fabs(d.y) > 1e-6f ? half / std::fabs(d.y) : 1e30f);
        return d * s;
    };
    for (int k = 0; k < segments; ++k) {
        const float a0 = kPi * float(k) / float(segments), a1 = kPi * float(k + 1) / float(segments);
        const glm::vec2 i0 = r * glm::vec2(std::cos(a0), std::sin(a0)), i1 = r * glm::vec2(std::cos(a1), std::sin(a1));
        const glm::vec2 o0 = boundary(a0), o1 = boundary(a1);
        for (float side : {1.0f, -1.0f}) {
            const float z = spring.z + side * 0.5f * t;
            const auto at = [&](glm::vec2 q) { return glm::vec3(spring.x + q.x, spring.y + q.y, z); };
            if (side > 0)
                add_quad(at(i1), at(i0), at(o0), at(o1));
            else
                add_quad(at(i0), at(i1), at(o1), at(o0));
        }
        // Intrados: the curved underside, facing the centre.
        const auto in = [&](glm::vec2 q, float s) { return glm::vec3(spring.x + q.x, spring.y + q.y, spring.z + s * 0.5f * t); };
        add_quad(in(i0, 1.0f), in(i1, 1.0f), in(i1, -1.0f), in(i0, -1.0f));
    }
    // The top of the block.
    const float y = spring.y + half, z0 = spring.z - 0.5f * t, z1 = spring.z + 0.5f * t;
    add_quad({spring.x - half, y, z1}, {spring.x + half, y, z1}, {spring.x + half, y, z0}, {spring.x - half, y, z0});
}

void MeshBuilder::add_cloth(glm::vec3 top, float w, float h, float a, int nx, int ny)
{
    const auto point = [&](float u, float v) {
        const float x = (u - 0.5f) * w;
        const float fold = a * std::sin(u * 6.0f * kPi) * (0.3f + 0.7f * v);
        const float sag = 0.15f * h * std::sin(u * kPi) * v * v;
        return top + glm::vec3(x, -h * v + sag, fold);
    };
    const std::uint32_t first = std::uint32_t(positions_.size());
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            const float u = float(i) / float(nx), v = float(j) / float(ny), e = 1e-3f;
            const glm::vec3 du = point(u + e, v) - point(u - e, v), dv = point(u, v + e) - point(u, v - e);
            // The triangles below wind (u, v+1), (u+1, v+1) after (u, v), so
            // they face cross(dv, du); the normal must agree.
            vertex(point(u, v), glm::normalize(glm::cross(dv, du)));
        }
    const std::uint32_t row = std::uint32_t(nx + 1);
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const std::uint32_t c = first + std::uint32_t(j) * row + std::uint32_t(i);
            indices_.insert(indices_.end(), {c, c + row, c + row + 1, c, c + row + 1, c + 1});
        }
}

// --- glTF ----------------------------------------------------------------

int GltfBuilder::add_accessor(const void* data, std::size_t bytes, int component, int type, std::size_t count, int target,
                              const std::vector<double>& min, const std::vector<double>& max)
{
    if (model_.buffers.empty()) model_.buffers.emplace_back();
    std::vector<unsigned char>& buf = model_.buffers[0].data;
    while (buf.size() % 4) buf.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buf.size();
    view.byteLength = bytes;
    view.target = target;
    buf.resize(buf.size() + bytes);
    std::memcpy(buf.data() + view.byteOffset, data, bytes);
    model_.bufferViews.push_back(view);
    tinygltf::Accessor acc;
    acc.bufferView = int(model_.bufferViews.size() - 1);
    acc.componentType = component;
    acc.type = type;
    acc.count = count;
    acc.minValues = min;
    acc.maxValues = max;
    model_.accessors.push_back(acc);
    return int(model_.accessors.size() - 1);
}

int GltfBuilder::add_node(tinygltf::Node node)
{
    model_.nodes.push_back(std::move(node));
    if (model_.scenes.empty()) {
        model_.scenes.emplace_back();
        model_.defaultScene = 0;
    }
    model_.scenes[0].nodes.push_back(int(model_.nodes.size() - 1));
    return int(model_.nodes.size() - 1);
}

int GltfBuilder::add_material(const MaterialDesc& m)
{
    tinygltf::Material mat;
    mat.name = m.name;
    mat.pbrMetallicRoughness.baseColorFactor = {m.base_color.r, m.base_color.g, m.base_color.b, m.base_color.a};
    mat.pbrMetallicRoughness.metallicFactor = m.metallic;
    mat.pbrMetallicRoughness.roughnessFactor = m.roughness;
    mat.emissiveFactor = {m.emissive.r, m.emissive.g, m.emissive.b};
    mat.doubleSided = true;
    if (m.specular != 1.0f) {
        tinygltf::Value::Object spec;
        spec["specularFactor"] = tinygltf::Value(double(m.specular));
        mat.extensions["KHR_materials_specular"] = tinygltf::Value(spec);
        if (std::find(model_.extensionsUsed.begin(), model_.extensionsUsed.end(), "KHR_materials_specular") ==
            model_.extensionsUsed.end())
            model_.extensionsUsed.push_back("KHR_materials_specular");
    }
    model_.materials.push_back(mat);
    return int(model_.materials.size() - 1);
}

void GltfBuilder::add_mesh(const std::string& name, const MeshBuilder& mesh, int material)
{
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const glm::vec3& p : mesh.positions()) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = material;
    prim.attributes["POSITION"] = add_accessor(mesh.positions().data(), mesh.positions().size() * sizeof(glm::vec3),
                                               TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, mesh.positions().size(),
                                               TINYGLTF_TARGET_ARRAY_BUFFER, {lo.x, lo.y, lo.z}, {hi.x, hi.y, hi.z});
    prim.attributes["NORMAL"] = add_accessor(mesh.normals().data(), mesh.normals().size() * sizeof(glm::vec3),
                                             TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, mesh.normals().size(),
                                             TINYGLTF_TARGET_ARRAY_BUFFER);
    if (mesh.positions().size() <= 65535) {
        std::vector<std::uint16_t> small(mesh.indices().begin(), mesh.indices().end());
        prim.indices = add_accessor(small.data(), small.size() * 2, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR,
                                    small.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    } else {
        prim.indices = add_accessor(mesh.indices().data(), mesh.indices().size() * 4, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                                    TINYGLTF_TYPE_SCALAR, mesh.indices().size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    }
    tinygltf::Mesh m;
    m.name = name;
    m.primitives.push_back(prim);
    model_.meshes.push_back(m);
    tinygltf::Node node;
    node.name = name;
    node.mesh = int(model_.meshes.size() - 1);
    add_node(node);
}

void GltfBuilder::add_camera(const std::string& name, glm::vec3 eye, glm::vec3 target, float yfov, float aspect)
{
    tinygltf::Camera cam;
    cam.name = name;
    cam.type = "perspective";
    cam.perspective.yfov = yfov;
    cam.perspective.znear = 0.05;
    cam.perspective.aspectRatio = aspect;
    model_.cameras.push_back(cam);
    const glm::mat4 world = glm::inverse(glm::lookAt(eye, target, glm::vec3(0, 1, 0)));
    const glm::quat q = glm::quat_cast(glm::mat3(world));
    tinygltf::Node node;
    node.name = name;
    node.camera = int(model_.cameras.size() - 1);
    node.translation = {eye.x, eye.y, eye.z};
    node.rotation = {q.x, q.y, q.z, q.w};
    add_node(node);
}

double photometric(float radiometric) { return double(radiometric) * kLumensPerWatt; }

void GltfBuilder::add_point_light(const std::string& name, glm::vec3 position, glm::vec3 color, float intensity, float range)
{
    hbig::add_point_light(model_, name, position, color, intensity, range);
}

namespace {

/// Appends light and a node holding it at position (rotated by q) to model and its scene.
void add_light_node(tinygltf::Model& model, const std::string& name, tinygltf::Light light, glm::vec3 position,
                    glm::quat q = glm::quat(1.0f, 0.0f, 0.0f, 0.0f))
{
    light.name = name;
    model.lights.push_back(std::move(light));
    tinygltf::Value::Object ext;
    ext["light"] = tinygltf::Value(int(model.lights.size() - 1));
    tinygltf::Node node;
    node.name = name;
    node.translation = {position.x, position.y, position.z};
    if (q != glm::quat(1.0f, 0.0f, 0.0f, 0.0f)) node.rotation = {q.x, q.y, q.z, q.w};
    node.extensions["KHR_lights_punctual"] = tinygltf::Value(std::move(ext));
    model.nodes.push_back(std::move(node));
    if (model.scenes.empty()) {
        model.scenes.emplace_back();
        model.defaultScene = 0;
    }
    model.scenes[std::size_t(std::max(0, model.defaultScene))].nodes.push_back(int(model.nodes.size() - 1));
}

}  // namespace

void GltfBuilder::add_spot_light(const std::string& name, glm::vec3 position, glm::vec3 direction, glm::vec3 color, float intensity,
                                 float inner_cone, float outer_cone, float range)
{
    hbig::add_spot_light(model_, name, position, direction, color, intensity, inner_cone, outer_cone, range);
}

void add_spot_light(tinygltf::Model& model, const std::string& name, glm::vec3 position, glm::vec3 direction, glm::vec3 color,
                    float intensity, float inner_cone, float outer_cone, float range)
{
    tinygltf::Light light;
    light.type = "spot";
    light.color = {color.r, color.g, color.b};
    light.intensity = photometric(intensity);
    light.range = range;
    light.spot.innerConeAngle = inner_cone;
    light.spot.outerConeAngle = outer_cone;
    // The node's -Z along direction, as a camera looks.
    const glm::vec3 d = glm::normalize(direction);
    const glm::vec3 up = std::fabs(d.y) > 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    add_light_node(model, name, light, position, glm::quat_cast(glm::mat3(glm::inverse(glm::lookAt(position, position + d, up)))));
}

void add_point_light(tinygltf::Model& model, const std::string& name, glm::vec3 position, glm::vec3 color, float intensity,
                     float range)
{
    tinygltf::Light light;
    light.type = "point";
    light.color = {color.r, color.g, color.b};
    light.intensity = photometric(intensity);
    light.range = range;
    add_light_node(model, name, light, position);
}

}  // namespace hbig
