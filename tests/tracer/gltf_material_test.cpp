// glTF materials as their authors made them (DESIGN.md §6): sampler wrap
// modes, texCoord 0 and 1, KHR_texture_transform, COLOR_0, alphaMode MASK
// and BLEND for camera and shadow rays, doubleSided, and the loader's
// reading (and refusing) of those fields. Render tests build the Scene in
// memory and compare every pixel centre against the closed form: the texel
// its ray must see, or the surface that must be hit.
#include "tracer_util.h"

#include "render/session.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/mesh_builder.h"
#include "scene/texture_transform.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

namespace hbig::test {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr int kSize = 48;  // square frames

/// A planar quad p[0..3] (counter-clockwise seen from its front) with
/// TEXCOORD_0 uv[k] at p[k] and TEXCOORD_1 uv1[k]; flip: wound the other way.
TriangleMesh quad(const glm::vec3 (&p)[4], const glm::vec2 (&uv)[4], std::uint32_t material, bool flip = false,
                  const glm::vec2 (*uv1)[4] = nullptr)
{
    TriangleMesh m;
    m.positions.assign(p, p + 4);
    m.uvs.assign(uv, uv + 4);
    if (uv1) m.uvs1.assign(*uv1, *uv1 + 4);
    m.triangles = flip ? std::vector<glm::uvec3>{{0, 2, 1}, {0, 3, 2}} : std::vector<glm::uvec3>{{0, 1, 2}, {0, 2, 3}};
    m.material = material;
    m.path = "test quad";
    return m;
}

/// The quad of z = z0 over [-h, h]^2 facing +z; uv runs from lo at the
/// top-left (-h, h) to hi at the bottom-right (h, -h), as an image.
TriangleMesh facing_quad(float z0, float h, std::uint32_t material, glm::vec2 lo = {0, 0}, glm::vec2 hi = {1, 1}, bool flip = false)
{
    const glm::vec3 p[4] = {{-h, -h, z0}, {h, -h, z0}, {h, h, z0}, {-h, h, z0}};
    const glm::vec2 uv[4] = {{lo.x, hi.y}, {hi.x, hi.y}, {hi.x, lo.y}, {lo.x, lo.y}};
    return quad(p, uv, material, flip);
}

/// uv of facing_quad(z0, h, lo, hi) at a point (x, y) of its plane.
glm::vec2 facing_uv(glm::vec2 xy, float h, glm::vec2 lo, glm::vec2 hi)
{
    const float s = (xy.x + h) / (2 * h), t = (h - xy.y) / (2 * h);
    return {lo.x + s * (hi.x - lo.x), lo.y + t * (hi.y - lo.y)};
}

/// A w x h texture whose texel k (row-major) has a colour of its own and alpha[k] (1 without).
Texture texture(int w, int h, Wrap s, Wrap t, bool nearest, const std::vector<float>& alpha = {})
{
    Texture tex;
    tex.width = w;
    tex.height = h;
    tex.wrap_s = s;
    tex.wrap_t = t;
    tex.nearest = nearest;
    for (int k = 0; k < w * h; ++k)
        tex.texels.push_back({0.125f * float(k + 1), 0.0625f * float(k % 3), 1.0f - 0.0625f * float(k), alpha.empty() ? 1.0f : alpha[std::size_t(k)]});
    return tex;
}

/// The texel index along an axis of n texels that nearest sampling of
/// coordinate c (in texels: uv * n) reads, by the glTF definition of mode.
int texel_index(double c, int n, Wrap mode)
{
    const long long k = (long long)std::floor(c);
    if (mode == Wrap::ClampToEdge) return int(std::clamp<long long>(k, 0, n - 1));
    if (mode == Wrap::Repeat) return int(((k % n) + n) % n);
    const long long m = ((k % (2 * n)) + 2 * n) % (2 * n);
    return int(m < n ? m : 2 * n - 1 - m);
}

/// True when c (in texels) lies within 1e-3 of a texel edge: pixel centres
/// there are skipped (float rounding may pick either side).
bool near_edge(double c) { return std::fabs(c - std::round(c)) < 1e-3; }

/// A scene of meshes and materials seen by a camera at (0, 0, distance)
/// looking down -z.
Scene make_scene(std::vector<TriangleMesh> meshes, std::vector<Material> materials, std::vector<Texture> textures,
                 float distance = 3.0f, float yfov = 0.8f)
{
    Scene s;
    s.source = "in-memory";
    s.meshes = std::move(meshes);
    s.materials = std::move(materials);
    s.textures = std::move(textures);
    Camera cam;
    cam.name = "front";
    cam.camera_to_world = glm::translate(glm::mat4(1.0f), {0, 0, distance});
    cam.yfov = yfov;
    s.cameras.push_back(cam);
    Box b{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    for (const TriangleMesh& m : s.meshes)
        for (const glm::vec3& v : m.positions)
            for (int a = 0; a < 3; ++a) {
                b.lo[a] = std::min(b.lo[a], v[a]);
                b.hi[a] = std::max(b.hi[a], v[a]);
            }
    s.bounds = b;
    return s;
}

struct RenderOptions {
    int spp = 1;
    bool jitter = false;  // every sample through the pixel centre
    int max_depth = 0;
    unsigned threads = 0;
    std::uint64_t seed = 7;
};

RenderImage render_scene(std::shared_ptr<const PreparedScene> scene, const RenderOptions& o = {})
{
    RenderJob job;
    job.scene = std::move(scene);
    job.frame.width = job.frame.height = kSize;
    job.frame.spp = o.spp;
    job.frame.jitter = o.jitter;
    job.frame.seed = o.seed;
    job.integrator.max_depth = o.max_depth;
    job.threads = o.threads;
    job.lookups.lights = "brute";
    job.lookups.options.backend = Backend::Cpu;
    return render(job).image;
}

RenderImage render_scene(Scene scene, const RenderOptions& o = {})
{
    return render_scene(std::make_shared<const PreparedScene>(std::move(scene)), o);
}

glm::vec3 albedo(const RenderImage& img, int x, int y)
{
    const std::size_t i = (std::size_t(y) * std::size_t(kSize) + std::size_t(x)) * 3;
    return {img.albedo[i], img.albedo[i + 1], img.albedo[i + 2]};
}

/// Calls fn(x, y, xy) for every pixel centre whose ray meets the plane z = z0 at xy with |x|, |y| <= h.
template <class Fn>
void for_each_quad_pixel(const Scene& scene, float z0, float h, Fn&& fn)
{
    const PerspectiveCamera cam(scene.cameras[0], kSize, kSize);
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
            const Ray r = cam.generate(float(x) + 0.5f, float(y) + 0.5f);
            const float t = (z0 - r.origin.z) / r.direction.z;
            const glm::vec2 xy(r.origin.x + t * r.direction.x, r.origin.y + t * r.direction.y);
            if (std::fabs(xy.x) <= h && std::fabs(xy.y) <= h) fn(x, y, xy);
        }
}

// --- wrap modes --------------------------------------------------------------

TEST(Texture, WrapModesOnTheirOwn)
{
    // A 3 x 1 texture: texels 0, 1, 2 along u. Nearest.
    const auto colour = [](const Texture& t, int k) { return t.texels[std::size_t(k)]; };
    const Texture mirror = texture(3, 1, Wrap::MirroredRepeat, Wrap::Repeat, true);
    EXPECT_EQ(mirror.sample({-0.1f, 0.5f}), colour(mirror, 0));  // [-1, 0) mirrors [0, 1)
    EXPECT_EQ(mirror.sample({-0.9f, 0.5f}), colour(mirror, 2));
    EXPECT_EQ(mirror.sample({1.1f, 0.5f}), colour(mirror, 2));   // [1, 2) runs backwards
    EXPECT_EQ(mirror.sample({1.9f, 0.5f}), colour(mirror, 0));
    EXPECT_EQ(mirror.sample({2.1f, 0.5f}), colour(mirror, 0));   // [2, 3) forwards again
    const Texture repeat = texture(3, 1, Wrap::Repeat, Wrap::Repeat, true);
    EXPECT_EQ(repeat.sample({1.1f, 0.5f}), colour(repeat, 0));
    EXPECT_EQ(repeat.sample({-0.1f, 0.5f}), colour(repeat, 2));
    const Texture clamp = texture(3, 1, Wrap::ClampToEdge, Wrap::Repeat, true);
    EXPECT_EQ(clamp.sample({1.1f, 0.5f}), colour(clamp, 2));
    EXPECT_EQ(clamp.sample({-7.0f, 0.5f}), colour(clamp, 0));
    // Huge and negative uvs stay exact: 2^40 * 3 texels is a whole number of periods.
    const float big = 0x1p40f;
    for (const Texture* t : {&mirror, &repeat}) {
        EXPECT_EQ(t->sample({big, 0.5f}), colour(*t, 0));
        EXPECT_EQ(t->sample({-big, 0.5f}), colour(*t, 0));
    }
    EXPECT_EQ(clamp.sample({big, 0.5f}), colour(clamp, 2));
    EXPECT_EQ(clamp.sample({-big, 0.5f}), colour(clamp, 0));
    EXPECT_EQ(clamp.sample({1024.2f, 0.5f}), colour(clamp, 2));  // past 1024 periods still clamps to the edge
    EXPECT_EQ(mirror.sample({NAN, 0.5f}), colour(mirror, 0));
    // Bilinear at u = 1 (between texel 2 and its right neighbour): the mirror
    // repeats texel 2, repeat blends in texel 0, clamp stays on texel 2.
    Texture mb = mirror, rb = repeat, cb = clamp;
    mb.nearest = rb.nearest = cb.nearest = false;
    EXPECT_EQ(mb.sample({1.0f, 0.5f}), colour(mb, 2));
    EXPECT_EQ(rb.sample({1.0f, 0.5f}), 0.5f * (colour(rb, 2) + colour(rb, 0)));
    EXPECT_EQ(cb.sample({1.0f, 0.5f}), colour(cb, 2));
    EXPECT_EQ(mb.sample({-1.0f / 6.0f, 0.5f}), colour(mb, 0));  // the centre of the mirrored texel 0
}

TEST(Texture, WrapModesPerAxisOnAQuad)
{
    // uv from -1.3 to 2.6 across a quad that fills the frame: every pixel
    // centre's albedo is exactly the texel the wrap modes name.
    const glm::vec2 lo(-1.3f, -1.1f), hi(2.6f, 2.2f);
    const Wrap cases[][2] = {{Wrap::MirroredRepeat, Wrap::MirroredRepeat}, {Wrap::Repeat, Wrap::ClampToEdge}, {Wrap::ClampToEdge, Wrap::MirroredRepeat}};
    for (const auto& c : cases) {
        Material m;
        m.base_color_texture.texture = 0;
        Scene s = make_scene({facing_quad(0, 1, 0, lo, hi)}, {m}, {texture(3, 2, c[0], c[1], true)}, 2.0f);
        const Texture tex = s.textures[0];
        const Scene copy = s;
        const RenderImage img = render_scene(std::move(s));
        int checked = 0;
        for_each_quad_pixel(copy, 0, 1, [&](int x, int y, glm::vec2 xy) {
            const glm::vec2 uv = facing_uv(xy, 1, lo, hi);
            const double cu = double(uv.x) * 3, cv = double(uv.y) * 2;
            if (near_edge(cu) || near_edge(cv)) return;
            const int k = texel_index(cv, 2, c[1]) * 3 + texel_index(cu, 3, c[0]);
            EXPECT_EQ(albedo(img, x, y), glm::vec3(tex.texels[std::size_t(k)])) << "pixel " << x << "," << y;
            ++checked;
        });
        EXPECT_GT(checked, kSize * kSize / 2);
    }
}

// --- texCoord and KHR_texture_transform -----------------------------------------

TEST(TextureTransform, MatrixIsTranslateRotateScale)
{
    TextureTransform t;
    t.offset = {0.25f, 0.5f};
    t.rotation = kPi / 2;
    t.scale = {2.0f, 3.0f};
    // (1, 0) scaled to (2, 0), rotated to (0, -2) (u' = c u + s v, v' = -s u + c v), moved.
    const glm::vec3 a = t.matrix() * glm::vec3(1, 0, 1);
    EXPECT_NEAR(a.x, 0.25f, 1e-6f);
    EXPECT_NEAR(a.y, -1.5f, 1e-6f);
    EXPECT_EQ(a.z, 1.0f);
    const glm::vec3 b = t.matrix() * glm::vec3(0, 1, 1);  // (0, 3) -> (3, 0) -> (3.25, 0.5)
    EXPECT_NEAR(b.x, 3.25f, 1e-6f);
    EXPECT_NEAR(b.y, 0.5f, 1e-6f);
}

TEST(TextureTransform, OffsetRotationScaleAndTexCoordOneMoveTheTexels)
{
    // A 2 x 2 checker (repeat, nearest) on a quad; the transform moves it by
    // a known amount; texCoord 1 reads the second UV set (TEXCOORD_0 is
    // all zeros there, so reading it would give one texel everywhere).
    struct Case {
        const char* what;
        TextureTransform t;
        int tex_coord;
    };
    TextureTransform offset, rotated, scaled;
    offset.offset = {0.5f, 0.25f};
    rotated.rotation = 0.6f;
    rotated.offset = {0.1f, 0.0f};
    scaled.scale = {3.0f, -2.0f};
    const Case cases[] = {{"offset", offset, 0}, {"rotation", rotated, 0}, {"scale", scaled, 0}, {"texCoord 1", offset, 1}};
    const glm::vec2 lo(0, 0), hi(1, 1);
    for (const Case& c : cases) {
        Material m;
        m.base_color_texture.texture = 0;
        m.base_color_texture.tex_coord = c.tex_coord;
        m.base_color_texture.has_transform = true;
        m.base_color_texture.transform = c.t.matrix();
        TriangleMesh q = facing_quad(0, 1, 0, lo, hi);
        if (c.tex_coord == 1) {
            q.uvs1 = q.uvs;
            q.uvs.assign(4, glm::vec2(0.0f));
        }
        Scene s = make_scene({q}, {m}, {texture(2, 2, Wrap::Repeat, Wrap::Repeat, true)}, 2.0f);
        const Scene copy = s;
        const RenderImage img = render_scene(std::move(s));
        const double cr = std::cos(double(c.t.rotation)), sr = std::sin(double(c.t.rotation));
        int checked = 0, moved = 0;
        for_each_quad_pixel(copy, 0, 1, [&](int x, int y, glm::vec2 xy) {
            const glm::vec2 uv = facing_uv(xy, 1, lo, hi);
            const double su = double(c.t.scale.x) * uv.x, sv = double(c.t.scale.y) * uv.y;
            const double u = cr * su + sr * sv + c.t.offset.x, v = -sr * su + cr * sv + c.t.offset.y;
            if (near_edge(u * 2) || near_edge(v * 2) || near_edge(uv.x * 2.0) || near_edge(uv.y * 2.0)) return;
            const int k = texel_index(v * 2, 2, Wrap::Repeat) * 2 + texel_index(u * 2, 2, Wrap::Repeat);
            const int plain = texel_index(uv.y * 2.0, 2, Wrap::Repeat) * 2 + texel_index(uv.x * 2.0, 2, Wrap::Repeat);
            EXPECT_EQ(albedo(img, x, y), glm::vec3(copy.textures[0].texels[std::size_t(k)])) << c.what << " pixel " << x << "," << y;
            ++checked;
            moved += k != plain ? 1 : 0;
        });
        EXPECT_GT(checked, kSize * kSize / 3) << c.what;
        EXPECT_GT(moved, checked / 4) << c.what << ": the transform must move texels";
    }
}

// --- COLOR_0 -------------------------------------------------------------------------

TEST(VertexColor, Color0TintsTheBaseColour)
{
    Material m;
    m.base_color = {0.5f, 1.0f, 0.75f, 1.0f};
    m.base_color_texture.texture = 0;
    TriangleMesh q = facing_quad(0, 1, 0);
    q.colors.assign(4, glm::vec4(0.5f, 0.25f, 1.0f, 1.0f));
    Scene s = make_scene({q}, {m}, {texture(1, 1, Wrap::Repeat, Wrap::Repeat, true)}, 2.0f);
    const glm::vec3 texel(s.textures[0].texels[0]);
    const Scene copy = s;
    const RenderImage img = render_scene(std::move(s));
    int checked = 0;
    for_each_quad_pixel(copy, 0, 0.95f, [&](int x, int y, glm::vec2) {
        // COLOR_0 is interpolated from the corners: exact up to rounding.
        const glm::vec3 want = glm::vec3(0.5f, 1.0f, 0.75f) * glm::vec3(0.5f, 0.25f, 1.0f) * texel, got = albedo(img, x, y);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1e-6f) << x << "," << y;
        ++checked;
    });
    EXPECT_GT(checked, 100);
}

