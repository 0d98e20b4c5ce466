// render/scene_geometry.h - the scene's triangles in one Embree scene, and
// the surface a ray hits, with the float error bound of the hit point used
// to spawn rays robustly (pbrt's offset along the normal).
#pragma once

#include "embree/embree.h"
#include "render/camera.h"
#include "scene/scene.h"

#include <glm/glm.hpp>

namespace hbig {

struct SurfaceHit {
    glm::vec3 p;        ///< recomputed from barycentrics
    glm::vec3 p_error;  ///< bound on |p - exact| per axis
    glm::vec3 ng;       ///< unit geometric normal
    glm::vec3 ns;       ///< unit shading normal (interpolated, or ng; normal map applied)
    glm::vec2 uv{0.0f};   ///< TEXCOORD_0
    glm::vec2 uv1{0.0f};  ///< TEXCOORD_1
    glm::vec4 color{1.0f};  ///< COLOR_0 (white without one)
    std::uint32_t material = 0;
    float t = 0;
};

/// The origin of a ray leaving the hit in direction w: moved along the
/// geometric normal, to w's side, past the hit point's float error bound
/// and the intersector's (see the definition).
glm::vec3 offset_ray_origin(const SurfaceHit& hit, glm::vec3 w);

/// The shading normal a tangent-space normal map gives (glTF normalTexture):
/// texel is the map's linear RGB, n_ts = (2 texel - 1) * (scale, scale, 1),
/// result normalize(t n_ts.x + b n_ts.y + n n_ts.z) with t = tangent.xyz
/// made orthogonal to the unit normal n and b = sign(tangent.w) cross(n, t).
/// A zero or non-finite result gives n back.
glm::vec3 normal_mapped(glm::vec3 n, glm::vec4 tangent, glm::vec3 texel, float scale);

class SceneGeometry {
public:
    /// Builds the BVH (robust, high quality); throws Error from Embree.
    SceneGeometry(const Scene& scene, const EmbreeDevice& device);
    /// The closest hit along ray in (0, inf), if any; its shading normal has
    /// the material's normal map applied (not yet turned to the ray's side).
    bool intersect(const Ray& ray, SurfaceHit& hit) const;
    /// True when anything lies along origin + t * d for t in (0, tfar).
    bool occluded(glm::vec3 origin, glm::vec3 d, float tfar) const;

private:
    const Scene& scene_;
    EmbreeScene rtc_;
};

}  // namespace hbig
