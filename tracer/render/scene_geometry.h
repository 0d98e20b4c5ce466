// render/scene_geometry.h - the scene's triangles in one Embree scene: the
// surface a ray hits (shading/surface_hit.h) and shadow rays, alone or in
// batches.
//
// Alpha (glTF alphaMode, DESIGN.md §6): meshes whose material is Mask or
// Blend get an Embree intersect and occluded filter; no other geometry has
// one, so an opaque scene traces exactly as without alpha support. The
// filter computes alpha = baseColorFactor.a * baseColorTexture.a * COLOR_0.a
// at the candidate hit and drops it when alpha < alphaCutoff (Mask), or
// when a hash of (ray key, geomID, primID) read as u in [0, 1) is >= alpha
// (Blend: kept with probability alpha). The ray key is the caller's (the
// integrator's: seed, pixel, sample, bounce and shadow ray), so every
// decision, and the image, is a pure function of the scene, options and
// seed, whatever the thread count. A kept Blend hit is shaded as opaque.
// A one-sided (doubleSided false) alpha-tested triangle is also dropped
// when the ray meets its back (counter-clockwise winding is the front).
#pragma once

#include "embree/embree.h"
#include "render/camera.h"
#include "scene/scene.h"
#include "shading/surface_hit.h"

#include <glm/glm.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace hbig {

/// The shading normal a tangent-space normal map gives (glTF normalTexture):
/// texel is the map's linear RGB, n_ts = (2 texel - 1) * (scale, scale, 1),
/// result normalize(t n_ts.x + b n_ts.y + n n_ts.z) with t = tangent.xyz
/// made orthogonal to the unit normal n and b = sign(tangent.w) cross(n, t).
/// A zero or non-finite result gives n back.
glm::vec3 normal_mapped(glm::vec3 n, glm::vec4 tangent, glm::vec3 texel, float scale);

/// The alpha of a surface point of mesh (its material's factor, base colour
/// texture and COLOR_0) at barycentrics (b1, b2) of triangle prim.
float surface_alpha(const Scene& scene, const TriangleMesh& mesh, std::uint32_t prim, float b1, float b2);

/// Whether a Blend surface of alpha alpha stops the ray keyed key at
/// triangle (geom, prim): true with probability alpha over keys.
bool blend_keeps(RayKey key, std::uint32_t geom, std::uint32_t prim, float alpha);

/// The Embree query of ray over (0, inf), no hit yet, every mask bit: what
/// SceneGeometry::intersect passes to rtcIntersect1 (tools that time Embree
/// alone build the same query).
RTCRayHit closest_hit_query(const Ray& ray);

class SceneGeometry {
public:
    /// Builds the BVH (robust, high quality); throws Error from Embree.
    SceneGeometry(const Scene& scene, const EmbreeDevice& device);
    /// The closest hit along ray in (0, inf), if any; its shading normal has
    /// the material's normal map applied (not yet turned to the ray's side).
    /// Alpha-tested surfaces decide by key (see above).
    bool intersect(const Ray& ray, SurfaceHit& hit, RayKey key) const;
    /// True when anything lies along origin + t * d for t in (0, tfar);
    /// alpha-tested surfaces decide by key.
    bool occluded(glm::vec3 origin, glm::vec3 d, float tfar, RayKey key) const;
    /// One shadow ray of a batch: origin + t * d for t in (0, tfar), its
    /// alpha decisions keyed by key.
    struct ShadowRay {
        glm::vec3 origin, d;
        float tfar;
        RayKey key;
    };
    /// occluded[i] = whether anything blocks rays[i], for every ray, traced
    /// in Embree packets (the rays of one shading point share their origin,
    /// so they traverse the top of the BVH together). The packets depend on
    /// the batch alone, so the answers are as reproducible as the batch;
    /// they equal rtcOccluded1's ray by ray in the tests and on every shadow
    /// ray of the atrium frame (hbig bench rays), though Embree does not
    /// promise it.
    void occluded(std::span<const ShadowRay> rays, std::uint8_t* occluded) const;
    /// After the scene's meshes `moved` got new positions (same counts):
    /// their Embree vertex buffers rewritten in place and the scene
    /// recommitted (the same build as from scratch); nothing when none moved.
    void update_positions(std::span<const std::uint32_t> moved);
    /// The Embree scene (geomID = mesh index), for tools that trace against
    /// Embree directly (hbig bench rays).
    RTCScene rtc() const { return rtc_.get(); }
    /// Geometries with an alpha filter attached (0 for an opaque scene).
    std::size_t alpha_tested_geometries() const { return alpha_.size(); }

    /// What an alpha filter reads: one per alpha-tested mesh.
    struct AlphaGeometry {
        const Scene* scene;
        std::uint32_t mesh;
    };

private:
    const Scene& scene_;
    std::vector<AlphaGeometry> alpha_;  ///< reserved up front: the filters hold pointers into it
    EmbreeScene rtc_;
};

}  // namespace hbig
