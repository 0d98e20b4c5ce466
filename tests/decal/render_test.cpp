// Decals in rendered images: one decal on a plane against the closed form
// (inside, outside, texture orientation, surfaces facing away), blend order,
// the Decals AOV and `hbig render --decals` (DESIGN.md §6, §7).
#include "decal_util.h"
#include "lookup/registry.h"

#include "output/exr_output.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace hbig::test {
namespace {

constexpr int kSize = 48;

std::filesystem::path write_scene(const std::filesystem::path& dir, const tinygltf::Model& m, const char* name = "s.glb")
{
    write_gltf_model(m, dir / name);
    return dir / name;
}

/// Local (x, y) of world point p for plane_decal(cx, cz, s): x right, y = -z.
glm::vec2 local_xy(glm::vec3 p, float cx, float cz, float s) { return {(p.x - cx) / s, -(p.z - cz) / s}; }

/// True when v is within eps of a cut (the box edge or the texel boundary):
/// such pixels are skipped, the closed form cannot say which side float rounding takes.
bool near_cut(glm::vec2 l, float eps = 0.02f)
{
    for (int a = 0; a < 2; ++a)
        if (std::fabs(std::fabs(l[a]) - 1.0f) < eps || std::fabs(l[a]) < eps) return true;
    return false;
}

TEST(DecalPlane, InsideTakesTheTextureOrientedOutsideKeepsTheSurface)
{
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model();
    constexpr float cx = 0.7f, cz = -0.4f, s = 2.0f;
    add_decal_node(m, {"quad", plane_decal(cx, cz, s), glm::vec4(1.0f), add_quadrant_texture(m), {}, {}, 0});
    const auto file = write_scene(dir, m);
    DecalRenderRequest r;
    r.size = kSize;
    const RenderImage img = render_decals(file, r);
    const std::vector<glm::vec3> points = plane_points(file, kSize);
    // Quadrants of the 2x2 image: u = x/2 + 1/2 picks the column, v = y/2 + 1/2 the row (row 0 first).
    const glm::vec3 texel[2][2] = {{{1, 0, 0}, {0, 1, 0}}, {{0, 0, 1}, {1, 1, 1}}};
    int inside = 0, outside = 0, quadrant_seen[2][2] = {};
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
            const glm::vec2 l = local_xy(points[std::size_t(y * kSize + x)], cx, cz, s);
            if (near_cut(l)) continue;
            const bool in = std::fabs(l.x) < 1.0f && std::fabs(l.y) < 1.0f;
            const int col = l.x > 0 ? 1 : 0, row = l.y > 0 ? 1 : 0;
            const glm::vec3 expected = in ? texel[row][col] : kPlaneColor;
            EXPECT_EQ(albedo(img, x, y), expected) << "pixel " << x << "," << y << " local " << l.x << "," << l.y;
            EXPECT_EQ(img.decals[std::size_t(y * kSize + x)], in ? 1.0f : 0.0f);
            (in ? inside : outside)++;
            if (in) quadrant_seen[row][col]++;
        }
    EXPECT_GT(inside, 200);
    EXPECT_GT(outside, 500);
    for (auto& row : quadrant_seen)
        for (int n : row) EXPECT_GT(n, 20);
    // Orientation spelled out: image row 0, column 0 (red) lies at local (-x, -y),
    // i.e. world (cx - s/2, cz + s/2), which this camera shows left of and below the centre.
    std::size_t nearest = 0;
    const glm::vec3 target(cx - s / 2, 0, cz + s / 2);
    for (std::size_t p = 0; p < points.size(); ++p)
        if (glm::length(points[p] - target) < glm::length(points[nearest] - target)) nearest = p;
    const int nx = int(nearest % kSize), ny = int(nearest / kSize);
    EXPECT_EQ(albedo(img, nx, ny), glm::vec3(1, 0, 0));
    EXPECT_LT(nx, kSize / 2);
    EXPECT_GT(ny, kSize / 2);
}

TEST(DecalPlane, SurfacesFacingAwayGetNoDecal)
{
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model();
    add_decal_node(m, {"away", plane_decal(0, 0, 3.0f, 0.5f, true), {1, 0, 0, 1}, -1, {}, {}, 0});
    const RenderImage img = render_decals(write_scene(dir, m), DecalRenderRequest{});
    for (std::size_t p = 0; p < img.decals.size(); ++p) {
        ASSERT_EQ(img.decals[p], 0.0f) << "pixel " << p;
        ASSERT_EQ(img.albedo[p * 3], kPlaneColor.r);
    }
}

TEST(DecalPlane, AlphaBlendsTheBaseColour)
{
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model();
    add_decal_node(m, {"half", plane_decal(0, 0, 3.0f), {1, 0, 0, 0.5f}, -1, {}, {}, 0});
    const RenderImage img = render_decals(write_scene(dir, m), DecalRenderRequest{});
    const glm::vec3 c = albedo(img, kSize / 2, kSize / 2);
    EXPECT_FLOAT_EQ(c.r, 0.75f);
    EXPECT_FLOAT_EQ(c.g, 0.25f);
}

