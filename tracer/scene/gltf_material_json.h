// scene/gltf_material_json.h - the material fields tinygltf would silently
// default when their JSON type is wrong, checked on the raw JSON first.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <string>

namespace hbig {

/// materials[i]: alphaMode must be the string OPAQUE, MASK or BLEND,
/// alphaCutoff a finite number >= 0, doubleSided a boolean, and every
/// textureInfo's texCoord a non-negative integer and its
/// KHR_texture_transform an object. Throws SceneError naming
/// name and the glTF path otherwise. A materials value that is not an array
/// of objects is left to the parser.
void check_material_json(const nlohmann::json& gltf, const std::string& name);

}  // namespace hbig
