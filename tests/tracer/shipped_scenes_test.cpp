// The scenes hbig ships (scenes/**) and generates (`hbig scene ...`): every
// triangle's vertex normals agree with its winding, so that a renderer that
// trusts either (every one but a double-sided path tracer) shades it alike.
#include "tracer_util.h"

#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"

#include <gtest/gtest.h>

#include <glm/gtc/type_ptr.hpp>

namespace hbig::test {
namespace {

/// Triangles whose vertex normals point against cross(p1 - p0, p2 - p0), of
/// those that are not degenerate, in one file; names the first few.
std::size_t disagreeing_triangles(const std::filesystem::path& file, std::size_t* checked, std::string* where)
{
    // Normals are compared in world space: a node that mirrors would flip the
    // winding (glTF flips it back by the determinant), so there must be none.
    const tinygltf::Model model = load_gltf_model(file);
    for (std::size_t i = 0; i < model.nodes.size(); ++i) {
        const tinygltf::Node& n = model.nodes[i];
        if (n.mesh < 0) continue;
        EXPECT_TRUE(n.matrix.empty() || glm::determinant(glm::make_mat4(n.matrix.data())) > 0.0) << file << " nodes[" << i << "]";
        EXPECT_TRUE(n.scale.empty() || n.scale[0] * n.scale[1] * n.scale[2] > 0.0) << file << " nodes[" << i << "]";
    }
    const Scene s = load_scene(file);
    std::size_t bad = 0;
    for (const TriangleMesh& m : s.meshes) {
        if (m.normals.empty()) continue;
        for (std::size_t t = 0; t < m.triangles.size(); ++t) {
            const auto& tri = m.triangles[t];
            const glm::vec3 p0 = m.positions[tri[0]], p1 = m.positions[tri[1]], p2 = m.positions[tri[2]];
            const glm::vec3 face = glm::cross(p1 - p0, p2 - p0);
            if (!(glm::length(face) > 1e-6f * glm::length(p1 - p0) * glm::length(p2 - p0))) continue;  // degenerate
            ++*checked;
            bool agree = true;
            for (int k = 0; k < 3; ++k) agree = agree && glm::dot(m.normals[tri[k]], face) > 0.0f;
            if (agree) continue;
            if (++bad <= 3) *where += " " + m.path + " triangle " + std::to_string(t) + ";";
        }
    }
    return bad;
}

void expect_normals_agree(const std::filesystem::path& file)
{
    std::size_t checked = 0;
    std::string where;
    EXPECT_EQ(disagreeing_triangles(file, &checked, &where), 0u) << file << ":" << where;
    EXPECT_GT(checked, 0u) << file << " has no triangle with normals to check";
}

TEST(ShippedScenes, VertexNormalsAgreeWithTheWinding)
{
    std::size_t files = 0;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(std::filesystem::path(HBIG_SOURCE_DIR) / "scenes")) {
        const std::string ext = entry.path().extension().string();
        if (ext != ".glb" && ext != ".gltf") continue;
        SCOPED_TRACE(entry.path().string());
        expect_normals_agree(entry.path());
        ++files;
    }
    EXPECT_GE(files, 2u);  // the atrium and the Cornell box at least
}

TEST(GeneratedScenes, VertexNormalsAgreeWithTheWinding)
{
    const auto dir = fresh_dir();
    ASSERT_EQ(run_hbig("scene atrium -o " + (dir / "atrium.glb").string()), 0);
    ASSERT_EQ(run_hbig("scene cornell -o " + (dir / "cornell.gltf").string()), 0);
    ASSERT_EQ(run_hbig("scene scatter " + (dir / "cornell.gltf").string() + " -o " + (dir / "scattered.glb").string() +
                       " --lights 20 --decals 12 --seed 5"),
              0);
    for (const char* name : {"atrium.glb", "cornell.gltf", "scattered.glb"}) {
        SCOPED_TRACE(name);
        expect_normals_agree(dir / name);
    }
}

}  // namespace
}  // namespace hbig::test
