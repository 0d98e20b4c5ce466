#include "render/scene_geometry.h"

#include "shading/rng.h"
#include "scene/tangents.h"

#include <algorithm>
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

/// The intersect context of a keyed ray, as Embree's docs extend it: the
/// filters get this pointer back.
struct KeyedContext {
    RTCIntersectContext context;  // first: Embree sees only this part
    RayKey key;
    /// A batch's keys, indexed by the ray's id; nullptr: every ray has key.
    const SceneGeometry::ShadowRay* rays = nullptr;
};

KeyedContext keyed_context(RayKey key)
{
    KeyedContext c;
    rtcInitIntersectContext(&c.context);
    c.key = key;
    return c;
}

/// The intersect and occluded filter of an alpha-tested mesh (see the header).
void alpha_filter(const RTCFilterFunctionNArguments* args)
{
    const auto& g = *static_cast<const SceneGeometry::AlphaGeometry*>(args->geometryUserPtr);
    const TriangleMesh& mesh = g.scene->meshes[g.mesh];
    const Material& m = g.scene->materials[mesh.material];
    const auto* context = reinterpret_cast<const KeyedContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] == 0) continue;
        const RayKey key = context->rays ? context->rays[RTCRayN_id(args->ray, args->N, i)].key : context->key;
        const std::uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
        if (!m.double_sided) {
            const glm::uvec3 t = mesh.triangles[prim];
            const glm::vec3 p0 = mesh.positions[t.x];
            const glm::vec3 front = glm::cross(mesh.positions[t.y] - p0, mesh.positions[t.z] - p0);
            const glm::vec3 d(RTCRayN_dir_x(args->ray, args->N, i), RTCRayN_dir_y(args->ray, args->N, i),
                              RTCRayN_dir_z(args->ray, args->N, i));
            if (glm::dot(front, d) > 0.0f) {  // the ray meets the back
                args->valid[i] = 0;
                continue;
            }
        }
        const float alpha = surface_alpha(*g.scene, mesh, prim, RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i));
        const bool keep = m.alpha_mode == AlphaMode::Mask ? alpha >= m.alpha_cutoff : blend_keeps(key, g.mesh, prim, alpha);
        if (!keep) args->valid[i] = 0;
    }
}

}  // namespace

float surface_alpha(const Scene& scene, const TriangleMesh& mesh, std::uint32_t prim, float b1, float b2)
{
    const Material& m = scene.materials[mesh.material];
    const glm::uvec3 tri = mesh.triangles[prim];
    const float b0 = 1.0f - b1 - b2;
    float alpha = m.base_color.a;
    if (m.base_color_texture.valid()) {
        glm::vec2 uv(0.0f), uv1(0.0f);
        if (!mesh.uvs.empty()) uv = b0 * mesh.uvs[tri.x] + b1 * mesh.uvs[tri.y] + b2 * mesh.uvs[tri.z];
        if (!mesh.uvs1.empty()) uv1 = b0 * mesh.uvs1[tri.x] + b1 * mesh.uvs1[tri.y] + b2 * mesh.uvs1[tri.z];
        alpha *= scene.textures[std::size_t(m.base_color_texture.texture)].sample(m.base_color_texture.uv(uv, uv1)).a;
    }
    // As differences from the first corner: a constant COLOR_0 alpha stays
    // exact (b0 + b1 + b2 may round below 1, which would flip alpha == cutoff).
    if (!mesh.colors.empty()) {
        const float a0 = mesh.colors[tri.x].a;
        alpha *= a0 + b1 * (mesh.colors[tri.y].a - a0) + b2 * (mesh.colors[tri.z].a - a0);
    }
    return alpha;
}

bool blend_keeps(RayKey key, std::uint32_t geom, std::uint32_t prim, float alpha)
{
    const std::uint64_t h = mix64(key ^ mix64(((std::uint64_t(geom) << 32) | prim) + 0xA24BAED4963EE407ull));
    return float(h >> 40) * 0x1p-24f < alpha;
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
    std::size_t alpha_meshes = 0;
    for (const TriangleMesh& mesh : scene.meshes) alpha_meshes += scene.materials[mesh.material].alpha_tested() ? 1 : 0;
    if (alpha_meshes && !rtcGetDeviceProperty(device.get(), RTC_DEVICE_PROPERTY_FILTER_FUNCTION_SUPPORTED))
        throw EmbreeError("this Embree was built without filter functions, which alphaMode MASK and BLEND need");
    alpha_.reserve(alpha_meshes);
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
        if (scene.materials[mesh.material].alpha_tested()) {
            alpha_.push_back({&scene_, std::uint32_t(m)});
            rtcSetGeometryUserData(g.get(), &alpha_.back());
            rtcSetGeometryIntersectFilterFunction(g.get(), alpha_filter);
            rtcSetGeometryOccludedFilterFunction(g.get(), alpha_filter);
        }
        rtcCommitGeometry(g.get());
        rtcAttachGeometryByID(rtc_.get(), g.get(), unsigned(m));  // geomID = mesh index
    }
    rtcCommitScene(rtc_.get());
    device.check("Embree scene build");
}

void SceneGeometry::update_positions(std::span<const std::uint32_t> moved)
{
    if (moved.empty()) return;
    for (const std::uint32_t m : moved) {
        const TriangleMesh& mesh = scene_.meshes[m];
        RTCGeometry g = rtcGetGeometry(rtc_.get(), m);
        auto* v = static_cast<glm::vec3*>(rtcGetGeometryBufferData(g, RTC_BUFFER_TYPE_VERTEX, 0));
        std::memcpy(v, mesh.positions.data(), mesh.positions.size() * sizeof(glm::vec3));
        rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
        rtcCommitGeometry(g);
    }
    rtcCommitScene(rtc_.get());
}

