// scene/gltf_accessor.h - reading the elements of a validated glTF accessor
// (DESIGN.md §6): every component type, normalized or not, sparse
// substitutions and accessors without a buffer view (zeros).
#pragma once

#include <tiny_gltf.h>

#include <cstdint>
#include <vector>

namespace hbig {

/// Components per element of the accessor's type (3 for VEC3, 16 for MAT4).
int accessor_components(const tinygltf::Accessor& accessor);

/// Every element of a validated accessor as floats, accessor_components()
/// per element, decoded as glTF says: FLOAT as stored; normalized unsigned
/// integers c / 255 or c / 65535; normalized signed ones max(c / 127, -1)
/// or max(c / 32767, -1); other integers as their value
/// (KHR_mesh_quantization). Without a bufferView the base is zeros; a
/// sparse accessor's substitutions are applied.
std::vector<float> read_accessor_floats(const tinygltf::Model& model, const tinygltf::Accessor& accessor);

/// The same for an accessor of UNSIGNED_BYTE, UNSIGNED_SHORT or
/// UNSIGNED_INT components, as exact values (normalized is ignored: indices
/// and joints are never normalized). Other component types read as 0.
std::vector<std::uint32_t> read_accessor_uints(const tinygltf::Model& model, const tinygltf::Accessor& accessor);

}  // namespace hbig
