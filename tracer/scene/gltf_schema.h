// scene/gltf_schema.h - the glTF 2.0 JSON schema, for the properties hbig
// reads (DESIGN.md §6, §9): what the schema forbids is refused, as the
// Khronos glTF validator does, before tinygltf reads the document (tinygltf
// silently replaces a value of the wrong type with its default).
#pragma once

#include <string>

namespace simdjson::dom {
class element;
}

namespace hbig {

/// Checks doc (the .gltf file, or a GLB's JSON chunk) against a table of the
/// glTF 2.0 core schema and of the extensions hbig implements: JSON types,
/// required properties, enums, numeric ranges, array lengths, unique ids.
/// Unknown properties are allowed (the validator only warns about them), an
/// unknown extension's object is not looked into, and index ranges are left
/// to validate_gltf_model. An object the schema describes may not repeat a
/// key (JSON readers disagree on which one wins). Throws SceneError
/// "name: glTF path: what"; the path is spelled out only then, so a
/// document of a million nodes is checked without a string per value.
void check_gltf_schema(const simdjson::dom::element& doc, const std::string& name);

}  // namespace hbig