RTCRayHit closest_hit_query(const Ray& ray)
{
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
    return rh;
}

bool SceneGeometry::intersect(const Ray& ray, SurfaceHit& hit, RayKey key) const
{
    KeyedContext context = keyed_context(key);
    RTCRayHit rh = closest_hit_query(ray);
    rtcIntersect1(rtc_.get(), &context.context, &rh);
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
    // The loader gives tangents only to meshes whose material has a normal
    // map (its own or its coat's).
    const Material& m = scene_.materials[mesh.material];
    if (m.clearcoat > 0.0f) {
        hit.nc = hit.ns;
        if (!mesh.tangents.empty() && m.clearcoat_normal_texture.valid()) {
            const glm::vec4 t = b0 * mesh.tangents[tri.x] + b1 * mesh.tangents[tri.y] + b2 * mesh.tangents[tri.z];
            const TextureRef& map = m.clearcoat_normal_texture;
            const glm::vec3 texel(scene_.textures[std::size_t(map.texture)].sample(map.uv(hit.uv, hit.uv1)));
            hit.nc = normal_mapped(hit.nc, t, texel, m.clearcoat_normal_scale);
        }
    }
    if (!mesh.tangents.empty() && m.normal_texture.valid()) {
        const glm::vec4 t = b0 * mesh.tangents[tri.x] + b1 * mesh.tangents[tri.y] + b2 * mesh.tangents[tri.z];
        const glm::vec3 texel(scene_.textures[std::size_t(m.normal_texture.texture)].sample(m.normal_texture.uv(hit.uv, hit.uv1)));
        hit.ns = normal_mapped(hit.ns, t, texel, m.normal_scale);
    }
    // glTF's front face is clockwise under a mirroring transform: the normal
    // points out of the mesh either way (only a volume's inside and outside
    // depend on it; shading turns it to the ray's side).
    if (mesh.mirrored) hit.ng = -hit.ng;
    hit.material = mesh.material;
    hit.t = rh.ray.tfar;
    return true;
}

bool SceneGeometry::occluded(glm::vec3 origin, glm::vec3 d, float tfar, RayKey key) const
{
    KeyedContext context = keyed_context(key);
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
    rtcOccluded1(rtc_.get(), &context.context, &r);
    return r.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

namespace {

/// Traces rays [first, first + n) of batch (n <= W) as one packet of width
/// W; a ray's id is its place in batch (the alpha filter's key).
template <class Packet, int W>
void occluded_packet(RTCScene scene, KeyedContext& context, const SceneGeometry::ShadowRay* batch, std::size_t first, std::size_t n,
                     std::uint8_t* occluded, void (*trace)(const int*, RTCScene, RTCIntersectContext*, Packet*))
{
    alignas(64) int valid[W];
    alignas(64) Packet r;
    for (int i = 0; i < W; ++i) {
        const bool on = std::size_t(i) < n;
        valid[i] = on ? -1 : 0;
        const SceneGeometry::ShadowRay& s = batch[first + (on ? std::size_t(i) : 0)];
        r.org_x[i] = s.origin.x;
        r.org_y[i] = s.origin.y;
        r.org_z[i] = s.origin.z;
        r.dir_x[i] = s.d.x;
        r.dir_y[i] = s.d.y;
        r.dir_z[i] = s.d.z;
        r.tnear[i] = 0.0f;
        r.tfar[i] = s.tfar;
        r.time[i] = 0.0f;
        r.mask[i] = ~0u;
        r.id[i] = unsigned(first + (on ? std::size_t(i) : 0));
        r.flags[i] = 0;
    }
    trace(valid, scene, &context.context, &r);
    for (std::size_t i = 0; i < n; ++i) occluded[first + i] = r.tfar[i] < 0.0f;
}

}  // namespace

void SceneGeometry::occluded(std::span<const ShadowRay> rays, std::uint8_t* occluded) const
{
    // Packets of 16, the rest in one packet of 8 or 4 (the fewest lanes left
    // idle), a last single ray alone. Measured on the atrium's shading
    // points (about 6 shadow rays each): 4/8/16 with Embree's incoherent
    // flag beat packets of 4 alone, the coherent flag and rays one by one.
    KeyedContext context = keyed_context(0);
    context.rays = rays.data();
    std::size_t i = 0;
    while (i < rays.size()) {
        const std::size_t left = rays.size() - i;
        if (left == 1) {
            const ShadowRay& s = rays[i];
            occluded[i] = this->occluded(s.origin, s.d, s.tfar, s.key);
            ++i;
        } else if (left <= 4) {
            occluded_packet<RTCRay4, 4>(rtc_.get(), context, rays.data(), i, left, occluded, rtcOccluded4);
            i += left;
        } else if (left <= 8) {
            occluded_packet<RTCRay8, 8>(rtc_.get(), context, rays.data(), i, left, occluded, rtcOccluded8);
            i += left;
        } else {
            const std::size_t n = std::min<std::size_t>(left, 16);
            occluded_packet<RTCRay16, 16>(rtc_.get(), context, rays.data(), i, n, occluded, rtcOccluded16);
            i += n;
        }
    }
}

}  // namespace hbig
