// hbig bench error: run time against error, four curves: (a) the light
// cutoff against a reference with a smaller one, (b) --light-sampling all
// against one across spp against a high-spp reference, (c) the lossy decal
// strategies (embree-anyhit:K) against hbig's exact decals, (d) the HBIG's resolution (build time, memory,
// candidates, render time). Writes PREFIX.csv, PREFIX.json and
// PREFIX_cutoff.png, PREFIX_sampling.png, PREFIX_anyhit.png,
// PREFIX_resolution.png. --resolution is (a)-(c)'s; (d) sweeps it.
#include "bench/frames.h"

#include "lookup/registry.h"
#include "lights/light.h"

#include <iomanip>
#include <iostream>
#include <optional>

namespace hbig::bench {
namespace {

struct ErrorOptions : RenderStudyOptions {
    std::uint32_t lights = 16384, decals = 16384;
    float reference_cutoff = 0.25f;  ///< of the default cutoff
};

int run_error(ErrorOptions o)
{
    if (o.quick) o.lights = o.decals = 512;
    const std::string machine = machine_name();
    Frame frame = path_frame(o);
    if (!o.paper && !o.quick) {
        frame.width = 240;
        frame.height = 135;
    }
    std::cout << "hbig bench error: " << machine << ", " << o.threads() << " threads, " << frame_name(frame) << "\n";
    Table table({"machine", "threads", "study", "strategy", "builder", "entries", "resolution", "parameter", "value", "spp", "build_ms",
                 "render_ms", "bytes", "candidates_per_point", "in_range_per_point", "decal_candidates_per_point",
                 "decals_applied_per_point", "decals_dropped", "rmse", "differing_pixels_percent"});
    const std::string subject(kSubject);  // the light strategy of every part, and (c)'s reference
    Curves cutoff_curve, sampling_curves, anyhit_curve, resolution_curve;
    const LoadedScene lit(scattered_scene(o.work, o.scene, o.lights, 0), o.threads());
    const auto row = [&](const std::string& study, const std::string& spec, const std::string& parameter, double value,
                         const Frame& f, const RenderRun& r, const ImageError& e, std::size_t entries,
                         const LookupStats& stats, double build_ms, std::uint32_t resolution) {
        table.add({machine, o.threads(), study, spec, stats.backend, entries, resolution, parameter, value, f.spp, build_ms, r.render_ms,
                   stats.memory_bytes, r.candidates_per_point(), r.in_range_per_point(), r.decal_candidates_per_point(),
                   r.decals_applied_per_point(), r.counters.paths.decals_dropped, e.rmse, 100.0 * e.differing_fraction});
        std::cout << std::left << std::setw(11) << study << std::setw(16) << spec << std::setw(10) << parameter << std::right
                  << std::setw(10) << std::setprecision(4) << std::defaultfloat << value << std::fixed << std::setprecision(1)
                  << std::setw(6) << f.spp << std::setw(10) << build_ms << std::setw(10) << r.render_ms << std::setw(8)
                  << (study == "anyhit" ? r.decal_candidates_per_point() : r.candidates_per_point()) << std::setprecision(5)
                  << std::setw(11) << e.rmse << std::setprecision(2) << std::setw(9) << 100.0 * e.differing_fraction << "\n";
    };
    std::cout << "\n" << std::left << std::setw(11) << "study" << std::setw(16) << "strategy" << std::setw(10) << "parameter" << std::right
              << std::setw(10) << "value" << std::setw(6) << "spp" << std::setw(10) << "build ms" << std::setw(10) << "render ms"
              << std::setw(8) << "cand." << std::setw(11) << "RMSE" << std::setw(9) << "differ%" << "\n";

    // (a) The light cutoff against a reference with a smaller one (2x the radius by default).
    {
        Strategies st = strategies(o);
        st.cutoff = kDefaultLightCutoff * o.reference_cutoff;
        const RenderRun reference = render_with(lit, st, frame);
        for (float scale : {16.0f, 8.0f, 4.0f, 2.0f, 1.0f, 0.5f}) {
            if (scale <= o.reference_cutoff) continue;
            st.cutoff = kDefaultLightCutoff * scale;
            const RenderRun r = render_with(lit, st, frame);
            const ImageError e = image_error(r.image, reference.image);
            row("cutoff", subject, "cutoff", *st.cutoff, frame, r, e, r.light_entries, r.lights_stats, r.lights_build_ms, st.hbig.resolution);
            cutoff_curve[subject + ", cutoff x0.5 .. x16 of the default"].push_back({r.render_ms, e.rmse});
        }
    }
    // (b) Light sampling all against one across spp, against a high-spp reference.
    {
        Strategies st = strategies(o);
        Frame f = frame;
        f.spp = o.quick ? 8 : 64;
        const RenderRun reference = render_with(lit, st, f);
        const std::vector<int> spps = o.quick ? std::vector<int>{1, 2} : std::vector<int>{1, 2, 4, 8, 16};
        for (const std::string sampling : {"all", "one"})
            for (int spp : spps) {
                f.spp = spp;
                f.seed = 1;  // independent of the reference's samples
                f.light_sampling.sampler = sampling;
                const RenderRun r = render_with(lit, st, f);
                const ImageError e = image_error(r.image, reference.image);
                const std::string& name = sampling;
                row("sampling", subject, name, spp, f, r, e, r.light_entries, r.lights_stats, r.lights_build_ms, st.hbig.resolution);
                sampling_curves["--light-sampling " + name].push_back({r.render_ms, e.rmse});
            }
    }
    // (c) Every lossy decal strategy of the registry (embree-anyhit:K), its
    // parameter 1, 2, 4, 8, against the subject's exact decals.
    {
        const LoadedScene decorated(scattered_scene(o.work, o.scene, std::min<std::uint32_t>(o.lights, 1024), o.decals), o.threads());
        Strategies st = strategies(o);
        st.decals = subject;
        const RenderRun exact = render_with(decorated, st, frame);
        row("anyhit", st.decals, "K", 0, frame, exact, ImageError{0, 0, true}, exact.decal_entries, exact.decals_stats,
            exact.decals_stats.build_ms, st.hbig.resolution);
        for (const StrategyInfo& lossy : strategy_table()) {
            if (lossy.exact || !lossy.serves(EntryUse::Decals) || lossy.parameter.empty()) continue;
            const std::string name(lossy.name), parameter(lossy.parameter);
            for (std::uint32_t k : {1u, 2u, 4u, 8u}) {
                if (k > lossy.max_parameter) continue;
                st.decals = name + ":" + std::to_string(k);
                const RenderRun r = render_with(decorated, st, frame);
                const ImageError e = image_error(r.image, exact.image);
                row("anyhit", st.decals, parameter, k, frame, r, e, r.decal_entries, r.decals_stats, r.decals_stats.build_ms,
                    st.hbig.resolution);
                anyhit_curve[name + ":" + parameter + ", RMSE against " + subject].push_back({double(k), e.rmse});
            }
        }
    }
    // (d) HBIG resolution: build time, memory, candidates and render time.
    {
        const LoadedScene many(scattered_scene(o.work, o.scene, o.quick ? 1024 : 65536, 0), o.threads());
        Strategies st = strategies(o);
        std::optional<RenderRun> reference;
        const std::vector<std::uint32_t> resolutions =
            o.quick ? std::vector<std::uint32_t>{32, 128} : std::vector<std::uint32_t>{32, 64, 128, 256, 512, 1024, 2048};
        for (std::uint32_t res : resolutions) {
            st.hbig.resolution = res;
            RenderRun r = render_with(many, st, frame);
            const ImageError e = reference ? image_error(r.image, reference->image) : ImageError{0, 0, true};
            row("resolution", subject, "R", res, frame, r, e, r.light_entries, r.lights_stats, r.lights_build_ms, res);
            resolution_curve["render ms"].push_back({double(res), r.render_ms});
            resolution_curve["build ms x 10"].push_back({double(res), 10.0 * r.lights_build_ms});
            resolution_curve["candidates per point"].push_back({double(res), r.candidates_per_point()});
            if (!reference) reference = std::move(r);
        }
    }
    nlohmann::json context = o.context();
    context["lights"] = o.lights;
    context["decals"] = o.decals;
    context["frame"] = frame_json(frame);
    context["reference_cutoff"] = kDefaultLightCutoff * o.reference_cutoff;
    Output out(o);
    out.plot("cutoff", "Light cutoff: RMSE against a smaller cutoff's image", "render ms", "RMSE", cutoff_curve, false, true);
    out.plot("sampling", "All against one light per shading point", "render ms", "RMSE", sampling_curves, true, true);
    out.plot("anyhit", "Lossy decal strategies against the exact decals", "K", "RMSE", anyhit_curve, true, false);
    out.plot("resolution", "HBIG resolution", "R (slabs per axis)", "", resolution_curve, true, true);
    out.write(table, context);
    return 0;
}

}  // namespace

void add_error_study(CLI::App* cmd, int& status)
{
    ErrorOptions& o = study_options(cmd, status, &run_error);
    add_render_study_options(cmd, o);
    cmd->add_option("--lights", o.lights, "Scattered lights")->capture_default_str();
    cmd->add_option("--decals", o.decals, "Scattered decals (embree-anyhit:K study)")->capture_default_str();
    cmd->add_option("--reference-cutoff", o.reference_cutoff, "The cutoff study's reference cutoff, as a fraction of the default")
        ->check(CLI::Range(1e-3f, 1.0f))
        ->capture_default_str();
}

}  // namespace hbig::bench