// --- alpha: MASK, BLEND, doubleSided ---------------------------------------------

constexpr glm::vec3 kBackdrop{0.0f, 0.0f, 1.0f};

/// Material 0: the alpha-tested surface; material 1: a blue opaque backdrop.
std::vector<Material> alpha_materials(AlphaMode mode, float alpha, bool textured)
{
    Material front;
    front.alpha_mode = mode;
    front.base_color = {1.0f, 1.0f, 1.0f, alpha};
    if (textured) front.base_color_texture.texture = 0;
    Material back;
    back.base_color = glm::vec4(kBackdrop, 1.0f);
    return {front, back};
}

/// The 4 x 4 mask texture: 6 texels of alpha 0.9, 10 of 0.2.
std::vector<float> mask_alpha()
{
    std::vector<float> a(16, 0.2f);
    for (int k : {0, 3, 5, 6, 10, 15}) a[std::size_t(k)] = 0.9f;
    return a;
}

TEST(Alpha, MaskCoversExactlyItsOpaqueTexels)
{
    // A masked quad at z = 0.5 over a backdrop: each pixel centre shows the
    // quad exactly where its texel's alpha >= 0.5, else the backdrop.
    const std::vector<float> alpha = mask_alpha();
    Scene s = make_scene({facing_quad(0.5f, 1, 0), facing_quad(0, 4, 1)}, alpha_materials(AlphaMode::Mask, 1.0f, true),
                         {texture(4, 4, Wrap::Repeat, Wrap::Repeat, true, alpha)});
    const Scene copy = s;
    auto prepared = std::make_shared<const PreparedScene>(std::move(s));
    EXPECT_EQ(prepared->geometry().alpha_tested_geometries(), 1u);
    const RenderImage img = render_scene(prepared);
    int inside = 0, covered = 0;
    for_each_quad_pixel(copy, 0.5f, 1, [&](int x, int y, glm::vec2 xy) {
        const glm::vec2 uv = facing_uv(xy, 1, {0, 0}, {1, 1});
        if (near_edge(uv.x * 4.0) || near_edge(uv.y * 4.0) || std::fabs(xy.x) > 0.99f || std::fabs(xy.y) > 0.99f) return;
        const int k = texel_index(uv.y * 4.0, 4, Wrap::Repeat) * 4 + texel_index(uv.x * 4.0, 4, Wrap::Repeat);
        const bool opaque = alpha[std::size_t(k)] >= 0.5f;
        EXPECT_EQ(albedo(img, x, y), opaque ? glm::vec3(copy.textures[0].texels[std::size_t(k)]) : kBackdrop) << x << "," << y;
        ++inside;
        covered += opaque ? 1 : 0;
    });
    ASSERT_GT(inside, 200);
    EXPECT_NEAR(double(covered) / inside, 6.0 / 16.0, 0.04);  // pixel centres sample the texels evenly
    // Every pixel hit something: the backdrop fills the frame.
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) EXPECT_EQ(img.rgba[(std::size_t(y) * kSize + std::size_t(x)) * 4 + 3], 1.0f);
}

