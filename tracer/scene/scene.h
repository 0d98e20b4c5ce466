// scene/scene.h - a scene ready to render (DESIGN.md §6): world-space
// triangle meshes, metallic-roughness materials, textures, perspective and
// orthographic cameras and punctual lights, as the glTF loader flattens them.
#pragma once

#include "scene/decal.h"

#include <hbig/error.h>
#include <hbig/types.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace hbig {

/// A malformed scene (exit status 2). The message names the file and, where
/// there is one, the glTF path (e.g. `accessors[3]`).
class SceneError : public Error {
public:
    using Error::Error;
};

/// Texels converted to linear float RGBA at load time.
struct Texture {
    int width = 0, height = 0;
    std::vector<glm::vec4> texels;  ///< row-major, top row first
    bool repeat_s = true, repeat_t = true;
    bool nearest = false;
    /// Bilinear (or nearest) lookup with the texture's wrap modes.
    glm::vec4 sample(glm::vec2 uv) const;
};

/// glTF metallic-roughness material, factors and texture indices.
struct Material {
    glm::vec4 base_color{1.0f};
    float metallic = 1.0f;
    float roughness = 1.0f;
    /// KHR_materials_specular specularFactor (1 = plain glTF).
    float specular = 1.0f;
    glm::vec3 emissive{0.0f};  ///< emissiveFactor times KHR_materials_emissive_strength
    int base_color_texture = -1;          ///< index into Scene::textures (sRGB decoded)
    int metallic_roughness_texture = -1;  ///< index into Scene::textures (linear)
    int emissive_texture = -1;            ///< index into Scene::textures (sRGB decoded)
    /// Tangent-space normal map (linear, glTF's +X right, +Y up in the
    /// image); needs TriangleMesh::tangents to apply.
    int normal_texture = -1;  ///< index into Scene::textures (linear)
    float normal_scale = 1.0f;  ///< normalTexture.scale: x and y of the map times this
};

/// One glTF primitive instance in world space.
struct TriangleMesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;  ///< empty: flat shading
    std::vector<glm::vec2> uvs;      ///< TEXCOORD_0; empty: uv = 0
    std::vector<glm::vec2> uvs1;     ///< TEXCOORD_1; empty: uv1 = 0
    /// COLOR_0 as linear RGBA (RGB gets alpha 1); empty: white. Multiplies
    /// the base colour and its alpha.
    std::vector<glm::vec4> colors;
    /// Unit world-space tangent (along +u) and handedness w = +-1, the
    /// bitangent being w * cross(normal, tangent) (along -v, the image's up);
    /// from TANGENT or generated (scene/tangents.h). Empty unless the
    /// material has a normal map that can apply.
    std::vector<glm::vec4> tangents;
    std::vector<glm::uvec3> triangles;
    std::uint32_t material = 0;  ///< index into Scene::materials
    std::string path;            ///< e.g. "nodes[2] meshes[0].primitives[1]"
};

enum class Projection { Perspective, Orthographic };

/// A glTF camera looking down its local -Z axis. The frame's aspect ratio
/// is the image's: glTF's aspectRatio and orthographic xmag are ignored.
struct Camera {
    std::string name;
    glm::mat4 camera_to_world{1.0f};  ///< rigid (scale removed)
    Projection projection = Projection::Perspective;
    float yfov = 0.8f;                ///< perspective: vertical field of view, radians
    float ymag = 1.0f;                ///< orthographic: half the frame's height (world units)
    float znear = 0.01f;
    float zfar = 0.0f;  ///< orthographic: far plane, > znear (only NDC z uses it)
};

enum class LightType { Point, Spot };

/// A KHR_lights_punctual light in world space.
struct PunctualLight {
    std::string name;
    LightType type = LightType::Point;
    glm::vec3 position{0.0f};
    glm::vec3 direction{0.0f, 0.0f, -1.0f};  ///< spot axis (unit)
    glm::vec3 intensity{1.0f};               ///< color * intensity (candela)
    float range = 0.0f;                      ///< > 0 when the glTF gave one
    float cos_inner = 1.0f, cos_outer = 0.0f;  ///< spot cone
    std::string path;                          ///< e.g. "nodes[7]"
};

/// A KHR_lights_punctual directional light (a sun) in world space: infinite,
/// never a lookup entry; every shading point samples it (one shadow ray).
struct DirectionalLight {
    std::string name;
    glm::vec3 direction{0.0f, 0.0f, -1.0f};  ///< unit, the way the light travels (the node's -Z)
    glm::vec3 irradiance{1.0f};              ///< color * intensity (lux) on a surface facing it
    std::string path;                        ///< e.g. "nodes[7]"
};

struct Scene {
    std::string source;  ///< the file it came from
    std::vector<TriangleMesh> meshes;
    std::vector<Material> materials;  ///< at least one (the glTF default material last)
    std::vector<Texture> textures;
    std::vector<Camera> cameras;
    std::vector<PunctualLight> lights;  ///< point and spot: the lookup's entries
    std::vector<DirectionalLight> directional_lights;
    std::vector<Decal> decals;  ///< valid HBIG_decal nodes, in visit order (decal/decal.h)
    std::vector<std::string> warnings;  ///< things skipped, one line each
    /// Box of all vertices; empty scene: the unit cube.
    Box bounds{{0, 0, 0}, {1, 1, 1}};
    std::size_t triangle_count() const;
};

}  // namespace hbig
