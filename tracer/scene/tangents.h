// scene/tangents.h - tangent frames for tangent-space normal maps (glTF
// normalTexture): per-vertex tangents generated from the UVs when a mesh
// has no TANGENT attribute, and the Gram-Schmidt step both the generator
// and the renderer use.
//
// Conventions (glTF 2.0): the tangent points along +u; the bitangent
// w * cross(normal, tangent) points along -v, which is "up" in the image
// since glTF's v = 0 is the image's top row; a normal map's +X is right and
// +Y is up. Debian 12 packages no MikkTSpace library, so the generator here
// is the classic one (Lengyel): per-triangle tangent and bitangent from the
// UV derivatives, summed per vertex weighted by triangle area, made
// orthogonal to the vertex normal. It does not split vertices where UV
// islands of opposite handedness meet (MikkTSpace does): such vertices get
// the sum of both sides.
#pragma once

#include <glm/glm.hpp>

#include <vector>

namespace hbig {

/// t made unit and orthogonal to the unit vector n (Gram-Schmidt); when t is
/// (nearly) parallel to n, zero or not finite, some unit vector orthogonal
/// to n, chosen deterministically from n alone.
glm::vec3 orthogonal_tangent(glm::vec3 n, glm::vec3 t);

/// One tangent per vertex (xyz unit, w = +-1, see above) for the triangles
/// over positions and uvs (same count). normals: unit vertex normals, or
/// empty (flat shading: the area-weighted face normals around each vertex
/// are used). Triangles whose UVs are degenerate (zero UV area) add nothing;
/// a vertex with no usable triangle gets orthogonal_tangent's fallback and
/// w = +1.
std::vector<glm::vec4> generate_tangents(const std::vector<glm::vec3>& positions, const std::vector<glm::vec3>& normals,
                                         const std::vector<glm::vec2>& uvs, const std::vector<glm::uvec3>& triangles);

}  // namespace hbig
