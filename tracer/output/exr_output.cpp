#include "output/exr_output.h"

#include "util/image_io.h"

#include <algorithm>
#include <filesystem>
#include <cmath>

namespace hbig {

namespace {

float seconds(double ms) { return float(ms / 1000.0); }

}  // namespace


std::string views_name(const Frame& f) { return std::to_string(f.view_cols) + "x" + std::to_string(f.view_rows); }

ExrMetadata render_metadata(const RenderJob& job, const RenderResult& r)
{
    const std::optional<LookupStats>& ls = r.lights.stats;
    const std::optional<LookupStats>& ds = r.decals.stats;
    const bool decals = r.decals_in_scene > 0;
    ExrMetadata meta;
    meta.floats = {{"renderTimeSeconds", seconds(r.times.render)},
                   {"hbig:viewOffset", job.frame.view_offset},
                   {"hbig:time:load_s", seconds(r.times.load)},
                   {"hbig:time:bvh_s", seconds(r.times.bvh)},
                   {"hbig:time:lights_build_s", seconds(r.times.lights)},
                   {"hbig:time:render_s", seconds(r.times.render)},
                   {"hbig:lightCutoff", r.light_cutoff}};
    if (r.counters.light_passes > 0) meta.floats.push_back({"hbig:time:light_pass_builds_s", seconds(r.counters.light_pass_ms)});
    if (decals) meta.floats.push_back({"hbig:time:decals_build_s", seconds(r.times.decals)});
    if (ls)
        meta.floats.insert(meta.floats.end(), {{"hbig:time:hbig_sort_ms", float(ls->phases.sort_ms)},
                                               {"hbig:time:hbig_ranges_ms", float(ls->phases.ranges_ms)},
                                               {"hbig:time:hbig_bitmask_ms", float(ls->phases.bitmask_ms)},
                                               {"hbig:time:hbig_hierarchy_ms", float(ls->phases.hierarchy_ms)}});
    meta.ints = {{"samplesPerPixel", job.frame.spp},
                 {"hbig:maxDepth", job.integrator.max_depth},
                 {"hbig:lightSamples", r.light_samples},
                 {"hbig:lightCount", int(r.lights_in_scene)},
                 {"hbig:lightEntries", int(r.lights.entries)},
                 {"hbig:directionalLights", int(r.directional_lights)}};
    if (!r.environment.empty()) meta.floats.push_back({"hbig:environmentIntensity", job.environment.intensity});
    if (decals)
        meta.ints.insert(meta.ints.end(), {{"hbig:decalCount", int(r.decals_in_scene)},
                                           {"hbig:decalEntries", int(r.decals.entries)},
                                           {"hbig:decalsDropped", int(std::min<std::uint64_t>(r.counters.paths.decals_dropped, 0x7fffffff))}});
    meta.strings = {{"hbig:version", HBIG_VERSION},
                    {"hbig:scene", job.scene_file.empty() ? r.scene : job.scene_file.string()},
                    {"hbig:camera", r.camera},
                    {"hbig:lights", r.lights.strategy},
                    {"hbig:lightSampling", r.light_sampling},
                    {"hbig:estimator", r.unbiased ? std::string("unbiased") : "biased: " + r.bias},
                    {"hbig:lightUnits", light_units_name(r.light_units)},
                    {"hbig:environment", r.environment.empty() ? std::string("none") : r.environment},
                    {"hbig:views", views_name(job.frame)},
                    {"hbig:shadows", job.integrator.shadows ? "on" : "off"},
                    {"hbig:shadeCandidates", job.light_sampling.shade_candidates ? "on" : "off"},
                    {"hbig:build", ls ? ls->backend : std::string("none")},
                    {"hbig:seed", std::to_string(job.frame.seed)},
                    {"hbig:decals", decals ? r.decals.strategy : std::string("none")},
                    {"hbig:decalBuild", ds ? ds->backend : std::string("none")},
                    {"software", std::string("hbig ") + HBIG_VERSION}};
    meta.matrices = {{"worldToCamera", r.world_to_camera}, {"worldToNDC", r.world_to_ndc}};
    return meta;
}


std::size_t write_exr(AtomicOutput& out, const RenderImage& image, const ExrLayers& layers, const ExrMetadata& metadata)
{
    const PixelBounds& b = image.bounds;
    std::vector<std::string> names{"R", "G", "B", "A"};
    std::vector<std::pair<const std::vector<float>*, int>> sources;  // (layer, component)
    for (int c = 0; c < 4; ++c) sources.emplace_back(&image.rgba, c);
    const auto add = [&](const std::vector<float>& layer, std::initializer_list<const char*> channels) {
        int c = 0;
        for (const char* n : channels) {
            names.emplace_back(n);
            sources.emplace_back(&layer, c++);
        }
    };
    if (layers.albedo) add(image.albedo, {"Albedo.R", "Albedo.G", "Albedo.B"});
    if (layers.normal) add(image.normal, {"N.X", "N.Y", "N.Z"});
    if (layers.depth) add(image.depth, {"Z"});
    if (layers.lights) {
        add(image.candidates, {"LightCandidates"});
        add(image.in_range, {"LightsInRange"});
        if (!image.sun.empty()) add(image.sun, {"Sun.R", "Sun.G", "Sun.B"});
        if (!image.environment.empty()) add(image.environment, {"Environment.R", "Environment.G", "Environment.B"});
    }
    if (layers.decals && !image.decals.empty()) {
        add(image.decals, {"Decals"});
        add(image.decals_dropped, {"DecalsDropped"});
    }
    const std::size_t nch = names.size(), pixels = std::size_t(b.width()) * std::size_t(b.height());
    std::vector<float> data(pixels * nch);
    for (std::size_t ch = 0; ch < nch; ++ch) {
        const std::vector<float>& layer = *sources[ch].first;
        const std::size_t stride = layer.size() / std::max<std::size_t>(pixels, 1), comp = std::size_t(sources[ch].second);
        for (std::size_t p = 0; p < pixels; ++p) data[p * nch + ch] = layer[p * stride + comp];
    }

    std::size_t clamped = 0;
    if (layers.half_beauty) {
        constexpr float kHalfMax = 65504.0f;
        for (std::size_t p = 0; p < pixels; ++p)
            for (std::size_t c = 0; c < 4; ++c) {
                float& v = data[p * nch + c];
                if (std::fabs(v) > kHalfMax || std::isnan(v)) {
                    v = std::isnan(v) ? 0.0f : std::copysign(kHalfMax, v);
                    ++clamped;
                }
            }
    }

    ImageWrite w;
    w.path = out.temp_path();
    w.format = "openexr";  // by name: the temporary of `-` has no extension
    w.width = b.width();
    w.height = b.height();
    w.channels = int(nch);
    w.x = b.x0;
    w.y = b.y0;
    w.full_width = image.full_width;
    w.full_height = image.full_height;
    w.channel_names = names;
    if (layers.half_beauty) {
        w.channel_formats.assign(nch, PixelFormat::Float);
        for (std::size_t c = 0; c < 4; ++c) w.channel_formats[c] = PixelFormat::Half;
    }
    w.alpha_channel = 3;
    w.z_channel = layers.depth ? int(std::find(names.begin(), names.end(), "Z") - names.begin()) : -1;
    w.compression = "zip";
    w.attributes = &metadata;
    w.data_format = PixelFormat::Float;
    w.data = data.data();
    if (const std::string why = write_image(w); !why.empty())
        throw OutputError(out.target().string() + ": cannot write EXR (" + why + ")");
    out.commit();
    return clamped;
}

float ExrImage::at(int i, int j, const std::string& name) const
{
    const auto it = std::find(channels.begin(), channels.end(), name);
    if (it == channels.end()) throw OutputError("no channel " + name);
    return pixels[(std::size_t(j) * std::size_t(width) + std::size_t(i)) * channels.size() + std::size_t(it - channels.begin())];
}

ExrImage read_exr(const std::string& path)
{
    ImageRead r;
    if (const std::string why = read_image(path, nullptr, r); !why.empty()) throw OutputError(path + ": cannot read (" + why + ")");
    ExrImage img;
    img.width = r.info.width;
    img.height = r.info.height;
    img.x = r.info.x;
    img.y = r.info.y;
    img.full_width = r.info.full_width;
    img.full_height = r.info.full_height;
    img.channels = r.info.channel_names;
    img.pixels = std::move(r.pixels);
    img.attributes = std::move(r.info.attributes);
    return img;
}

bool complete_exr_frame(const std::string& path, int frame)
{
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return false;
    try {
        const ExrImage img = read_exr(path);  // held: integer() points into it
        const int* f = img.attributes.integer("hbig:frame");
        return f && *f == frame;
    } catch (const std::exception&) {
        return false;
    }
}

}  // namespace hbig
