// hbig bench scale: loading, building and rendering at scale (issue 15):
// scenes of 1,024 to 1,048,576 scattered lights, and of as many decals, on
// the atrium, each rendered by hbig, grid:32 and embree. Every run is its
// own `hbig render` process (this program, started again), so its load
// phase is what a user waits for and its peak memory is its own (its
// --stats' peak_memory_mib: VmHWM, which counts its own address space
// only; wait4's maxrss starts from this process's size at the exec). Columns: load, lookup build,
// render (wall and CPU time), peak memory, candidates per shading point,
// file size, and whether the image equals, value for value, the first
// exact strategy's of the same scene (every exact strategy must). Writes
// PREFIX.csv, PREFIX.json and PREFIX_time.png, PREFIX_memory.png. Scenes
// are scattered once into --work and reused.
#include "bench/frames.h"
#include "lookup/registry.h"
#include "output/exr_output.h"

#include <hbig/error.h>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

extern char** environ;

namespace hbig::bench {
namespace {

struct ScaleOptions : RenderStudyOptions {
    std::vector<std::uint32_t> lights{1024, 4096, 16384, 65536, 262144, 1048576};
    std::vector<std::uint32_t> decals{1024, 4096, 16384, 65536, 262144, 1048576};
    std::vector<std::string> strategies{"hbig", "grid:32", "embree"};
    std::uint32_t decal_scene_lights = 1024;  ///< lights of the decal scenes
};

/// What one `hbig render` run reported.
struct Run {
    nlohmann::json stats;   ///< its --stats
    double peak_mib = 0;    ///< its peak resident memory
};

/// This program again, with args: its --stats and peak memory.
Run run_render(const std::vector<std::string>& args, const std::filesystem::path& stats)
{
    std::vector<std::string> argv{"/proc/self/exe"};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (std::string& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, cargv.data(), environ) != 0)
        throw Error("hbig bench scale: cannot start hbig render");
    int status = 0;
    if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        std::string line;
        for (const std::string& a : args) line += " " + a;
        throw Error("hbig bench scale: hbig" + line + " failed");
    }
    std::ifstream in(stats);
    Run r;
    r.stats = nlohmann::json::parse(in);
    r.peak_mib = r.stats.value("peak_memory_mib", 0.0);
    return r;
}

