#include "render/camera.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace hbig {

PerspectiveCamera::PerspectiveCamera(const Camera& camera, int width, int height)
    : camera_to_world_(camera.camera_to_world),
      world_to_camera_(glm::inverse(camera.camera_to_world)),
      ortho_(camera.projection == Projection::Orthographic),
      tan_half_(std::tan(0.5f * camera.yfov)),
      aspect_(float(width) / float(height)),
      znear_(ortho_ ? camera.znear : camera.znear > 0 ? camera.znear : 0.01f),
      ymag_(camera.ymag),
      zfar_(camera.zfar > camera.znear ? camera.zfar : camera.znear + 1.0f),
      width_(width),
      height_(height)
{
}

Ray PerspectiveCamera::generate(float x, float y) const
{
    if (ortho_) {
        const float sx = (2.0f * x / float(width_) - 1.0f) * ymag_ * aspect_;
        const float sy = (1.0f - 2.0f * y / float(height_)) * ymag_;
        const glm::vec3 d = glm::normalize(glm::vec3(camera_to_world_ * glm::vec4(0.0f, 0.0f, -1.0f, 0.0f)));
        return {glm::vec3(camera_to_world_ * glm::vec4(sx, sy, 0.0f, 1.0f)), d};
    }
    const float sx = (2.0f * x / float(width_) - 1.0f) * tan_half_ * aspect_;
    const float sy = (1.0f - 2.0f * y / float(height_)) * tan_half_;
    const glm::vec3 d = glm::normalize(glm::vec3(camera_to_world_ * glm::vec4(sx, sy, -1.0f, 0.0f)));
    return {glm::vec3(camera_to_world_[3]), d};
}

float PerspectiveCamera::depth(glm::vec3 p) const { return -(world_to_camera_ * glm::vec4(p, 1.0f)).z; }

glm::mat4 PerspectiveCamera::world_to_ndc() const
{
    if (ortho_) {
        // x' = 0.5 + 0.5 x / (ymag aspect), y' = 0.5 - 0.5 y / ymag,
        // z' = (-z - znear) / (zfar - znear), w = 1.
        glm::mat4 p(0.0f);
        p[0][0] = 0.5f / (ymag_ * aspect_);
        p[3][0] = 0.5f;
        p[1][1] = -0.5f / ymag_;
        p[3][1] = 0.5f;
        p[2][2] = -1.0f / (zfar_ - znear_);
        p[3][2] = -znear_ / (zfar_ - znear_);
        p[3][3] = 1.0f;
        return p * world_to_camera_;
    }
    // Camera (x, y, z) -> (x', y', z', w) with w = -z: x' / w = 0.5 + 0.5 x / (-z tan aspect).
    glm::mat4 p(0.0f);
    p[0][0] = 0.5f / (tan_half_ * aspect_);
    p[2][0] = -0.5f;
    p[1][1] = -0.5f / tan_half_;
    p[2][1] = -0.5f;
    p[3][2] = znear_;
    p[2][3] = -1.0f;
    return p * world_to_camera_;
}

std::vector<PerspectiveCamera> quilt_cameras(const Camera& camera, int view_width, int view_height, int cols, int rows,
                                             float offset)
{
    std::vector<PerspectiveCamera> views;
    views.reserve(std::size_t(cols) * std::size_t(rows));
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            Camera moved = camera;
            const glm::vec3 shift((float(c) - 0.5f * float(cols - 1)) * offset, (0.5f * float(rows - 1) - float(r)) * offset, 0.0f);
            moved.camera_to_world = camera.camera_to_world * glm::translate(glm::mat4(1.0f), shift);
            views.emplace_back(moved, view_width, view_height);
        }
    return views;
}

Camera default_camera(const Box& b)
{
    const glm::vec3 lo(b.lo.x, b.lo.y, b.lo.z), hi(b.hi.x, b.hi.y, b.hi.z);
    const glm::vec3 centre = 0.5f * (lo + hi);
    const float size = std::max(glm::length(hi - lo), 1e-3f);
    Camera c;
    c.name = "default";
    c.yfov = 0.7f;
    const glm::vec3 eye = centre + glm::vec3(0.0f, 0.0f, 0.5f * (hi.z - lo.z) + size);
    c.camera_to_world = glm::inverse(glm::lookAt(eye, centre, glm::vec3(0, 1, 0)));
    c.znear = size * 1e-3f;
    return c;
}

}  // namespace hbig