TEST(Alpha, MaskAlphaIsFactorTimesTextureTimesColor0)
{
    // Texture alpha 1 everywhere: the factor's alpha or COLOR_0's alone
    // decides; 0.9 * 0.6 = 0.54 passes the cutoff 0.5, 0.9 * 0.5 does not.
    const auto covered = [](float factor, float color_alpha, float cutoff) {
        std::vector<Material> mats = alpha_materials(AlphaMode::Mask, factor, true);
        mats[0].alpha_cutoff = cutoff;
        TriangleMesh q = facing_quad(0.5f, 4, 0);
        q.colors.assign(4, glm::vec4(1.0f, 1.0f, 1.0f, color_alpha));
        Scene s = make_scene({q, facing_quad(0, 5, 1)}, mats, {texture(1, 1, Wrap::Repeat, Wrap::Repeat, true)});
        const RenderImage img = render_scene(std::move(s));
        int n = 0;
        for (int y = 0; y < kSize; ++y)
            for (int x = 0; x < kSize; ++x) n += albedo(img, x, y) != kBackdrop ? 1 : 0;
        return n;
    };
    EXPECT_EQ(covered(0.9f, 0.6f, 0.5f), kSize * kSize);
    EXPECT_EQ(covered(0.9f, 0.5f, 0.5f), 0);
    EXPECT_EQ(covered(0.4f, 1.0f, 0.5f), 0);
    EXPECT_EQ(covered(0.4f, 1.0f, 0.25f), kSize * kSize);
    EXPECT_EQ(covered(0.5f, 1.0f, 0.5f), kSize * kSize);  // alpha == cutoff is opaque
}

