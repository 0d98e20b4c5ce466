#include "scene/tangents.h"

#include <cmath>

namespace hbig {
namespace {

bool usable(float len) { return len > 0.0f && std::isfinite(len); }

}  // namespace

glm::vec3 orthogonal_tangent(glm::vec3 n, glm::vec3 t)
{
    // Relative threshold: a t within ~0.06 degrees of n carries no direction.
    constexpr float kParallel = 1e-3f;
    const float t_len = glm::length(t);
    if (usable(t_len)) {
        const glm::vec3 o = t - n * glm::dot(n, t);
        const float len = glm::length(o);
        if (usable(len) && len > kParallel * t_len) return o / len;
    }
    // Fallback: cross n with the axis it is least aligned with.
    const glm::vec3 a = std::fabs(n.x) < 0.5f ? glm::vec3(1, 0, 0) : std::fabs(n.y) < 0.5f ? glm::vec3(0, 1, 0) : glm::vec3(0, 0, 1);
    const glm::vec3 c = glm::cross(n, a);
    const float len = glm::length(c);
    return usable(len) ? c / len : glm::vec3(1, 0, 0);  // n itself was zero or not finite
}

std::vector<glm::vec4> generate_tangents(const std::vector<glm::vec3>& positions, const std::vector<glm::vec3>& normals,
                                         const std::vector<glm::vec2>& uvs, const std::vector<glm::uvec3>& triangles)
{
    const std::size_t n = positions.size();
    std::vector<glm::vec3> sum_t(n, glm::vec3(0.0f)), sum_v(n, glm::vec3(0.0f)), sum_n(n, glm::vec3(0.0f));
    for (const glm::uvec3& tri : triangles) {
        const glm::vec3 e1 = positions[tri.y] - positions[tri.x], e2 = positions[tri.z] - positions[tri.x];
        const glm::vec2 d1 = uvs[tri.y] - uvs[tri.x], d2 = uvs[tri.z] - uvs[tri.x];
        const glm::vec3 face = glm::cross(e1, e2);  // length = 2 x area
        const float area2 = glm::length(face);
        if (!usable(area2)) continue;
        for (int k = 0; k < 3; ++k) sum_n[tri[k]] += face;
        // Solve e1 = d1.x dP/du + d1.y dP/dv, e2 likewise. Both directions
        // are summed as unit vectors times the area: a triangle weighs its
        // area whatever its UV scale.
        const float det = d1.x * d2.y - d2.x * d1.y;
        const float uv_scale = glm::length(d1) * glm::length(d2);
        if (!(std::fabs(det) > 1e-9f * uv_scale) || !std::isfinite(det)) continue;  // degenerate UVs
        const glm::vec3 dpdu = (e1 * d2.y - e2 * d1.y) / det, dpdv = (e2 * d1.x - e1 * d2.x) / det;
        const float lu = glm::length(dpdu), lv = glm::length(dpdv);
        if (!usable(lu) || !usable(lv)) continue;
        for (int k = 0; k < 3; ++k) {
            sum_t[tri[k]] += dpdu * (area2 / lu);
            sum_v[tri[k]] += dpdv * (area2 / lv);
        }
    }
    std::vector<glm::vec4> out(n);
    for (std::size_t i = 0; i < n; ++i) {
        glm::vec3 nrm = normals.empty() ? sum_n[i] : normals[i];
        const float len = glm::length(nrm);
        nrm = usable(len) ? nrm / len : glm::vec3(0, 0, 1);
        const glm::vec3 t = orthogonal_tangent(nrm, sum_t[i]);
        // The bitangent runs along -v (image up): w = -1 when cross(n, t) runs along +v.
        const float w = glm::dot(glm::cross(nrm, t), sum_v[i]) > 0.0f ? -1.0f : 1.0f;
        out[i] = glm::vec4(t, w);
    }
    return out;
}

}  // namespace hbig
