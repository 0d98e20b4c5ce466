// scene/decal_gltf.h - reading a node's HBIG_decal extension (DESIGN.md §6).
//
// Fields: baseColorFactor (4 finite numbers, default 1,1,1,1),
// baseColorTexture (textureInfo: index, texCoord, KHR_texture_transform
// applied to the decal UV; texCoord is ignored), roughnessFactor and
// metallicFactor (finite, clamped to [0, 1]; absent: the surface keeps its
// own), order (an integer, default 0). Anything malformed, and a singular
// or non-finite transform, makes the decal invalid: the loader skips it
// with a warning naming the node (DESIGN.md §9), it never reaches a grid.
//
// Read straight from the parsed document (simdjson's DOM), with tinygltf's
// reading of a Value: null, [] and {} count as absent, and so do such
// entries of baseColorFactor. Integers beyond int range are refused (an
// order or index), where tinygltf would wrap them.
#pragma once

#include "scene/decal.h"
#include "scene/gltf_json.h"

#include <tiny_gltf.h>

#include <glm/glm.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace hbig {

/// A valid decal before its texture is loaded.
struct DecalDesc {
    Decal decal;        ///< base_color_texture still -1
    int texture = -1;   ///< glTF texture index (checked: in range, with an image), -1: none
    int tex_coord = 0;  ///< the textureInfo's texCoord (decals have one UV set; other values warn)
};

/// Reads node's extension value ext (an element of the parsed document);
/// name is the node's (may be empty), world its world transform; the model
/// gives the textures an index may name. Thread-safe: decals are read in
/// parallel. Returns nullopt with the reason in *why when the decal is invalid.
std::optional<DecalDesc> read_decal(const tinygltf::Model& model, const simdjson::dom::element& ext, std::size_t node,
                                    std::string_view name, const glm::dmat4& world, std::string* why);

}  // namespace hbig