TEST(Alpha, BlendLetsThroughOneMinusAlphaDeterministically)
{
    // A BLEND quad of alpha a filling the frame over a backdrop: at one
    // sample per pixel centre, the backdrop shows in a fraction 1 - a of the
    // pixels (each pixel's ray decides on its own, by its key).
    for (float a : {0.5f, 0.25f}) {
        Scene s = make_scene({facing_quad(0.5f, 4, 0), facing_quad(0, 5, 1)}, alpha_materials(AlphaMode::Blend, a, false), {});
        const RenderImage img = render_scene(std::move(s));
        int back = 0;
        for (int y = 0; y < kSize; ++y)
            for (int x = 0; x < kSize; ++x) back += albedo(img, x, y) == kBackdrop ? 1 : 0;
        // 2304 pixels: the binomial's standard deviation is <= 0.0105.
        EXPECT_NEAR(double(back) / (kSize * kSize), 1.0 - a, 0.045) << "alpha " << a;
    }
    // Lit, bounced, jittered and many samples: any thread count gives the same
    // image bit for bit, and so does a second run.
    std::vector<Material> mats = alpha_materials(AlphaMode::Blend, 0.5f, false);
    mats[1].base_color = {0.8f, 0.8f, 0.8f, 1.0f};
    Scene s = make_scene({facing_quad(0.5f, 1, 0), facing_quad(0, 5, 1)}, mats, {});
    PunctualLight l;
    l.position = {0.3f, 0.2f, 2.0f};
    l.intensity = glm::vec3(4.0f);
    l.range = 20.0f;
    s.lights.push_back(l);
    auto prepared = std::make_shared<const PreparedScene>(std::move(s));
    RenderOptions o;
    o.spp = 8;
    o.jitter = true;
    o.max_depth = 3;
    o.threads = 1;
    const RenderImage one = render_scene(prepared, o);
    o.threads = 4;
    const RenderImage four = render_scene(prepared, o);
    expect_same_image(one, four, "1 vs 4 threads");
    expect_same_image(four, render_scene(prepared, o), "a second run");
    o.seed = 8;
    EXPECT_NE(render_scene(prepared, o).rgba, four.rgba) << "another seed decides afresh";
}

