// render/camera.h - a pinhole or orthographic camera on a full frame of
// width x height pixels.
#pragma once

#include "scene/scene.h"

#include <glm/glm.hpp>

#include <vector>

namespace hbig {

struct Ray {
    glm::vec3 origin, direction;  ///< direction unit length
};

/// A Camera on a frame: perspective (rays from the eye) or, despite the
/// name, orthographic (Camera::projection; parallel rays along -Z from the
/// camera's z = 0 plane, the frame ymag high and ymag * width / height wide).
class PerspectiveCamera {
public:
    /// The frame's aspect ratio is width / height (glTF's aspectRatio and
    /// orthographic xmag are ignored).
    PerspectiveCamera(const Camera& camera, int width, int height);
    /// The ray through film position (x, y) in pixels, (0, 0) the top-left corner.
    Ray generate(float x, float y) const;
    /// Distance of p in front of the camera along its view axis.
    float depth(glm::vec3 p) const;
    /// World to camera space (camera looking down -Z, as glTF).
    glm::mat4 world_to_camera() const { return world_to_camera_; }
    /// World to NDC: x, y in [0, 1] across the full frame (y down, like
    /// pixels) after the division by w; z = znear / depth (perspective) or
    /// (depth - znear) / (zfar - znear) with w = 1 (orthographic).
    glm::mat4 world_to_ndc() const;

private:
    glm::mat4 camera_to_world_, world_to_camera_;
    bool ortho_ = false;
    float tan_half_ = 1, aspect_ = 1, znear_ = 0.01f;
    float ymag_ = 1, zfar_ = 1;  ///< orthographic
    int width_, height_;
};

/// The cameras of a quilt of cols x rows views (DESIGN.md §7 `--views`),
/// row-major from the top-left: view (c, r) is the camera moved by
/// ((c - (cols-1)/2) * offset, ((rows-1)/2 - r) * offset) along its own right
/// and up axes, looking the same way (parallel, as a light-field camera
/// array), each on a view_width x view_height frame.
std::vector<PerspectiveCamera> quilt_cameras(const Camera& camera, int view_width, int view_height, int cols, int rows,
                                             float offset);

/// A camera that frames bounds from +Z (a scene without cameras).
Camera default_camera(const Box& bounds);

}  // namespace hbig
