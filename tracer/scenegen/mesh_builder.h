// scenegen/mesh_builder.h - procedural triangle meshes for the built-in
// scenes (boxes, cylinders, arches, cloths) and a builder that turns them,
// with materials, a camera and lights, into a glTF model.
#pragma once

#include <glm/glm.hpp>

#include <tiny_gltf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hbig {

/// Triangles with per-vertex normals (flat pieces repeat their vertices).
class MeshBuilder {
public:
    /// A planar quad p0 p1 p2 p3 (counter-clockwise seen from the front).
    void add_quad(glm::vec3 p0, glm::vec3 p1, glm::vec3 p2, glm::vec3 p3);
    /// A flat triangle.
    void add_triangle(glm::vec3 p0, glm::vec3 p1, glm::vec3 p2);
    /// A flat-shaded latitude-longitude sphere (faces outwards).
    void add_sphere(glm::vec3 centre, float radius, int segments, int rings);
    /// An axis-aligned box, faces outwards.
    void add_box(glm::vec3 lo, glm::vec3 hi);
    /// A vertical cylinder (no caps) with smooth normals.
    void add_cylinder(glm::vec3 base, float radius, float height, int segments, int rings);
    /// A block of width w (along x), height w/2, thickness t (along z)
    /// above spring (its centre at the spring line) with a semicircular
    /// opening of radius r < w/2 cut from below.
    void add_arch(glm::vec3 spring, float w, float r, float t, int segments);
    /// A cloth hanging from a bar at top: width w along x, drop h, folds
    /// of amplitude a along z, a sag at the bottom; nx x ny quads.
    void add_cloth(glm::vec3 top_centre, float w, float h, float a, int nx, int ny);

    const std::vector<glm::vec3>& positions() const { return positions_; }
    const std::vector<glm::vec3>& normals() const { return normals_; }
    const std::vector<std::uint32_t>& indices() const { return indices_; }
    std::size_t triangles() const { return indices_.size() / 3; }

private:
    std::uint32_t vertex(glm::vec3 p, glm::vec3 n);
    std::vector<glm::vec3> positions_, normals_;
    std::vector<std::uint32_t> indices_;
};

struct MaterialDesc {
    std::string name;
    glm::vec4 base_color{0.8f, 0.8f, 0.8f, 1.0f};
    float metallic = 0.0f, roughness = 0.8f;
    glm::vec3 emissive{0.0f};
    float specular = 1.0f;  ///< KHR_materials_specular's factor, written when not 1
};

/// Accumulates glTF objects; model() returns the finished model (one
/// buffer, one scene whose roots are every node added).
/// glTF's candela (or lux) for a radiant intensity in W/sr (or W/m^2):
/// times kLumensPerWatt in double, exact for any float.
double photometric(float radiometric);

class GltfBuilder {
public:
    int add_material(const MaterialDesc& m);
    /// Adds a mesh of one primitive and a node showing it.
    void add_mesh(const std::string& name, const MeshBuilder& mesh, int material);
    void add_camera(const std::string& name, glm::vec3 eye, glm::vec3 target, float yfov, float aspect);
    /// A KHR_lights_punctual point light of radiant intensity `intensity`
    /// (W/sr), written as glTF's candela (times kLumensPerWatt, exactly: the
    /// loader's default reading gives the same float back); range 0 = none.
    void add_point_light(const std::string& name, glm::vec3 position, glm::vec3 color, float intensity, float range = 0.0f);
    /// A KHR_lights_punctual spot light shining along direction, cone angles
    /// in radians, intensity in W/sr (written as candela, as above).
    void add_spot_light(const std::string& name, glm::vec3 position, glm::vec3 direction, glm::vec3 color, float intensity,
                        float inner_cone, float outer_cone, float range = 0.0f);
    tinygltf::Model& model() { return model_; }

private:
    int add_accessor(const void* data, std::size_t bytes, int component, int type, std::size_t count, int target,
                     const std::vector<double>& min = {}, const std::vector<double>& max = {});
    int add_node(tinygltf::Node node);
    tinygltf::Model model_;
};

/// Appends a spot light node shining along direction to model (and its scene 0), intensity in W/sr written as candela.
void add_spot_light(tinygltf::Model& model, const std::string& name, glm::vec3 position, glm::vec3 direction, glm::vec3 color,
                    float intensity, float inner_cone, float outer_cone, float range = 0.0f);

/// Appends a point light node to model (and its scene 0), intensity in W/sr written as candela.
void add_point_light(tinygltf::Model& model, const std::string& name, glm::vec3 position, glm::vec3 color, float intensity,
                     float range = 0.0f);

}  // namespace hbig
