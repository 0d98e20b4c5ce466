// scene/gltf_validate.h - the checks that make a loaded tinygltf::Model safe
// to read (DESIGN.md §9).
#pragma once

#include <tiny_gltf.h>

#include <string>

namespace hbig {

/// Checks buffer views, accessors (ranges with overflow-safe arithmetic),
/// every index reference, images and the node graph (strict trees, no
/// cycles). Throws SceneError "name: glTF path: what is wrong".
void validate_gltf_model(const tinygltf::Model& model, const std::string& name);

}  // namespace hbig
