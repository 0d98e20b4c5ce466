// scene/gltf_model.h - reading a glTF 2.0 file (.gltf or .glb) into a
// tinygltf::Model that is safe to use (DESIGN.md §9).
//
// Before tinygltf sees the file: the GLB container is checked (magic,
// version, lengths, chunk types), the JSON against the glTF schema
// (scene/gltf_schema.h), every URI is checked (no absolute paths,
// no `..`, no scheme other than data:, the file must exist in the scene's
// folder) and tinygltf's file system callbacks refuse anything else. After
// loading: every buffer view, accessor, index reference and image is checked
// with overflow-safe arithmetic, so later code may read accessors directly.
#pragma once

#include "scene/scene.h"

#include <tiny_gltf.h>

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

namespace hbig {

/// The glTF extensions the loader implements: a file may require them.
std::span<const std::string_view> supported_extensions();

/// Loads and validates; throws SceneError naming the file and glTF path.
/// A file that requires an extension not in supported_extensions() is
/// refused naming it; each unknown extension in extensionsUsed adds one
/// warning.

tinygltf::Model load_gltf_model(const std::filesystem::path& file, std::vector<std::string>* warnings = nullptr);

/// An image of a format stb cannot decode that a glTF image extension brings
/// (WebP, KTX2, DDS): left without pixels, its mimeType naming the format;
/// a texture showing it falls back to its source or goes untextured.
bool gltf_image_undecoded(const tinygltf::Image& image);

/// Byte size of one element of an accessor (component size x components).
std::size_t accessor_element_size(const tinygltf::Accessor& accessor);

/// Bytes between elements: the view's stride, or the element size.
std::size_t accessor_stride(const tinygltf::Model& model, const tinygltf::Accessor& accessor);

/// Pointer to element 0 of a validated accessor with a bufferView (its
/// stored elements, before sparse substitution: scene/gltf_accessor.h reads
/// them all).
const unsigned char* accessor_data(const tinygltf::Model& model, const tinygltf::Accessor& accessor);

/// Writes model as .glb (binary, buffers embedded) or .gltf (JSON, buffers
/// as data URIs) by path's extension, through a temporary file and a rename.
/// Throws std::runtime_error naming the file when it cannot be written.
void write_gltf_model(const tinygltf::Model& model, const std::filesystem::path& file);

}  // namespace hbig
