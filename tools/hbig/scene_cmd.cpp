// hbig scene: the built-in scenes (atrium, cornell) and light scattering
// over a scene's open space (DESIGN.md §8). Output .glb or .gltf by extension.
#include <hbig/error.h>
#include "commands.h"

#include "util/atomic_file.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "lights/light.h"
#include "scenegen/decals.h"
#include "scenegen/scenes.h"

#include <iostream>
#include <memory>

namespace hbig {
namespace {

struct SceneOptions {
    std::string input, output;
    std::uint32_t lights = 4096, decals = 0;
    int texture_size = 128;
    std::uint64_t seed = 0;
    float reach = 24.0f;
    float cutoff = kDefaultLightCutoff;
    bool ranged = false;
};

void check_extension(const std::string& path)
{
    const std::string ext = std::filesystem::path(path).extension().string();
    if (ext != ".glb" && ext != ".gltf") throw Error(path + ": the output must end in .glb or .gltf");
}

int write_model(const tinygltf::Model& model, const std::string& output)
{
    write_gltf_model(model, output);
    std::cerr << "hbig scene: wrote " << output << "\n";
    return 0;
}

}  // namespace

void add_scene_command(CLI::App& app, int& status)
{
    auto o = std::make_shared<SceneOptions>();
    CLI::App* s = app.add_subcommand("scene", "Generate the built-in scenes, or scatter lights over a scene");
    s->require_subcommand(1);

    CLI::App* atrium = s->add_subcommand("atrium", "A Sponza-like atrium (~30 x 18 x 13 m, > 100,000 triangles, no lights)");
    atrium->add_option("-o,--output", o->output, "Output .glb or .gltf")->required();
    atrium->callback([o, &status] {
        check_extension(o->output);
        status = write_model(make_atrium(), o->output);
    });

    CLI::App* cornell = s->add_subcommand("cornell", "A Cornell box with one point light");
    cornell->add_option("-o,--output", o->output, "Output .glb or .gltf")->required();
    cornell->callback([o, &status] {
        check_extension(o->output);
        status = write_model(make_cornell(), o->output);
    });

    CLI::App* scatter = s->add_subcommand("scatter", "Add N coloured point lights at random points of a scene's open space");
    scatter->add_option("input", o->input, "Input scene (.glb or .gltf)")->required();
    scatter->add_option("-o,--output", o->output, "Output .glb or .gltf")->required();
    scatter->add_option("--lights", o->lights, "Number of lights (0: none)")->check(CLI::Range(0u, 1u << 20))->capture_default_str();
    scatter->add_option("--decals", o->decals, "Number of HBIG_decal nodes on the surfaces (stacks of 6, random size, rotation, colour, texture, order)")
        ->check(CLI::Range(0u, 1u << 20))
        ->capture_default_str();
    scatter->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    scatter->add_option("--reach", o->reach, "Lights reaching a point of the open space, on average")
        ->check(CLI::Range(0.5f, 1e5f))
        ->capture_default_str();
    scatter->add_option("--light-cutoff", o->cutoff, "Cutoff the lights' radius follows (as hbig render's)")
        ->check(CLI::Range(1e-9f, 1e9f));
    scatter->add_flag("--ranged", o->ranged,
                      "Give every light its radius as glTF range (the same reach; light BVH sampling then keeps the window)");
    scatter->callback([o, &status] {
        check_extension(o->output);
        tinygltf::Model model = load_gltf_model(o->input);
        const Scene scene = load_scene(o->input);
        if (o->lights) scatter_lights(model, scene, o->lights, o->seed, o->reach, o->cutoff, o->ranged);
        if (o->decals) scatter_decals(model, scene, o->decals, o->seed);
        status = write_model(model, o->output);
    });

    auto shot = std::make_shared<ShotOptions>();
    CLI::App* animate = s->add_subcommand(
        "animate", "Animate a scene for a shot: its point lights drift on smooth closed paths, its decals slide, new spot lights sweep from above, "
                   "the camera dollies and pans (one glTF animation, \"shot\"; frame 0 is the scene as it was)");
    animate->add_option("input", o->input, "Input scene (.glb or .gltf), e.g. from hbig scene scatter")->required();
    animate->add_option("-o,--output", o->output, "Output .glb or .gltf")->required();
    animate->add_option("--seconds", shot->seconds, "Length of the shot (the paths close over it)")
        ->check(CLI::Range(0.01f, 3600.0f))
        ->capture_default_str();
    animate->add_option("--drift", shot->drift, "Metres a point light drifts from its place, about")
        ->check(CLI::Range(0.0f, 1e3f))
        ->capture_default_str();
    animate->add_option("--decal-drift", shot->decal_drift, "Metres a decal slides in its plane, about (0: decals stay)")
        ->check(CLI::Range(0.0f, 1e3f))
        ->capture_default_str();
    animate->add_option("--spots", shot->spots, "Spot lights added, sweeping from above")->check(CLI::Range(0u, 1u << 16))->capture_default_str();
    animate->add_option("--spot-intensity", shot->spot_intensity, "Their intensity (W/sr, written as candela)")
        ->check(CLI::Range(0.0f, 1e9f))
        ->capture_default_str();
    animate->add_option("--sweep", shot->sweep, "Radians a spot swings each way")->check(CLI::Range(0.0f, 1.5f))->capture_default_str();
    animate->add_option("--dolly", shot->dolly, "Metres the camera moves along its view")->check(CLI::Range(-1e3f, 1e3f))->capture_default_str();
    animate->add_option("--pan", shot->pan, "Radians the camera turns about up")->check(CLI::Range(-3.2f, 3.2f))->capture_default_str();
    animate->add_option("--seed", shot->seed, "Random seed")->capture_default_str();
    animate->callback([o, shot, &status] {
        check_extension(o->output);
        tinygltf::Model model = load_gltf_model(o->input);
        const Scene scene = load_scene(o->input);
        const std::size_t n = animate_scene(model, scene, *shot);
        std::cerr << "hbig scene: animated " << n << " lights and decals and the camera over " << shot->seconds << " s\n";
        status = write_model(model, o->output);
    });

    CLI::App* textures = s->add_subcommand("decal-textures", "Write the project's decal textures (decal_*.png) into a folder");
    textures->add_option("-o,--output", o->output, "Output folder")->required();
    textures->add_option("--size", o->texture_size, "Pixels per side")->check(CLI::Range(8, 4096))->capture_default_str();
    textures->callback([o, &status] {
        write_decal_textures(o->output, o->texture_size);
        std::cerr << "hbig scene: wrote the decal textures into " << o->output << "\n";
        status = 0;
    });
}

}  // namespace hbig
