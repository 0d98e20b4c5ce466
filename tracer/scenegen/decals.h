// scenegen/decals.h - writing HBIG_decal nodes and decal textures into glTF
// models (`hbig scene scatter --decals`, `hbig scene decal-textures`, tests).
//
// The project's own decal textures, drawn procedurally (no third-party art):
// splat (a soft round blot), stripes (diagonal hazard stripes), arrow (an
// arrow pointing to the image's first row with a bar on its left side) and
// digit (a 7-segment "2" next to a notch in the top-right corner), so that
// a rendered decal shows its orientation and any mirroring.
#pragma once

#include <glm/glm.hpp>

#include <tiny_gltf.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace hbig {

/// One HBIG_decal node to add.
struct DecalNode {
    std::string name;
    glm::mat4 transform{1.0f};  ///< written as the node's matrix
    glm::vec4 color{1.0f};      ///< baseColorFactor
    int texture = -1;           ///< glTF texture index, -1: none
    std::optional<float> roughness, metallic;
    int order = 0;
};

/// Appends the node to model and to its scene 0 (made when missing), and
/// lists HBIG_decal in extensionsUsed. Returns the node index.
int add_decal_node(tinygltf::Model& model, const DecalNode& decal);

/// 8-bit sRGB RGBA pixels, first row first.
struct DecalImage {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;
};

enum class DecalPattern { Splat, Stripes, Arrow, Digit };
inline constexpr DecalPattern kDecalPatterns[] = {DecalPattern::Splat, DecalPattern::Stripes, DecalPattern::Arrow,
                                                  DecalPattern::Digit};
const char* decal_pattern_name(DecalPattern p);

/// The pattern drawn at size x size pixels (white, alpha = coverage).
DecalImage make_decal_image(DecalPattern pattern, int size);

/// Adds image (embedded as PNG when the model is written), a clamp-to-edge
/// sampler and a texture; returns the texture index.
int add_decal_texture(tinygltf::Model& model, const DecalImage& image, const std::string& name, bool nearest = false);

/// Writes every pattern as dir/decal_<name>.png through OpenImageIO
/// (temporary file, then rename). Throws OutputError.
void write_decal_textures(const std::filesystem::path& dir, int size);

}  // namespace hbig