/// The centre pixel's albedo with two overlapping opaque decals, red and blue.
glm::vec3 overlap_colour(const std::filesystem::path& dir, int red_order, int blue_order, bool red_first, const DecalRenderRequest& r = {})
{
    tinygltf::Model m = plane_model();
    const DecalNode red{"red", plane_decal(-0.5f, 0, 2.0f), {1, 0, 0, 1}, -1, {}, {}, red_order};
    const DecalNode blue{"blue", plane_decal(0.5f, 0, 2.0f), {0, 0, 1, 1}, -1, {}, {}, blue_order};
    add_decal_node(m, red_first ? red : blue);
    add_decal_node(m, red_first ? blue : red);
    const RenderImage img = render_decals(write_scene(dir, m), r);
    EXPECT_EQ(img.decals[std::size_t(kSize / 2 * kSize + kSize / 2)], 2.0f);
    return albedo(img, kSize / 2, kSize / 2);
}

TEST(DecalOrder, HigherOrderBlendsLast)
{
    const auto dir = fresh_dir();
    EXPECT_EQ(overlap_colour(dir, 1, 0, true), glm::vec3(1, 0, 0));
    EXPECT_EQ(overlap_colour(dir, 0, 1, true), glm::vec3(0, 0, 1));
    EXPECT_EQ(overlap_colour(dir, 5, -3, false), glm::vec3(1, 0, 0));
}

TEST(DecalOrder, EqualOrderBlendsInNodeOrder)
{
    const auto dir = fresh_dir();
    EXPECT_EQ(overlap_colour(dir, 0, 0, true), glm::vec3(0, 0, 1)) << "blue is the later node";
    EXPECT_EQ(overlap_colour(dir, 0, 0, false), glm::vec3(1, 0, 0)) << "red is the later node";
}

TEST(DecalOrder, TheSameWithTheHbigSortOnAndOffAndEveryStrategy)
{
    const auto dir = fresh_dir();
    for (const std::string& strategy : studied_strategies(EntryUse::Decals, /*exact_only=*/true))
        for (Toggle sort : {Toggle::On, Toggle::Off}) {
            DecalRenderRequest r;
            r.decals = strategy;
            r.sort = sort;
            r.hierarchy = sort;
            EXPECT_EQ(overlap_colour(dir, 0, 0, true, r), glm::vec3(0, 0, 1)) << strategy;
            EXPECT_EQ(overlap_colour(dir, 2, 1, true, r), glm::vec3(1, 0, 0)) << strategy;
        }
}

TEST(DecalRender, SecondaryHitsSeeDecals)
{
    // A ceiling above the camera (out of view) bounces light onto the floor;
    // a black decal on its underside darkens the floor only through bounces.
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model(true);
    const auto base = write_scene(dir, m, "base.glb");
    glm::mat4 t = plane_decal(0, 0, 9.0f, 1.0f, true);  // projects upwards onto surfaces facing down
    t[3].y = kCeilingHeight;
    add_decal_node(m, {"soot", t, {0, 0, 0, 1}, -1, {}, {}, 0});
    const auto with = write_scene(dir, m, "with.glb");
    DecalRenderRequest r;
    r.size = 16;
    r.spp = 4;
    r.jitter = true;
    const RenderImage direct_a = render_decals(base, r), direct_b = render_decals(with, r);
    EXPECT_EQ(direct_a.rgba, direct_b.rgba) << "max depth 0: the decal is out of view";
    r.max_depth = 1;
    const RenderImage a = render_decals(base, r), b = render_decals(with, r);
    EXPECT_EQ(a.albedo, b.albedo);
    double sum_a = 0, sum_b = 0;
    for (std::size_t i = 0; i < a.rgba.size(); i += 4) sum_a += a.rgba[i], sum_b += b.rgba[i];
    EXPECT_LT(sum_b, sum_a * 0.999) << "bounced light off the blackened ceiling must drop";
}

TEST(DecalRender, NoDecalsNoLayersAndCliWritesThem)
{
    const auto dir = fresh_dir();
    tinygltf::Model m = plane_model();
    write_scene(dir, m, "plain.glb");
    add_decal_node(m, {"d", plane_decal(0, 0, 2.0f), {1, 0, 0, 1}, -1, {}, {}, 0});
    write_scene(dir, m, "decal.glb");
    std::string err;
    ASSERT_EQ(run_hbig("render " + (dir / "plain.glb").string() + " -o " + (dir / "plain.exr").string() +
                           " --res 16x16 --spp 1 --max-depth 0 --quiet",
                       &err),
              0)
        << err;
    const ExrImage plain = read_exr((dir / "plain.exr").string());
    EXPECT_EQ(std::count(plain.channels.begin(), plain.channels.end(), "Decals"), 0);
    ASSERT_EQ(run_hbig("render " + (dir / "decal.glb").string() + " -o " + (dir / "decal.exr").string() +
                           " --res 16x16 --spp 1 --max-depth 0 --build cpu --decals grid:4 --stats " + (dir / "stats.json").string(),
                       &err),
              0)
        << err;
    const ExrImage img = read_exr((dir / "decal.exr").string());
    EXPECT_EQ(img.at(8, 8, "Decals"), 1.0f);
    EXPECT_EQ(img.at(8, 8, "DecalsDropped"), 0.0f);
    EXPECT_EQ(img.at(8, 8, "Albedo.R"), 1.0f);
    EXPECT_EQ(img.at(0, 0, "Decals"), 0.0f);
    EXPECT_NE(err.find("decals 1 of 1 (grid:4)"), std::string::npos) << err;
    EXPECT_EQ(run_hbig("render " + (dir / "decal.glb").string() + " -o " + (dir / "x.exr").string() + " --decals grid:0", &err), 2);
    EXPECT_NE(err.find("grid:0"), std::string::npos) << err;
}

}  // namespace
}  // namespace hbig::test
