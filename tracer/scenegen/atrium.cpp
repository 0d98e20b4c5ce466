// The atrium: dimensions in metres; x along the nave (-15..15), y up
// (0..18), z across (-6.5..6.5). Colonnades stand at z = +-4.
#include "scenegen/mesh_builder.h"
#include "scenegen/scenes.h"

namespace hbig {
namespace {

constexpr float kHalfLength = 15.0f, kHalfWidth = 6.5f, kHeight = 18.0f, kColonnadeZ = 4.0f;
constexpr float kBay = 3.0f;         // column spacing
constexpr int kBays = 9;             // arches per side and storey
constexpr int kColumnSegments = 64;  // smooth columns: most of the triangles
constexpr int kColumnRings = 12;

struct Storey {
    float floor, column_height, radius, arch_thickness;
};
constexpr Storey kStoreys[] = {{0.0f, 6.0f, 0.35f, 0.7f}, {7.8f, 4.6f, 0.25f, 0.5f}};

void add_colonnade(MeshBuilder& stone, const Storey& s, float z)
{
    const float x0 = -0.5f * float(kBays) * kBay;
    for (int i = 0; i <= kBays; ++i) {
        const float x = x0 + float(i) * kBay;
        const float plinth = s.radius * 1.4f;
        stone.add_box({x - plinth, s.floor, z - plinth}, {x + plinth, s.floor + 0.3f, z + plinth});
        stone.add_cylinder({x, s.floor + 0.3f, z}, s.radius, s.column_height - 0.6f, kColumnSegments, kColumnRings);
        stone.add_box({x - plinth, s.floor + s.column_height - 0.3f, z - plinth}, {x + plinth, s.floor + s.column_height, z + plinth});
    }
    const float spring = s.floor + s.column_height;
    for (int i = 0; i < kBays; ++i)
        stone.add_arch({x0 + (float(i) + 0.5f) * kBay, spring, z}, kBay, 0.5f * kBay - s.radius * 1.2f, s.arch_thickness, 32);
}

}  // namespace

tinygltf::Model make_atrium()
{
    GltfBuilder gltf;
    const int stone_mat = gltf.add_material({"stone", {0.62f, 0.56f, 0.48f, 1.0f}, 0.0f, 0.85f, {}});
    const int floor_mat = gltf.add_material({"floor", {0.45f, 0.42f, 0.38f, 1.0f}, 0.0f, 0.6f, {}});
    const int wall_mat = gltf.add_material({"plaster", {0.75f, 0.7f, 0.62f, 1.0f}, 0.0f, 0.95f, {}});
    const glm::vec4 cloth_colors[] = {{0.55f, 0.08f, 0.06f, 1.0f}, {0.08f, 0.3f, 0.12f, 1.0f}, {0.1f, 0.14f, 0.45f, 1.0f}};
    int cloth_mat[3];
    for (int c = 0; c < 3; ++c) cloth_mat[c] = gltf.add_material({"cloth" + std::to_string(c), cloth_colors[c], 0.0f, 1.0f, {}});

    MeshBuilder floor;
    floor.add_box({-kHalfLength, -0.2f, -kHalfWidth}, {kHalfLength, 0.0f, kHalfWidth});
    gltf.add_mesh("floor", floor, floor_mat);

    MeshBuilder walls;
    walls.add_box({-kHalfLength, 0.0f, kHalfWidth}, {kHalfLength, kHeight, kHalfWidth + 0.4f});     // side walls
    walls.add_box({-kHalfLength, 0.0f, -kHalfWidth - 0.4f}, {kHalfLength, kHeight, -kHalfWidth});
    walls.add_box({-kHalfLength - 0.4f, 0.0f, -kHalfWidth}, {-kHalfLength, kHeight, kHalfWidth});   // end walls
    walls.add_box({kHalfLength, 0.0f, -kHalfWidth}, {kHalfLength + 0.4f, kHeight, kHalfWidth});
    for (float side : {1.0f, -1.0f}) {
        const float zc = side * kColonnadeZ, zo = side * kHalfWidth;
        // Gallery floor over the aisle, the wall above the upper arcade, aisle ceiling.
        walls.add_box({-kHalfLength, 7.5f, std::min(zc, zo)}, {kHalfLength, 7.8f, std::max(zc, zo)});
        const float top = kStoreys[1].floor + kStoreys[1].column_height + 0.5f * kBay;
        walls.add_box({-kHalfLength, top, zc - 0.3f}, {kHalfLength, top + 1.6f, zc + 0.3f});
        walls.add_box({-kHalfLength, top + 1.6f, std::min(zc, zo)}, {kHalfLength, top + 1.8f, std::max(zc, zo)});
        // Spandrel ends between the last arches and the end walls.
        for (float end : {-1.0f, 1.0f}) {
            const float xa = end * 0.5f * float(kBays) * kBay, xb = end * kHalfLength;
            walls.add_box({std::min(xa, xb), 0.0f, zc - 0.35f}, {std::max(xa, xb), 7.5f, zc + 0.35f});
            walls.add_box({std::min(xa, xb), 7.8f, zc - 0.25f}, {std::max(xa, xb), top, zc + 0.25f});
        }
    }
    gltf.add_mesh("walls", walls, wall_mat);

    MeshBuilder stone;
    for (const Storey& s : kStoreys)
        for (float side : {1.0f, -1.0f}) add_colonnade(stone, s, side * kColonnadeZ);
    gltf.add_mesh("colonnades", stone, stone_mat);

    // Cloths hang from the upper arcade into the nave, alternating colours.
    MeshBuilder cloths[3];
    for (int i = 0; i < 8; ++i)
        for (float side : {1.0f, -1.0f}) {
            const float x = -0.5f * float(kBays) * kBay + (float(i) + 1.0f) * kBay;
            const float z = side * (kColonnadeZ - 0.6f);
            cloths[(i + (side > 0 ? 0 : 1)) % 3].add_cloth({x, 12.2f, z}, 1.8f, 4.5f + 0.3f * float(i % 3), 0.12f, 24, 40);
        }
    for (int c = 0; c < 3; ++c) gltf.add_mesh("cloths" + std::to_string(c), cloths[c], cloth_mat[c]);

    gltf.add_camera("nave", {-13.5f, 2.0f, 0.0f}, {10.0f, 6.0f, 0.0f}, 1.1f, 16.0f / 9.0f);
    gltf.model().asset.generator = "hbig scene atrium";
    gltf.model().asset.version = "2.0";
    return std::move(gltf.model());
}

}  // namespace hbig
