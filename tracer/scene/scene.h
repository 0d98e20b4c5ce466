// scene/scene.h - a scene ready to render (DESIGN.md §6): world-space
// triangle meshes, metallic-roughness materials (texCoord, texture
// transforms, alpha modes), textures, perspective and orthographic cameras,
// and punctual and directional lights, as the glTF loader flattens them.
#pragma once

#include "scene/decal.h"

#include <hbig/error.h>
#include <hbig/types.h>

#include <glm/glm.hpp>

#include <cmath>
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

/// A sampler's wrap mode along one axis (glTF wrapS / wrapT).
enum class Wrap : std::uint8_t { Repeat, MirroredRepeat, ClampToEdge };

/// The numeric admission bounds (DESIGN.md §9, README "Numeric bounds"):
/// every world-space coordinate (vertices after all transforms, cameras,
/// light positions, decal boxes) must lie within +-kMaxCoordinate, inside
/// the +-1.8e18 Embree can trace (its rays assert beyond); light intensities
/// and emission above kMaxRadiance are clamped to it with a warning, so no
/// sum of samples overflows to infinity.
inline constexpr float kMaxCoordinate = 1e18f;
inline constexpr float kMaxRadiance = 1e30f;

/// True when every component is finite and within +-kMaxCoordinate.
inline bool admissible(glm::vec3 v)
{
    return std::fabs(v.x) <= kMaxCoordinate && std::fabs(v.y) <= kMaxCoordinate && std::fabs(v.z) <= kMaxCoordinate;
}

/// Texels converted to linear float RGBA at load time.
struct Texture {
    int width = 0, height = 0;
    std::vector<glm::vec4> texels;  ///< row-major, top row first
    Wrap wrap_s = Wrap::Repeat, wrap_t = Wrap::Repeat;
    bool nearest = false;
    /// Bilinear (or nearest) lookup with the texture's wrap modes; any
    /// finite uv, however large or negative, wraps exactly (a non-finite
    /// one gives the first texel).
    glm::vec4 sample(glm::vec2 uv) const;
};

/// A glTF textureInfo: the texture, the UV set it reads and its
/// KHR_texture_transform.
struct TextureRef {
    int texture = -1;   ///< index into Scene::textures; -1: none
    int tex_coord = 0;  ///< 0: TEXCOORD_0, 1: TEXCOORD_1 (the transform's texCoord applied)
    bool has_transform = false;
    /// KHR_texture_transform's T * R * S acting on (u, v, 1); identity when has_transform is false.
    glm::mat3 transform{1.0f};

    bool valid() const { return texture >= 0; }
    /// The texture coordinate this ref reads from a point's two UV sets.
    glm::vec2 uv(glm::vec2 uv0, glm::vec2 uv1) const
    {
        const glm::vec2 uv = tex_coord == 1 ? uv1 : uv0;
        return has_transform ? glm::vec2(transform * glm::vec3(uv, 1.0f)) : uv;
    }
};

/// glTF alphaMode. Opaque ignores alpha; Mask drops surface points whose
/// alpha is below alpha_cutoff; Blend drops them with probability 1 - alpha
/// (stochastic transparency, the same decision for the same ray every run).
enum class AlphaMode : std::uint8_t { Opaque, Mask, Blend };

