// The Cornell box: 1 m cube, x right, y up, open towards +z.
#include "scenegen/mesh_builder.h"
#include "scenegen/scenes.h"

namespace hbig {

tinygltf::Model make_cornell()
{
    GltfBuilder gltf;
    const int white = gltf.add_material({"white", {0.73f, 0.73f, 0.73f, 1.0f}, 0.0f, 1.0f, {}});
    const int red = gltf.add_material({"red", {0.65f, 0.05f, 0.05f, 1.0f}, 0.0f, 1.0f, {}});
    const int green = gltf.add_material({"green", {0.12f, 0.45f, 0.15f, 1.0f}, 0.0f, 1.0f, {}});
    const int metal = gltf.add_material({"metal", {0.9f, 0.75f, 0.5f, 1.0f}, 1.0f, 0.3f, {}});

    MeshBuilder walls, left, right, tall, short_block;
    walls.add_quad({0, 0, 1}, {1, 0, 1}, {1, 0, 0}, {0, 0, 0});  // floor (faces +y)
    walls.add_quad({0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1});  // ceiling (faces -y)
    walls.add_quad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0});  // back (faces +z)
    left.add_quad({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, {0, 1, 1});   // x = 0 (faces +x)
    right.add_quad({1, 0, 0}, {1, 0, 1}, {1, 1, 1}, {1, 1, 0});  // x = 1 (faces -x)
    tall.add_box({0.2f, 0.0f, 0.2f}, {0.45f, 0.6f, 0.45f});
    short_block.add_box({0.58f, 0.0f, 0.5f}, {0.82f, 0.3f, 0.74f});
    gltf.add_mesh("walls", walls, white);
    gltf.add_mesh("left", left, red);
    gltf.add_mesh("right", right, green);
    gltf.add_mesh("tall", tall, white);
    gltf.add_mesh("short", short_block, metal);
    gltf.add_camera("front", {0.5f, 0.5f, 2.4f}, {0.5f, 0.5f, 0.0f}, 0.75f, 1.0f);
    gltf.add_point_light("ceiling", {0.5f, 0.9f, 0.5f}, {1.0f, 0.85f, 0.7f}, 0.6f, 3.0f);
    gltf.model().asset.generator = "hbig scene cornell";
    gltf.model().asset.version = "2.0";
    return std::move(gltf.model());
}

}  // namespace hbig
