#include "render/scene_geometry.h"

#include "scene/tangents.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace hbig {
namespace {

/// pbrt's gamma(n) = n u / (1 - n u), u = 2^-24.
constexpr float gamma(int n)
{
    constexpr float u = std::numeric_limits<float>::epsilon() * 0.5f;
    return float(n) * u / (1.0f - float(n) * u);
}

}  // namespace

glm::vec3 offset_ray_origin(const SurfaceHit& hit, glm::vec3 w)
{
    // Past the hit point's own error bound (pbrt), then past the intersector's:
    // Embree's hit distance is not bounded tightly enough for a bare
    // ulp-rounded origin, so step 256 ulps along n (Wächter and Binder,
    // Ray Tracing Gems ch. 6), or 2^-16 absolute near the origin.
    const glm::vec3 n = glm::dot(w, hit.ng) < 0.0f ? -hit.ng : hit.ng;
    const glm::vec3 p = hit.p + glm::dot(glm::abs(n), hit.p_error) * n;
    constexpr float kOrigin = 1.0f / 32.0f, kFloatScale = 1.0f / 65536.0f, kIntScale = 256.0f;
    glm::vec3 po;
    for (int a = 0; a < 3; ++a) {
        const std::int32_t step = std::int32_t(kIntScale * n[a]);
        const std::int32_t bits = std::bit_cast<std::int32_t>(p[a]) + (p[a] < 0.0f ? -step : step);
        po[a] = std::fabs(p[a]) < kOrigin ? p[a] + kFloatScale * n[a] : std::bit_cast<float>(bits);
    }
    return po;
}

glm::vec3 normal_mapped(glm::vec3 n, glm::vec4 tangent, glm::vec3 texel, float scale)
{
    const glm::vec3 t = orthogonal_tangent(n, glm::vec3(tangent));
    const glm::vec3 b = (tangent.w < 0.0f ? -1.0f : 1.0f) * glm::cross(n, t);
    const glm::vec3 m = (2.0f * texel - 1.0f) * glm::vec3(scale, scale, 1.0f);
    const glm::vec3 s = t * m.x + b * m.y + n * m.z;
    const float len = glm::length(s);
    return len > 0.0f && std::isfinite(len) ? s / len : n;
}

SceneGeometry::SceneGeometry(const Scene& scene, const EmbreeDevice& device) : scene_(scene)
{
    rtc_ = EmbreeScene(rtcNewScene(device.get()));
    rtcSetSceneFlags(rtc_.get(), RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(rtc_.get(), RTC_BUILD_QUALITY_HIGH);
    for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
        const TriangleMesh& mesh = scene.meshes[m];
        EmbreeGeometry g(rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                              sizeof(glm::vec3), mesh.positions.size()));
        auto* i = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(g.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                      sizeof(glm::uvec3), mesh.triangles.size()));
        device.check("Embree geometry");
        std::memcpy(v, mesh.positions.data(), mesh.positions.size() * sizeof(glm::vec3));
        std::memcpy(i, mesh.triangles.data(), mesh.triangles.size() * sizeof(glm::uvec3));
        rtcCommitGeometry(g.get());
        rtcAttachGeometryByID(rtc_.get(), g.get(), unsigned(m));  // geomID = mesh index
    }
    rtcCommitScene(rtc_.get());
    device.check("Embree scene build");
}

bool SceneGeometry::intersect(const Ray& ray, SurfaceHit& hit) const
{
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh{};
    rh.ray.org_x = ray.origin.x;
    rh.ray.org_y = ray.origin.y;
    rh.ray.org_z = ray.origin.z;
    rh.ray.dir_x = ray.direction.x;
    rh.ray.dir_y = ray.direction.y;
    rh.ray.dir_z = ray.direction.z;
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc_.get(), &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;

    const TriangleMesh& mesh = scene_.meshes[rh.hit.geomID];
    const glm::uvec3 tri = mesh.triangles[rh.hit.primID];
    const float b1 = rh.hit.u, b2 = rh.hit.v, b0 = 1.0f - b1 - b2;
    const glm::vec3 p0 = mesh.positions[tri.x], p1 = mesh.positions[tri.y], p2 = mesh.positions[tri.z];
    hit.p = b0 * p0 + b1 * p1 + b2 * p2;
    hit.p_error = gamma(7) * (glm::abs(b0 * p0) + glm::abs(b1 * p1) + glm::abs(b2 * p2));
    const glm::vec3 n = glm::cross(p1 - p0, p2 - p0);
    const float len = glm::length(n);
    hit.ng = len > 0.0f ? n / len : -ray.direction;
    hit.ns = hit.ng;
    if (!mesh.normals.empty()) {
        const glm::vec3 s = b0 * mesh.normals[tri.x] + b1 * mesh.normals[tri.y] + b2 * mesh.normals[tri.z];
        const float sl = glm::length(s);
        if (sl > 0.0f && std::isfinite(sl)) hit.ns = s / sl;
    }
    if (!mesh.uvs.empty()) hit.uv = b0 * mesh.uvs[tri.x] + b1 * mesh.uvs[tri.y] + b2 * mesh.uvs[tri.z];
    if (!mesh.uvs1.empty()) hit.uv1 = b0 * mesh.uvs1[tri.x] + b1 * mesh.uvs1[tri.y] + b2 * mesh.uvs1[tri.z];
    if (!mesh.colors.empty()) hit.color = b0 * mesh.colors[tri.x] + b1 * mesh.colors[tri.y] + b2 * mesh.colors[tri.z];
    // The loader gives tangents only to meshes whose material has a normal map.
    if (const Material& m = scene_.materials[mesh.material]; !mesh.tangents.empty() && m.normal_texture >= 0) {
        const glm::vec4 t = b0 * mesh.tangents[tri.x] + b1 * mesh.tangents[tri.y] + b2 * mesh.tangents[tri.z];
        const glm::vec3 texel(scene_.textures[std::size_t(m.normal_texture)].sample(hit.uv));
        hit.ns = normal_mapped(hit.ns, t, texel, m.normal_scale);
    }
    hit.material = mesh.material;
    hit.t = rh.ray.tfar;
    return true;
}

bool SceneGeometry::occluded(glm::vec3 origin, glm::vec3 d, float tfar) const
{
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay r{};
    r.org_x = origin.x;
    r.org_y = origin.y;
    r.org_z = origin.z;
    r.dir_x = d.x;
    r.dir_y = d.y;
    r.dir_z = d.z;
    r.tnear = 0.0f;
    r.tfar = tfar;
    r.mask = ~0u;
    rtcOccluded1(rtc_.get(), &context, &r);
    return r.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

}  // namespace hbig