/// glTF metallic-roughness material, factors and textures.
struct Material {
    glm::vec4 base_color{1.0f};  ///< baseColorFactor; its alpha is the factor of the material's alpha
    float metallic = 1.0f;
    float roughness = 1.0f;
    /// KHR_materials_specular: specularFactor, the dielectric reflection's
    /// weight and its F90 (1 = plain glTF), and specularColorFactor, F0's
    /// colour (shading/bsdf.h DielectricFresnel).
    float specular = 1.0f;
    glm::vec3 specular_color{1.0f};
    TextureRef specular_texture;        ///< linear; its alpha multiplies specular
    TextureRef specular_color_texture;  ///< sRGB decoded; its rgb multiplies specular_color
    /// KHR_materials_ior: the dielectric's F0 is ((ior - 1) / (ior + 1))^2
    /// (0.04 at glTF's 1.5; 0 gives 1, the specular-glossiness conversion).
    float ior = 1.5f;
    glm::vec3 emissive{0.0f};  ///< emissiveFactor times KHR_materials_emissive_strength
    TextureRef base_color_texture;          ///< sRGB decoded; its alpha multiplies base_color.a
    TextureRef metallic_roughness_texture;  ///< linear
    TextureRef emissive_texture;            ///< sRGB decoded
    /// Tangent-space normal map (linear, glTF's +X right, +Y up in the
    /// image); needs TriangleMesh::tangents to apply.
    TextureRef normal_texture;
    float normal_scale = 1.0f;  ///< normalTexture.scale: x and y of the map times this
    AlphaMode alpha_mode = AlphaMode::Opaque;
    float alpha_cutoff = 0.5f;  ///< Mask: alpha below this is a hole
    /// false: an alpha-tested (Mask or Blend) surface is seen from its front
    /// side only (counter-clockwise winding), as glTF says. Opaque surfaces
    /// are shaded on both sides whatever this says (closed meshes look the
    /// same, and scenes with one-sided walls keep rendering as before).
    bool double_sided = false;
    /// KHR_materials_unlit: a camera ray sees its base colour (factor x
    /// texture x COLOR_0, after decals) as radiance, unlit; to every other
    /// ray it is an absorber that emits only its emissive (it lights nothing
    /// else, and it still casts shadows and alpha-tests as any surface).
    bool unlit = false;
    /// KHR_materials_transmission: transmissionFactor times its texture's red.
    float transmission = 0.0f;
    TextureRef transmission_texture;  ///< linear
    /// KHR_materials_volume with thicknessFactor > 0: the surface bounds a
    /// refracting volume (else a transmitting surface is a thin wall).
    bool volume = false;
    /// The volume's Beer-Lambert attenuation coefficient per channel (1 per
    /// unit length): -ln(attenuationColor) / attenuationDistance; 0 when clear.
    glm::vec3 attenuation{0.0f};
    /// KHR_materials_clearcoat: the coat's weight and perceptual roughness
    /// (factors times their textures' red and green), its normal map.
    float clearcoat = 0.0f;
    TextureRef clearcoat_texture;            ///< linear, red
    float clearcoat_roughness = 0.0f;
    TextureRef clearcoat_roughness_texture;  ///< linear, green
    TextureRef clearcoat_normal_texture;     ///< tangent space, as normal_texture
    float clearcoat_normal_scale = 1.0f;
    /// KHR_materials_sheen: colour (linear; its texture sRGB decoded) and
    /// perceptual roughness (times its texture's alpha).
    glm::vec3 sheen_color{0.0f};
    TextureRef sheen_color_texture;
    float sheen_roughness = 0.0f;
    TextureRef sheen_roughness_texture;  ///< linear, alpha
    /// KHR_materials_pbrSpecularGlossiness, converted: roughness is
    /// 1 - glossiness times this texture's alpha, specular_color times its
    /// rgb (sRGB decoded); none: roughness already holds 1 - glossiness.
    TextureRef specular_glossiness_texture;
    float glossiness = 1.0f;
    /// True when any of the lobes above the metallic-roughness BSDF may be
    /// non-zero (the integrator then builds BsdfLayers).
    bool layered() const
    {
        return transmission > 0.0f || clearcoat > 0.0f || sheen_color.r > 0.0f || sheen_color.g > 0.0f || sheen_color.b > 0.0f;
    }
    /// Rays test its alpha (render/scene_geometry.h): Mask or Blend.
    bool alpha_tested() const { return alpha_mode != AlphaMode::Opaque; }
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
    /// Its node's world transform mirrors (negative determinant): glTF's
    /// front faces are then wound clockwise (the geometric normal the
    /// intersector gives is turned to the outside, render/scene_geometry.cpp).
    bool mirrored = false;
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

/// How KHR_lights_punctual intensities are read (docs/gltf.md, "Units").
/// Emission (with KHR_materials_emissive_strength) and environment maps are
/// radiance either way, as Blender reads and writes them.
enum class LightUnits : std::uint8_t {
    /// As the glTF specification says: point and spot intensity in candela,
    /// directional in lux, converted to W/sr and W/m^2 at kLumensPerWatt (as
    /// Blender's importer does; its exporter writes the inverse). The default.
    Photometric,
    /// The number taken as W/sr and W/m^2 (hbig's reading before 2026-12, for
    /// files written that way).
    Radiometric,
};

/// The luminous efficacy glTF's photometric units are converted at (lm/W),
/// the one Blender's glTF importer and exporter use.
inline constexpr double kLumensPerWatt = 683.0;

/// "photometric" or "radiometric" (the --light-units values).
const char* light_units_name(LightUnits units);

/// A KHR_lights_punctual light in world space.
struct PunctualLight {
    std::string name;
    LightType type = LightType::Point;
    glm::vec3 position{0.0f};
    glm::vec3 direction{0.0f, 0.0f, -1.0f};  ///< spot axis (unit)
    glm::vec3 intensity{1.0f};               ///< color * radiant intensity (W/sr; LightUnits)
    float range = 0.0f;                      ///< > 0 when the glTF gave one
    float cos_inner = 1.0f, cos_outer = 0.0f;  ///< spot cone
    std::string path;                          ///< e.g. "nodes[7]"
};

/// A KHR_lights_punctual directional light (a sun) in world space: infinite,
/// never a lookup entry; every shading point samples it (one shadow ray).
struct DirectionalLight {
    std::string name;
    glm::vec3 direction{0.0f, 0.0f, -1.0f};  ///< unit, the way the light travels (the node's -Z)
    glm::vec3 irradiance{1.0f};              ///< color * irradiance (W/m^2; LightUnits) on a surface facing it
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
    LightUnits light_units = LightUnits::Photometric;  ///< how the file's light intensities were read
    /// Box of all vertices; empty scene: the unit cube.
    Box bounds{{0, 0, 0}, {1, 1, 1}};
    std::size_t triangle_count() const;
};

}  // namespace hbig
