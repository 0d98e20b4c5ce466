// tracer_alpha_bench: what alpha testing costs a render. The Cornell box
// with 2,048 scattered lights renders opaque and then with every material
// alpha-tested (MASK, alpha 1 everywhere, double-sided: the same image, so
// the filters' price is all that differs), alternately, three times each;
// it prints the median render times and their ratio, and the number of
// geometries with a filter attached (0 for the opaque scene).
//
//   build/release/tests/tracer/tracer_alpha_bench [work folder] [threads]
#include "render/session.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/scenes.h"

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <string>

int main(int argc, char** argv)
{
    using namespace hbig;
    const std::filesystem::path dir = argc > 1 ? argv[1] : "alpha_bench";
    const unsigned threads = argc > 2 ? unsigned(std::atoi(argv[2])) : 0;
    std::filesystem::create_directories(dir);
    write_gltf_model(make_cornell(), dir / "cornell.glb");
    tinygltf::Model model = load_gltf_model(dir / "cornell.glb");
    scatter_lights(model, load_scene(dir / "cornell.glb"), 2048, 11, 24.0f, 5.0f / 256.0f);
    write_gltf_model(model, dir / "many.glb");

    Scene opaque = load_scene(dir / "many.glb");
    Scene masked = opaque;
    for (Material& m : masked.materials) {
        m.alpha_mode = AlphaMode::Mask;
        m.base_color.a = 1.0f;
        m.double_sided = true;
    }
    const auto prepare = [&](Scene s) { return std::make_shared<const PreparedScene>(std::move(s), threads); };
    const std::shared_ptr<const PreparedScene> scenes[2] = {prepare(std::move(opaque)), prepare(std::move(masked))};
    const char* names[2] = {"opaque", "masked"};

    RenderJob job;
    job.frame.width = job.frame.height = 192;
    job.frame.spp = 4;
    job.integrator.max_depth = 3;
    job.threads = threads;
    job.lookups.lights = "hbig";
    job.lookups.options.backend = Backend::Cpu;
    std::vector<double> ms[2];
    RenderImage images[2];
    for (int round = 0; round < 3; ++round)
        for (int k = 0; k < 2; ++k) {
            job.scene = scenes[k];
            RenderResult r = render(job);
            ms[k].push_back(r.times.render);
            images[k] = std::move(r.image);
        }
    double median[2];
    for (int k = 0; k < 2; ++k) {
        std::sort(ms[k].begin(), ms[k].end());
        median[k] = ms[k][1];
        std::cout << names[k] << ": " << scenes[k]->scene().meshes.size() << " meshes, " << scenes[k]->geometry().alpha_tested_geometries()
                  << " with an alpha filter; render ms " << ms[k][0] << " / " << ms[k][1] << " / " << ms[k][2] << " (median "
                  << median[k] << ")\n";
    }
    std::cout << "masked / opaque render time: " << median[1] / median[0] << "\n";
    const bool same = images[0].rgba == images[1].rgba;
    std::cout << "images " << (same ? "identical" : "DIFFER") << "\n";
    return same ? 0 : 1;
}
