// scene/gltf_loader.h - glTF 2.0 (.gltf, .glb) to Scene (DESIGN.md §6).
//
// Reads the default scene's node trees: triangle, strip and fan primitives
// (POSITION, NORMAL, TANGENT, TEXCOORD_0/1, COLOR_0, indices; the component
// types of KHR_mesh_quantization; sparse accessors and accessors without a
// bufferView), morph targets weighted by the node's or mesh's weights, skins
// in the pose of the default node transforms, metallic-roughness materials
// (factors, base-colour, metallic-roughness, emissive and normal textures,
// KHR_materials_emissive_strength, KHR_materials_specular, KHR_materials_ior),
// tangents generated where a normal-mapped primitive has no TANGENT,
// perspective and orthographic cameras and KHR_lights_punctual point, spot
// and directional lights, their candela and lux converted to W/sr and W/m^2
// (SceneReading). Skipped with a warning: points and lines. Non-finite
// geometry or light values are rejected.
#pragma once

#include "scene/scene.h"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace hbig {

/// How a file is read where glTF leaves a choice to the reader.
struct SceneReading {
    /// KHR_lights_punctual's units (scene/scene.h): candela and lux by default.
    LightUnits light_units = LightUnits::Photometric;
};

/// Loads file; throws SceneError naming the file and the glTF path. The
/// rest pose: animations are not played (GltfScene::scene_at plays them).
Scene load_scene(const std::filesystem::path& file, const SceneReading& reading = {});

class AnimationSet;

/// A glTF file read and validated once (its animations too), made into a
/// Scene in its rest pose or posed at any time (sequences: one read, a
/// Scene per frame).
class GltfScene {
public:
    explicit GltfScene(const std::filesystem::path& file, const SceneReading& reading = {});
    ~GltfScene();
    GltfScene(GltfScene&&) noexcept;
    GltfScene& operator=(GltfScene&&) noexcept;

    const std::string& file() const;
    const AnimationSet& animations() const;  ///< scene/gltf_animation.h
    /// The rest pose (the file's node transforms and weights), as load_scene.
    Scene scene() const;
    /// Posed by the animations `which` (indices; all, playing together,
    /// when empty) at time seconds: their nodes, morph weights, lights and
    /// camera yfov; everything else as in scene(). Throws SceneError when a
    /// pose makes a value the file could not hold (a light's cone, say).
    /// with_meshes false: no mesh is read (meshes empty, bounds the
    /// default), for a pose that !moves_geometry(which) on top of the
    /// meshes of an earlier one (PreparedScene::update). Poses one at a
    /// time (a mutex): the file's nodes are posed in place and put back.
    Scene scene_at(double time, const std::vector<std::size_t>& which = {}, bool with_meshes = true) const;
    /// True when the animations `which` (all when empty) move a mesh: they
    /// drive a node with a mesh or a skin's joint at or below it, or morph
    /// weights. False: every pose has the rest pose's geometry.
    bool moves_geometry(const std::vector<std::size_t>& which = {}) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace hbig
