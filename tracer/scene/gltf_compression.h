// scene/gltf_compression.h - the compressed geometry of a glTF file, decoded
// into the tinygltf::Model before its validation (DESIGN.md §9), so that the
// decoded bytes go through the same checks, budgets and readers as plain
// accessors (docs/gltf.md, "Compressed geometry"):
//
// - EXT_meshopt_compression: each compressed buffer view is decoded with
//   libmeshoptimizer into its own bytes (its parent buffer: the file's
//   uncompressed fallback, or a placeholder without data that is given its
//   declared size first).
// - KHR_draco_mesh_compression: each compressed primitive is decoded with
//   libdraco, and the accessors it names (attributes and indices) get buffer
//   views of the decoded data in their own component type and type.
//
// Afterwards the model holds no compression: the extensions are gone from
// its buffer views, buffers, primitives and extension lists, so a model
// written back out is plain glTF.
#pragma once

#include <simdjson.h>
#include <tiny_gltf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hbig {

/// What tinygltf 2.7 cannot read as a file has it, and is given a stand-in
/// for in the JSON it reads (scene/gltf_nodes.h, gltf_without_nodes);
/// decode_compressed_gltf replaces each.
struct TinygltfStandIns {
    /// Per buffer: a EXT_meshopt_compression placeholder, that is a buffer
    /// without a uri that is not the GLB's BIN chunk, in a file that lists
    /// the extension in extensionsUsed: given a one-byte data URI.
    std::vector<bool> buffers;
    /// Per accessor: the KHR_draco_mesh_compression bufferView of the
    /// primitive whose indices it is, when it has no bufferView of its own
    /// (tinygltf refuses indices without one); -1 for the others.
    std::vector<std::int64_t> index_views;
    bool any() const;
};

TinygltfStandIns tinygltf_stand_ins(const simdjson::dom::element& doc, bool glb_has_bin);

/// The JSON tinygltf reads for a placeholder buffer: a one-byte data URI.
const char* meshopt_placeholder_json();

/// Decodes the model's compressed buffer views, then its compressed
/// primitives, in place. doc is the document the model was read from
/// (declared sizes), stand_ins what tinygltf_stand_ins said.
/// Throws SceneError naming the file (name) and the glTF path: a view or
/// primitive whose data does not decode, sizes that disagree with the
/// accessors or buffer views, or more than the budgets admit (checked
/// before anything is allocated).
void decode_compressed_gltf(const simdjson::dom::element& doc, const TinygltfStandIns& stand_ins, tinygltf::Model& model,
                            const std::string& name);

}  // namespace hbig
