#include "farm_util.h"

#include "tracer_util.h"

#include "lights/light.h"
#include "output/exr_output.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/scenes.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstring>

namespace hbig::test {

std::filesystem::path animated_cornell(const std::filesystem::path& dir)
{
    write_gltf_model(make_cornell(), dir / "cornell.glb");
    tinygltf::Model model = load_gltf_model(dir / "cornell.glb");
    ShotOptions o;
    o.seconds = 1.0f;
    o.spots = 1;
    o.drift = 0.1f;
    o.dolly = 0.2f;
    animate_scene(model, load_scene(dir / "cornell.glb"), o);
    write_gltf_model(model, dir / "shot.glb");
    return dir / "shot.glb";
}

std::filesystem::path animated_atrium(const std::filesystem::path& dir)
{
    const std::filesystem::path atrium = std::filesystem::path(HBIG_SOURCE_DIR) / "scenes" / "atrium" / "atrium.glb";
    tinygltf::Model model = load_gltf_model(atrium);
    scatter_lights(model, load_scene(atrium), 256, 1, 24.0f, kDefaultLightCutoff);  // hbig scene scatter's defaults
    write_gltf_model(model, dir / "lights.glb");
    ShotOptions o;
    o.spots = 4;
    animate_scene(model, load_scene(dir / "lights.glb"), o);
    write_gltf_model(model, dir / "atrium_shot.glb");
    return dir / "atrium_shot.glb";
}

Channels channels(const std::filesystem::path& exr)
{
    const ExrImage img = read_exr(exr.string());
    return {img.width, img.height, img.x, img.y, img.full_width, img.full_height, img.channels, img.pixels};
}

int run_shell(const std::string& command, std::string* out)
{
    FILE* p = ::popen(command.c_str(), "r");
    if (!p) return -1;
    std::string text;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
    const int st = ::pclose(p);
    if (out) *out = text;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

bool slurm_available(std::string* why)
{
    std::string out;
    if (run_shell("sinfo -h -o %T 2>&1", &out) != 0) {
        *why = "no Slurm cluster answers (sinfo: " + out.substr(0, out.find('\n')) +
               "); start one with eval \"$(tools/slurm_local.sh start)\"";
        return false;
    }
    return true;
}

}  // namespace hbig::test
