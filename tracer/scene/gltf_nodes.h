// scene/gltf_nodes.h - the parts of a glTF document that grow with the
// scene: nodes, scenes and KHR_lights_punctual lights, read from the parsed
// document (simdjson's DOM), in parallel, while tinygltf reads the rest of
// the document, which is then small.
//
// Two readings of them. The scene converter's (GltfNodes): one record per
// node and per light, transforms composed once, no string, map or Value
// per light (a million lights load in seconds). tinygltf's model's
// (read_gltf_nodes, for load_gltf_model): each field as tinygltf 2.7 reads
// it (ParseNode, ParseLight and the scenes of LoadFromString, extensions and
// extras as its Value), so the model is the one tinygltf would build from
// the whole file. Written back the same way (write_gltf_model): tinygltf
// writes the rest. The document must have passed check_gltf_schema: types
// are taken as checked.
#pragma once

#include "scene/gltf_compression.h"
#include "scene/gltf_json.h"

#include <glm/glm.hpp>
#include <tiny_gltf.h>

#include <filesystem>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hbig {

/// A glTF file read and checked: its parsed JSON (owned by the parser) and
/// tinygltf's model of all but its nodes, scenes and lights.
struct GltfDocument {
    std::unique_ptr<simdjson::dom::parser> parser;  ///< owns root's DOM (not movable itself)
    simdjson::dom::element root;
    tinygltf::Model model;
};

/// Reads, checks (container, schema, URIs) and loads everything but nodes,
/// scenes and lights (scene/gltf_file.cpp); throws SceneError naming the
/// file and glTF path. Warnings about unknown extensions go to *warnings.
GltfDocument read_gltf_document(const std::filesystem::path& file, std::vector<std::string>* warnings);

/// A node as the scene converter reads it. name and decal view the parsed
/// document, which must outlive it.
struct GltfNode {
    glm::dmat4 local{1.0};  ///< its matrix, or translation * rotation * scale
    int mesh = -1, skin = -1, camera = -1;
    int light = -1;          ///< its KHR_lights_punctual.light, -1 without
    std::string_view name;
    std::vector<int> children;
    std::vector<double> weights;               ///< its own morph weights (empty: the mesh's)
    std::optional<simdjson::dom::element> decal;  ///< its HBIG_decal object (read_decal reads it)
};

/// A KHR_lights_punctual light, glTF's defaults where a field is absent.
struct GltfLight {
    std::string_view name, type;
    std::size_t colors = 0;  ///< how many numbers color has (the schema: 3)
    glm::dvec3 color{1.0};
    double intensity = 1.0, range = 0.0;  ///< range 0: none
    double inner_cone = 0.0, outer_cone = std::numbers::pi / 4;
};

/// The document's nodes, lights and scenes (each scene's root nodes).
struct GltfNodes {
    std::vector<GltfNode> nodes;
    std::vector<GltfLight> lights;
    std::vector<std::vector<int>> scenes;
};

/// e as tinygltf 2.7's ParseJsonAsValue reads it: integers as int
/// (wrapping as its cast does), null and empty arrays or objects as no
/// value, their entries dropped.
tinygltf::Value gltf_value(const simdjson::dom::element& e);

/// Reads the table from doc (in parallel over nodes and lights).
GltfNodes read_gltf_node_table(const simdjson::dom::element& doc);

/// doc as JSON text without "nodes", "scenes" and
/// extensions.KHR_lights_punctual.lights (and without that extension's
/// object when nothing else is in it): what tinygltf is given to read.
/// What tinygltf cannot read is written as stand_ins says (compressed
/// geometry, scene/gltf_compression.h).
std::string gltf_without_nodes(const simdjson::dom::element& doc, const TinygltfStandIns& stand_ins = {});

/// Fills model.nodes, model.scenes and model.lights from doc.
void read_gltf_nodes(const simdjson::dom::element& doc, tinygltf::Model& model);

/// The JSON text of s as a quoted, escaped JSON string.
void append_json_string(std::string& out, std::string_view s);

/// Appends `"nodes":[...],"scenes":[...]` (each only when not empty) for
/// model's nodes and scenes, every field as tinygltf 2.7's writer writes it
/// (defaults left out), numbers in their shortest exact form; one node per
/// line when pretty. A comma goes first when `out` already holds a member.
void append_nodes_json(std::string& out, const tinygltf::Model& model, bool pretty);

/// `"lights":[...]` for model.lights, as tinygltf writes them.
void append_lights_json(std::string& out, const tinygltf::Model& model, bool pretty);

}  // namespace hbig