TEST(Alpha, BatchedShadowRaysAnswerAsRaysOneByOne)
{
    // A BLEND quad (alpha 0.5, decided by each ray's key), a one-sided MASK
    // quad with holes and an opaque backdrop; rays from points in front of
    // them to points behind, traced in batches of 1 to 40 (single rays,
    // packets of 4, 8 and 16, and their remainders): every batch answers as
    // SceneGeometry::occluded does ray by ray, each ray by its own key.
    std::vector<Material> mats = alpha_materials(AlphaMode::Blend, 0.5f, false);
    Material mask = alpha_materials(AlphaMode::Mask, 1.0f, true)[0];
    mask.double_sided = false;
    mats.push_back(mask);
    TriangleMesh masked = facing_quad(0.25f, 1, 2);
    masked.positions = {{-1, 0, 0.25f}, {1, 0, 0.25f}, {1, 2, 0.25f}, {-1, 2, 0.25f}};
    Scene s = make_scene({facing_quad(0.5f, 1, 0), facing_quad(-1, 1.5f, 1), masked}, mats,
                         {texture(4, 4, Wrap::Repeat, Wrap::Repeat, true, mask_alpha())});
    const auto prepared = std::make_shared<const PreparedScene>(std::move(s));
    const SceneGeometry& g = prepared->geometry();
    ASSERT_EQ(g.alpha_tested_geometries(), 2u);
    Rng rng(11, 0, 0, 0);
    const auto point = [&](float z0, float z1) {
        return glm::vec3(3.0f * rng.uniform() - 1.5f, 3.0f * rng.uniform() - 1.5f, z0 + (z1 - z0) * rng.uniform());
    };
    std::size_t rays = 0, blocked = 0;
    std::vector<SceneGeometry::ShadowRay> batch;
    std::vector<std::uint8_t> answers;
    for (std::size_t n = 1; n <= 40; ++n)
        for (int repeat = 0; repeat < 8; ++repeat) {
            batch.clear();
            for (std::size_t i = 0; i < n; ++i) {
                // Odd repeats start between the backdrop and the mask and
                // meet the mask's back; every third ray shares the previous one's target.
                const bool back = repeat % 2 == 1;
                const glm::vec3 o = back ? point(-0.5f, 0.2f) : point(1.0f, 2.0f);
                const glm::vec3 target = i % 3 == 2 ? batch[i - 1].origin + batch[i - 1].d : back ? point(0.3f, 2.0f) : point(-2.0f, 2.0f);
                batch.push_back({o, target - o, 1.0f - 1e-4f, rng.ray_key(i)});
            }
            answers.assign(n, 2);
            g.occluded(batch, answers.data());
            for (std::size_t i = 0; i < n; ++i) {
                const SceneGeometry::ShadowRay& r = batch[i];
                ASSERT_EQ(bool(answers[i]), g.occluded(r.origin, r.d, r.tfar, r.key)) << "batch of " << n << ", ray " << i;
                ASSERT_LE(answers[i], 1u);
                blocked += answers[i];
                ++rays;
            }
        }
    // Neither answer is rare, so both were compared often.
    EXPECT_GT(blocked, rays / 5);
    EXPECT_LT(blocked, rays * 4 / 5);
    // Keys matter: one ray through the BLEND quad alone, under 64 keys in one
    // batch, is blocked under some and not others, as one by one.
    batch.clear();
    for (std::uint64_t k = 0; k < 64; ++k) batch.push_back({{0.1f, -0.5f, 2.0f}, {0.0f, 0.0f, -2.0f}, 1.0f, rng.ray_key(k + 100)});  // ends at z = 0
    answers.assign(batch.size(), 2);
    g.occluded(batch, answers.data());
    std::size_t through = 0;
    for (std::size_t i = 0; i < batch.size(); ++i) {
        EXPECT_EQ(bool(answers[i]), g.occluded(batch[i].origin, batch[i].d, batch[i].tfar, batch[i].key));
        through += answers[i] ? 0 : 1;
    }
    EXPECT_GT(through, 10u);
    EXPECT_LT(through, 54u);
}