int run_scale(ScaleOptions o)
{
    if (o.quick) {
        o.lights = {256, 1024};
        o.decals = {256};
        o.decal_scene_lights = 64;
    }
    const std::string machine = machine_name();
    const Frame f = path_frame(o);
    const std::string res = std::to_string(f.width) + "x" + std::to_string(f.height);
    const std::string builder = o.lookup.backend == Backend::Gpu ? "gpu" : "cpu";
    std::cout << "hbig bench scale: " << machine << ", " << o.threads() << " threads, " << res << ", 1 spp, max depth 1, " << builder
              << " builds\n\n";
    Table table({"machine", "threads", "kind", "count", "strategy", "builder", "resolution", "file_mib", "load_ms", "build_ms",
                 "render_ms", "render_cpu_ms", "load_per_render", "load_per_render_cpu", "peak_mib", "candidates_per_point",
                 "in_range_per_point", "same_image_as"});
    std::size_t differing = 0;
    std::map<std::string, Curves> curves;  // plot -> title -> points
    std::cout << std::left << std::setw(7) << "kind" << std::right << std::setw(9) << "count" << "  " << std::left << std::setw(8)
              << "strategy" << std::right << std::setw(9) << "file MiB" << std::setw(10) << "load ms" << std::setw(10) << "build ms"
              << std::setw(11) << "render ms" << std::setw(11) << "load/rend." << std::setw(10) << "load/cpu" << std::setw(10)
              << "peak MiB" << std::setw(8) << "cand." << "  same image as\n"
              << "(load/rend.: load over the render's wall time; load/cpu: over its CPU time, every thread's)\n";
    const std::filesystem::path tmp = std::filesystem::path(o.work) / "scale_run";
    for (const std::string kind : {"lights", "decals"}) {
        for (const std::uint32_t n : kind == std::string("lights") ? o.lights : o.decals) {
            const bool lights = kind == std::string("lights");
            const std::filesystem::path scene =
                scattered_scene(o.work, o.scene, lights ? n : o.decal_scene_lights, lights ? 0 : n);
            const double file_mib = double(std::filesystem::file_size(scene)) / (1024.0 * 1024.0);
            std::optional<ExrImage> reference;  // the first exact strategy's image of this scene
            std::string reference_spec;
            for (const std::string& spec : o.strategies) {
                std::vector<std::string> args{"render", scene.string(), "-o", tmp.string() + ".exr", "--res", res, "--spp", "1",
                                              "--max-depth", "1", "--threads", std::to_string(o.threads()), "--build", builder,
                                              "--resolution", std::to_string(o.lookup.hbig.resolution), "--aov", "none", "--quiet",
                                              "--stats", tmp.string() + ".json", lights ? "--lights" : "--decals", spec};
                const Run r = run_render(args, tmp.string() + ".json");
                const nlohmann::json& t = r.stats["time_ms"];
                const double load = t["load"].get<double>(), render = t["render"].get<double>();
                const double render_cpu = r.stats["cpu_time_ms"]["render"].get<double>();
                // Exact strategies render the same image, value for value.
                std::string same = "-";
                if (parse_strategy(spec).info->exact) {
                    ExrImage image = read_exr(tmp.string() + ".exr");
                    if (!reference) {
                        reference = std::move(image);
                        reference_spec = spec;
                        same = "(reference)";
                    } else if (image.pixels == reference->pixels && image.channels == reference->channels) {
                        same = reference_spec;
                    } else {
                        same = "DIFFERS from " + reference_spec;
                        ++differing;
                    }
                }
                const double build = lights ? t["lights_build"].get<double>() : t.value("decals_build", 0.0);
                const double cand = lights ? r.stats["candidates_per_shading_point"].get<double>()
                                           : r.stats.value("decal_candidates_per_shading_point", 0.0);
                table.add({machine, o.threads(), kind, n, spec, builder, o.lookup.hbig.resolution, file_mib, load, build, render,
                           render_cpu, load / render, load / render_cpu, r.peak_mib, cand,
                           r.stats.value("in_range_per_shading_point", 0.0), same});
                std::cout << std::left << std::setw(7) << kind << std::right << std::setw(9) << n << "  " << std::left << std::setw(8)
                          << spec << std::right << std::fixed << std::setprecision(1) << std::setw(9) << file_mib << std::setw(10)
                          << load << std::setw(10) << build << std::setw(11) << render << std::setprecision(2) << std::setw(11)
                          << load / render << std::setw(10) << load / render_cpu << std::setprecision(0) << std::setw(10)
                          << r.peak_mib << std::setprecision(1) << std::setw(8) << cand << "  " << same << "\n";
                if (spec == o.strategies.front()) {
                    curves[kind + "_time"]["load"].push_back({double(n), load});
                    curves[kind + "_time"][spec + " render"].push_back({double(n), render});
                }
                curves[kind + "_time"][spec + " build"].push_back({double(n), std::max(build, 1e-3)});
                curves[kind + "_memory"][spec].push_back({double(n), r.peak_mib});
            }
        }
    }
    std::filesystem::remove(tmp.string() + ".exr");
    std::filesystem::remove(tmp.string() + ".json");
    nlohmann::json context = o.context();
    context["lights"] = o.lights;
    context["decals"] = o.decals;
    context["decal_scene_lights"] = o.decal_scene_lights;
    context["strategies"] = o.strategies;
    context["frame"] = frame_json(f);
    Output out(o);
    out.plot("lights_time", "Scattered lights: load, lookup build and render", "lights", "ms", curves["lights_time"], true, true);
    out.plot("lights_memory", "Scattered lights: peak memory of hbig render", "lights", "MiB", curves["lights_memory"], true, true);
    out.plot("decals_time", "Scattered decals: load, decal lookup build and render", "decals", "ms", curves["decals_time"], true, true);
    out.plot("decals_memory", "Scattered decals: peak memory of hbig render", "decals", "MiB", curves["decals_memory"], true, true);
    out.write(table, context);
    if (differing > 0) {
        std::cerr << "hbig bench scale: " << differing << " exact strategies rendered a different image (see same_image_as)\n";
        return 1;
    }
    return 0;
}

}  // namespace

void add_scale_study(CLI::App* cmd, int& status)
{
    ScaleOptions& o = study_options(cmd, status, &run_scale);
    add_render_study_options(cmd, o, {LookupOptionSet::Build | LookupOptionSet::Resolution});
    cmd->add_option("--lights", o.lights, "Light counts")->capture_default_str();
    cmd->add_option("--decals", o.decals, "Decal counts (scenes with --decal-scene-lights lights)")->capture_default_str();
    cmd->add_option("--decal-scene-lights", o.decal_scene_lights, "Lights of the decal scenes")->capture_default_str();
    cmd->add_option("--strategies", o.strategies, "Lookup strategies rendered")->capture_default_str();
}

}  // namespace hbig::bench
