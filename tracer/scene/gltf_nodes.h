// scene/gltf_nodes.h - the parts of a glTF document that grow with the
// scene: nodes, scenes and KHR_lights_punctual lights, read from the parsed
// document (simdjson's DOM) straight into tinygltf's model, in parallel,
// while tinygltf reads the rest of the document, which is then small.
//
// Written back the same way (write_gltf_model): tinygltf writes the rest.
//
// Each field is read as tinygltf 2.7 reads it (ParseNode, ParseLight and the
// scenes of LoadFromString, extensions and extras as its Value), so the
// model is the one tinygltf would build from the whole file. The document
// must have passed check_gltf_schema: types are taken as checked.
#pragma once

#include <tiny_gltf.h>

#include <string>

namespace simdjson::dom {
class element;
}

namespace hbig {

/// doc as JSON text without "nodes", "scenes" and
/// extensions.KHR_lights_punctual.lights (and without that extension's
/// object when nothing else is in it): what tinygltf is given to read.
std::string gltf_without_nodes(const simdjson::dom::element& doc);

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
