// scene/gltf_validate.h - the checks that make a loaded tinygltf::Model safe
// to read (DESIGN.md §9).
#pragma once

#include <tiny_gltf.h>

#include <string>

namespace hbig {

struct GltfNodes;

/// Checks buffer views, accessors (ranges with overflow-safe arithmetic),
/// every index reference, images and the node graph (strict trees, no
/// cycles): model's, and those of the document's nodes, lights and scenes
/// (scene/gltf_nodes.h). Throws SceneError "name: glTF path: what is wrong".
void validate_gltf_model(const tinygltf::Model& model, const GltfNodes& nodes, const std::string& name);

}  // namespace hbig