TEST(Alpha, ShadowsPassThroughMaskHoles)
{
    // A floor y = 0 under a masked card at y = 2 (|x|, |z| <= 1) and a light
    // at (0, 4, 0); the camera stays below the card, at y = 1. A floor point is in
    // shadow exactly when its shadow ray crosses the card (at the midpoint)
    // on an opaque texel: 0 there, elsewhere exactly the card-less image.
    const std::vector<float> alpha = mask_alpha();
    const auto build = [&](bool with_card) {
        std::vector<Material> mats = alpha_materials(AlphaMode::Mask, 1.0f, true);
        mats[0].double_sided = true;  // the shadow rays meet the card's underside
        mats[1].base_color = {0.5f, 0.5f, 0.5f, 1.0f};
        mats[1].metallic = 0.0f;
        mats[1].specular = 0.0f;
        const glm::vec3 fp[4] = {{-6, 0, 6}, {6, 0, 6}, {6, 0, -6}, {-6, 0, -6}};
        const glm::vec2 fuv[4] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
        std::vector<TriangleMesh> meshes{quad(fp, fuv, 1)};
        const glm::vec3 cp[4] = {{-1, 2, 1}, {1, 2, 1}, {1, 2, -1}, {-1, 2, -1}};
        const glm::vec2 cuv[4] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};  // u = (x + 1) / 2, v = (z + 1) / 2
        if (with_card) meshes.push_back(quad(cp, cuv, 0));
        Scene s = make_scene(std::move(meshes), mats, {texture(4, 4, Wrap::Repeat, Wrap::Repeat, true, alpha)});
        // Looking straight down from under the card: pixel centres fall evenly on the floor,
        // and so do their shadow rays on the card (both planes are parallel).
        s.cameras[0].camera_to_world = glm::inverse(glm::lookAt(glm::vec3(0, 1, 0), glm::vec3(0, 0, 0), glm::vec3(0, 0, -1)));
        s.cameras[0].yfov = 2.0f * std::atan(2.2f);
        PunctualLight l;
        l.position = {0, 4, 0};
        l.intensity = glm::vec3(20.0f);
        l.range = 50.0f;
        s.lights.push_back(l);
        return s;
    };
    const Scene card = build(true);
    const RenderImage lit = render_scene(build(false)), shadowed = render_scene(build(true));
    const PerspectiveCamera cam(card.cameras[0], kSize, kSize);
    int crossing = 0, dark = 0;
    for_each_plane_pixel(cam, kSize, 3.0f, [&](int x, int y, const Ray&, glm::vec3 p) {
        const std::size_t i = (std::size_t(y) * kSize + std::size_t(x)) * 4;
        const glm::vec3 q = 0.5f * (p + glm::vec3(0, 4, 0));
        const double u = (q.x + 1.0) / 2 * 4, v = (q.z + 1.0) / 2 * 4;
        if (std::fabs(std::fabs(q.x) - 1) < 1e-3 || std::fabs(std::fabs(q.z) - 1) < 1e-3 || near_edge(u) || near_edge(v)) return;
        const bool on_card = std::fabs(q.x) < 1 && std::fabs(q.z) < 1;
        const bool blocked = on_card && alpha[std::size_t(texel_index(v, 4, Wrap::Repeat) * 4 + texel_index(u, 4, Wrap::Repeat))] >= 0.5f;
        ASSERT_GT(lit.rgba[i], 0.0f);
        for (int c = 0; c < 3; ++c) EXPECT_EQ(shadowed.rgba[i + std::size_t(c)], blocked ? 0.0f : lit.rgba[i + std::size_t(c)]) << x << "," << y;
        crossing += on_card ? 1 : 0;
        dark += blocked ? 1 : 0;
    });
    ASSERT_GT(crossing, 100);
    EXPECT_NEAR(double(dark) / crossing, 6.0 / 16.0, 0.03);  // the card's shadow has its coverage
}

TEST(Alpha, DoubleSidedFalseCullsTheBackOfAlphaTestedSurfaces)
{
    // A quad at z = 0.5 facing the camera (front) or away from it (back),
    // alpha 1 everywhere, over the backdrop: how much of the frame it covers.
    const auto covered = [](AlphaMode mode, bool double_sided, bool back) {
        std::vector<Material> mats = alpha_materials(mode, 1.0f, false);
        mats[0].double_sided = double_sided;
        Scene s = make_scene({facing_quad(0.5f, 4, 0, {0, 0}, {1, 1}, back), facing_quad(0, 5, 1)}, mats, {});
        const RenderImage img = render_scene(std::move(s));
        int n = 0;
        for (int y = 0; y < kSize; ++y)
            for (int x = 0; x < kSize; ++x) n += albedo(img, x, y) == glm::vec3(1.0f) ? 1 : 0;
        return n;
    };
    constexpr int all = kSize * kSize;
    EXPECT_EQ(covered(AlphaMode::Mask, false, false), all);
    EXPECT_EQ(covered(AlphaMode::Mask, false, true), 0);
    EXPECT_EQ(covered(AlphaMode::Mask, true, true), all);
    EXPECT_EQ(covered(AlphaMode::Blend, false, true), 0);
    // Opaque surfaces stay two-sided whatever doubleSided says (scene.h).
    EXPECT_EQ(covered(AlphaMode::Opaque, false, true), all);
}

TEST(Alpha, OpaqueScenesAttachNoFilter)
{
    Scene s = make_scene({facing_quad(0.5f, 1, 0), facing_quad(0, 4, 1)}, alpha_materials(AlphaMode::Opaque, 0.1f, false), {});
    const PreparedScene prepared(std::move(s));
    EXPECT_EQ(prepared.geometry().alpha_tested_geometries(), 0u);
}

// --- loading ------------------------------------------------------------------------

/// A 2x2 RGBA PNG in dir.
void write_png(const std::filesystem::path& file)
{
    const unsigned char texels[4][4] = {{255, 0, 0, 255}, {0, 255, 0, 128}, {0, 0, 255, 0}, {255, 255, 255, 255}};
    std::string why;
    ASSERT_TRUE(write_test_image(file, 2, 2, 4, PixelFormat::UInt8, texels, &why)) << why;
}

/// A glTF with tex.png as textures[0] (sampler 0) and the given materials
/// (a JSON array) and extra top-level members.
std::string gltf(const std::string& materials, const std::string& extra = "")
{
    return R"({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_texture_transform"],
        "images": [{"uri": "tex.png"}],
        "samplers": [{"magFilter": 9728, "wrapS": 33648, "wrapT": 33071}],
        "textures": [{"source": 0, "sampler": 0}],
        "materials": )" +
           materials + extra + "}";
}

