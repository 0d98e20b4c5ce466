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
    glm::vec3 ns;       ///< unit shading normal (interpolated, or ng)
    glm::vec2 uv{0.0f};
    std::uint32_t material = 0;
    float t = 0;
};

/// The origin of a ray leaving the hit in direction w: moved along the
/// geometric normal, to w's side, past the hit point's float error bound
/// and the intersector's (see the definition).
glm::vec3 offset_ray_origin(const SurfaceHit& hit, glm::vec3 w);

class SceneGeometry {
public:
    /// Builds the BVH (robust, high quality); throws Error from Embree.
    SceneGeometry(const Scene& scene, const EmbreeDevice& device);
    /// The closest hit along ray in (0, inf), if any.
    bool intersect(const Ray& ray, SurfaceHit& hit) const;
    /// True when anything lies along origin + t * d for t in (0, tfar).
    bool occluded(glm::vec3 origin, glm::vec3 d, float tfar) const;

private:
    const Scene& scene_;
    EmbreeScene rtc_;
};

}  // namespace hbig
