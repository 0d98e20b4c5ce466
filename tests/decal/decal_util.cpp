#include "decal_util.h"

#include "render/session.h"
#include "scene/gltf_loader.h"
#include "scenegen/mesh_builder.h"

#include <fstream>
#include <iterator>

namespace hbig::test {

std::string read_file(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

tinygltf::Model plane_model(bool ceiling)
{
    GltfBuilder g;
    MeshBuilder plane;
    plane.add_quad({-kPlaneHalf, 0, kPlaneHalf}, {kPlaneHalf, 0, kPlaneHalf}, {kPlaneHalf, 0, -kPlaneHalf}, {-kPlaneHalf, 0, -kPlaneHalf});
    MaterialDesc m{"plane", glm::vec4(kPlaneColor, 1.0f), 0.0f, 1.0f, {}};
    m.specular = 0.0f;
    const int material = g.add_material(m);
    g.add_mesh("plane", plane, material);
    if (ceiling) {
        MeshBuilder top;
        const float h = kCeilingHeight;
        top.add_quad({-kPlaneHalf, h, -kPlaneHalf}, {kPlaneHalf, h, -kPlaneHalf}, {kPlaneHalf, h, kPlaneHalf}, {-kPlaneHalf, h, kPlaneHalf});
        g.add_mesh("ceiling", top, material);
    }
    g.add_point_light("lamp", {0.0f, 4.0f, 0.0f}, {1, 1, 1}, 20.0f, 30.0f);
    tinygltf::Model model = g.model();
    tinygltf::Camera cam;
    cam.name = "top";
    cam.type = "perspective";
    cam.perspective.yfov = 1.2;
    cam.perspective.znear = 0.05;
    cam.perspective.aspectRatio = 1.0;
    model.cameras.push_back(cam);
    tinygltf::Node node;
    node.name = "top";
    node.camera = 0;
    node.translation = {0.0, 8.0, 0.0};
    node.rotation = {-0.70710678118654752, 0.0, 0.0, 0.70710678118654752};  // -90 degrees about x: looking down
    model.nodes.push_back(node);
    model.scenes[0].nodes.push_back(int(model.nodes.size() - 1));
    return model;
}

glm::mat4 plane_decal(float x, float z, float s, float d, bool flipped)
{
    // Columns: local X, Y, Z in world, then the centre.
    return flipped ? glm::mat4(glm::vec4(s, 0, 0, 0), glm::vec4(0, 0, s, 0), glm::vec4(0, -d, 0, 0), glm::vec4(x, 0, z, 1))
                   : glm::mat4(glm::vec4(s, 0, 0, 0), glm::vec4(0, 0, -s, 0), glm::vec4(0, d, 0, 0), glm::vec4(x, 0, z, 1));
}

int add_quadrant_texture(tinygltf::Model& model)
{
    DecalImage im{2, 2, {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255}};
    return add_decal_texture(model, im, "quadrants", true);
}

RenderImage render_decals(const std::filesystem::path& file, const DecalRenderRequest& r)
{
    RenderJob job;
    job.scene_file = file;
    job.camera = "0";
    job.frame.width = job.frame.height = r.size;
    job.frame.spp = r.spp;
    job.frame.jitter = r.jitter;
    job.frame.seed = r.seed;
    job.threads = 2;
    job.integrator.max_depth = r.max_depth;
    job.lookups.lights = r.lights;
    job.lookups.decals = r.decals;
    LookupOptions& lo = job.lookups.options;
    lo.backend = r.gpu ? Backend::Gpu : Backend::Cpu;
    lo.hbig.resolution = r.resolution;
    lo.hbig.sort = r.sort;
    lo.hbig.hierarchy = r.hierarchy;
    return render(job).image;
}

std::vector<glm::vec3> plane_points(const std::filesystem::path& file, int size)
{
    const Scene scene = load_scene(file);
    const PerspectiveCamera camera(scene.cameras.at(0), size, size);
    std::vector<glm::vec3> out;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const Ray ray = camera.generate(float(x) + 0.5f, float(y) + 0.5f);
            out.push_back(ray.origin + ray.direction * (-ray.origin.y / ray.direction.y));
        }
    return out;
}

glm::vec3 albedo(const RenderImage& image, int x, int y)
{
    const std::size_t i = (std::size_t(y) * std::size_t(image.bounds.width()) + std::size_t(x)) * 3;
    return {image.albedo[i], image.albedo[i + 1], image.albedo[i + 2]};
}

}  // namespace hbig::test