TEST(MaterialLoading, AlphaTexCoordTransformAndWrapModesAreRead)
{
    const auto dir = fresh_dir();
    write_png(dir / "tex.png");
    write_text(dir / "m.gltf", gltf(R"([
        {"alphaMode": "MASK", "alphaCutoff": 0.25, "doubleSided": true,
         "pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1,
            "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.25], "rotation": 0.5, "scale": [2, 3]}}}},
         "normalTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"texCoord": 1}}},
         "emissiveTexture": {"index": 0, "texCoord": 3}},
        {"alphaMode": "BLEND"},
        {}])", R"(, "extensionsRequired": ["KHR_texture_transform"])"));  // a file may require it
    const Scene s = load_scene(dir / "m.gltf");
    ASSERT_GE(s.materials.size(), 3u);
    const Material& m = s.materials[0];
    EXPECT_EQ(m.alpha_mode, AlphaMode::Mask);
    EXPECT_EQ(m.alpha_cutoff, 0.25f);
    EXPECT_TRUE(m.double_sided);
    ASSERT_TRUE(m.base_color_texture.valid());
    EXPECT_EQ(m.base_color_texture.tex_coord, 1);
    EXPECT_TRUE(m.base_color_texture.has_transform);
    TextureTransform t;
    t.offset = {0.5f, 0.25f};
    t.rotation = 0.5f;
    t.scale = {2, 3};
    const glm::vec2 got = m.base_color_texture.uv({9, 9}, {0.3f, 0.7f});  // reads TEXCOORD_1
    const glm::vec3 want = t.matrix() * glm::vec3(0.3f, 0.7f, 1.0f);
    EXPECT_NEAR(got.x, want.x, 1e-6f);
    EXPECT_NEAR(got.y, want.y, 1e-6f);
    EXPECT_EQ(m.normal_texture.tex_coord, 1) << "the transform's texCoord overrides";
    EXPECT_EQ(m.emissive_texture.tex_coord, 0) << "texCoord 3 reads TEXCOORD_0";
    EXPECT_FALSE(m.emissive_texture.has_transform);
    bool warned = false;
    for (const std::string& w : s.warnings) warned |= w.find("materials[0].emissiveTexture: texCoord 3") != std::string::npos;
    EXPECT_TRUE(warned);
    for (const std::string& w : s.warnings) EXPECT_EQ(w.find("KHR_texture_transform is not implemented"), std::string::npos) << w;
    EXPECT_EQ(s.materials[1].alpha_mode, AlphaMode::Blend);
    EXPECT_EQ(s.materials[2].alpha_mode, AlphaMode::Opaque);
    EXPECT_EQ(s.materials[2].alpha_cutoff, 0.5f);
    EXPECT_FALSE(s.materials[2].double_sided);
    const Texture& tex = s.textures[std::size_t(m.base_color_texture.texture)];
    EXPECT_EQ(tex.wrap_s, Wrap::MirroredRepeat);
    EXPECT_EQ(tex.wrap_t, Wrap::ClampToEdge);
    EXPECT_TRUE(tex.nearest);
    EXPECT_NEAR(tex.texels[1].a, 128.0f / 255.0f, 1e-6f);  // alpha read linear
}

TEST(MaterialLoading, DecalTextureTransformAppliesToTheDecalUv)
{
    const auto dir = fresh_dir();
    write_png(dir / "tex.png");
    const std::string decal = R"(, "extensionsUsed": ["HBIG_decal", "KHR_texture_transform"],
        "nodes": [{"extensions": {"HBIG_decal": {"baseColorTexture": {"index": 0,
                     "extensions": {"KHR_texture_transform": {"offset": [0.5, 0]}}}}}},
                  {"extensions": {"HBIG_decal": {"baseColorTexture": {"index": 0,
                     "extensions": {"KHR_texture_transform": {"scale": "big"}}}}}}],
        "scenes": [{"nodes": [0, 1]}])";
    std::string json = gltf("[]", decal);
    json.replace(json.find(R"("extensionsUsed": ["KHR_texture_transform"],)"), 44, "");
    write_text(dir / "d.gltf", json);
    const Scene s = load_scene(dir / "d.gltf");
    ASSERT_EQ(s.decals.size(), 1u) << "the malformed one is skipped";
    EXPECT_TRUE(s.decals[0].has_uv_transform);
    const glm::vec3 uv = s.decals[0].uv_transform * glm::vec3(0.25f, 0.5f, 1.0f);
    EXPECT_EQ(uv.x, 0.75f);
    EXPECT_EQ(uv.y, 0.5f);
    bool warned = false;
    for (const std::string& w : s.warnings) warned |= w.find("nodes[1]") != std::string::npos && w.find("KHR_texture_transform.scale") != std::string::npos;
    EXPECT_TRUE(warned);
}

TEST(MaterialLoading, MalformedFieldsAreRefusedNamingThePath)
{
    const auto dir = fresh_dir();
    write_png(dir / "tex.png");
    const auto transform = [](const std::string& body) {
        return R"([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": )" + body + "}}}}]";
    };
    const std::string tt = "materials[0].pbrMetallicRoughness.baseColorTexture.extensions.KHR_texture_transform";
    const std::pair<std::string, std::string> cases[] = {
        {R"([{"alphaCutoff": -0.5}])", "materials[0].alphaCutoff"},
        {R"([{"alphaCutoff": "half"}])", "materials[0].alphaCutoff"},
        {R"([{}, {"alphaMode": "CLEAR"}])", "materials[1].alphaMode"},
        {R"([{"alphaMode": 1}])", "materials[0].alphaMode"},
        {R"([{"doubleSided": "yes"}])", "materials[0].doubleSided"},
        {R"([{"normalTexture": {"index": 0, "texCoord": 1.5}}])", "materials[0].normalTexture.texCoord"},
        {transform(R"({"offset": "up"})"), tt + ".offset"},
        {transform(R"({"offset": [1, 2, 3]})"), tt + ".offset"},
        {transform(R"({"scale": [1, "2"]})"), tt + ".scale"},
        {transform(R"({"rotation": [1]})"), tt + ".rotation"},
        {transform(R"({"texCoord": -1})"), tt + ".texCoord"},
        {transform(R"({"texCoord": 0.5})"), tt + ".texCoord"},
        {transform(R"([1])"), tt},
    };
    for (const auto& [materials, path] : cases) {
        write_text(dir / "bad.gltf", gltf(materials));
        try {
            load_scene(dir / "bad.gltf");
            ADD_FAILURE() << "accepted: " << materials;
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find(": " + path + ": "), std::string::npos) << e.what();
        }
    }
}

/// Marks material i of the builder's model KHR_materials_unlit.
void make_unlit(GltfBuilder& g, int material)
{
    g.model().materials[std::size_t(material)].extensions["KHR_materials_unlit"] = tinygltf::Value(tinygltf::Value::Object());
    std::vector<std::string>& used = g.model().extensionsUsed;
    if (std::find(used.begin(), used.end(), "KHR_materials_unlit") == used.end()) used.push_back("KHR_materials_unlit");
}

TEST(Unlit, TheCameraSeesTheBaseColourAsIsWhateverTheLights)
{
    // The lit plane's 60 lights, and the plane unlit: every pixel is its base
    // colour exactly, directly and with bounces, with or without light.
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder plane;
    plane.add_quad({-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, {-20, 0, -20});
    const int m = g.add_material({"flat", {0.2f, 0.5f, 0.8f, 1.0f}, 0.0f, 0.3f, {}});
    make_unlit(g, m);
    g.add_mesh("plane", plane, m);
    g.add_camera("top", {0.0f, 14.0f, 6.0f}, {0.0f, 0.0f, 0.0f}, 0.8f, 1.0f);
    for (int i = 0; i < 60; ++i) g.add_point_light("l" + std::to_string(i), {float(i % 8) - 4.0f, 1.0f, float(i / 8) - 4.0f}, {1, 1, 1}, 3.0f);
    write_gltf_model(g.model(), dir / "unlit.glb");
    const Scene scene = load_scene(dir / "unlit.glb");
    ASSERT_TRUE(scene.materials[0].unlit);
    for (const int depth : {0, 3}) {
        RenderRequest r = plane_request();
        r.frame.spp = 4;
        r.frame.jitter = true;
        r.integrator.max_depth = depth;
        const RenderImage img = render_file(dir / "unlit.glb", r);
        for (std::size_t p = 0; p < img.rgba.size() / 4; ++p) {
            ASSERT_EQ(img.rgba[p * 4 + 0], 0.2f) << "pixel " << p << ", depth " << depth;
            ASSERT_EQ(img.rgba[p * 4 + 1], 0.5f) << "pixel " << p << ", depth " << depth;
            ASSERT_EQ(img.rgba[p * 4 + 2], 0.8f) << "pixel " << p << ", depth " << depth;
        }
    }
}

TEST(Unlit, AnUnlitSurfaceLightsNothingElseUnlessItIsEmissive)
{
    // A grey floor under a white panel; the camera between them sees only
    // the floor. Unlit, the panel lights nothing: the floor is black. Unlit
    // and emissive, it lights the floor exactly as a black, non-reflecting
    // panel with the same emission does.
    const auto scene = [](const std::filesystem::path& file, bool unlit, glm::vec3 base, glm::vec3 emissive) {
        GltfBuilder g;
        MeshBuilder floor, panel;
        floor.add_quad({-5, 0, 5}, {5, 0, 5}, {5, 0, -5}, {-5, 0, -5});
        panel.add_quad({-5, 2, -5}, {5, 2, -5}, {5, 2, 5}, {-5, 2, 5});
        MaterialDesc grey{"grey", {0.5f, 0.5f, 0.5f, 1.0f}, 0.0f, 1.0f, {}};
        grey.specular = 0.0f;
        g.add_mesh("floor", floor, g.add_material(grey));
        MaterialDesc p{"panel", glm::vec4(base, 1.0f), 0.0f, 1.0f, emissive};
        p.specular = 0.0f;
        const int pm = g.add_material(p);
        if (unlit) make_unlit(g, pm);
        g.add_mesh("panel", panel, pm);
        g.add_camera("down", {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, -0.01f}, 0.6f, 1.0f);
        write_gltf_model(g.model(), file);
    };
    const auto dir = fresh_dir();
    RenderRequest r = plane_request();
    r.frame.spp = 16;
    r.integrator.max_depth = 2;
    scene(dir / "unlit.glb", true, {1, 1, 1}, {0, 0, 0});
    const RenderImage dark = render_file(dir / "unlit.glb", r);
    for (std::size_t p = 0; p < dark.rgba.size() / 4; ++p)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(dark.rgba[p * 4 + std::size_t(c)], 0.0f) << "pixel " << p;
    scene(dir / "glowing.glb", true, {1, 1, 1}, {0.7f, 0.4f, 0.2f});
    scene(dir / "black.glb", false, {0, 0, 0}, {0.7f, 0.4f, 0.2f});
    const RenderImage glowing = render_file(dir / "glowing.glb", r), black = render_file(dir / "black.glb", r);
    EXPECT_GT(mean_red(glowing), 0.05);
    EXPECT_EQ(glowing.rgba, black.rgba);
}

TEST(Unlit, TheExtensionIsAnObjectAndReadsWithoutAWarning)
{
    const auto dir = fresh_dir();
    GltfBuilder g;
    MeshBuilder quad;
    quad.add_quad({-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1});
    const int m = g.add_material({"flat", {1, 1, 1, 1}, 0.0f, 1.0f, {}});
    make_unlit(g, m);
    g.add_mesh("q", quad, m);
    write_gltf_model(g.model(), dir / "ok.gltf");
    const Scene s = load_scene(dir / "ok.gltf");
    EXPECT_TRUE(s.materials[0].unlit);
    for (const std::string& w : s.warnings) EXPECT_EQ(w.find("unlit"), std::string::npos) << w;
    std::string text;
    {
        std::ifstream in(dir / "ok.gltf");
        text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    // The material's extension object (not its name in extensionsUsed) made a number.
    const std::string key = "\"KHR_materials_unlit\": {}";
    const auto at = text.find(key);
    ASSERT_NE(at, std::string::npos) << text;
    std::string bad = text;
    bad.replace(at, key.size(), "\"KHR_materials_unlit\": 7");
    write_text(dir / "bad.gltf", bad);
    std::string err;
    EXPECT_EQ(run_hbig("render " + (dir / "bad.gltf").string() + " -o " + (dir / "x.exr").string() + " --res 8x8 --spp 1 --quiet", &err), 2);
    EXPECT_NE(err.find("KHR_materials_unlit"), std::string::npos) << err;
}

}  // namespace
}  // namespace hbig::test
