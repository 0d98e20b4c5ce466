#include "bench/frames.h"

#include <sstream>

namespace hbig::bench {

void add_render_study_options(CLI::App* cmd, RenderStudyOptions& o, const LookupOptionSet& which)
{
    o.lookup.backend = Backend::Cpu;
    o.lookup.hbig.threads = 2;
    LookupOptionSet with_threads = which;
    with_threads.threads = "Build and render threads";
    add_study_options(cmd, o, with_threads);
    cmd->add_option("--work", o.work, "Folder for the scattered scenes (made once, reused)")->capture_default_str();
    cmd->add_option("--scene", o.scene, "Base scene to scatter into (default: the built-in atrium)");
    cmd->add_flag("--paper", o.paper, "The paper's sizes (1920x1080 frames, 16x8 quilts of 256x256)");
}

Strategies strategies(const RenderStudyOptions& o)
{
    Strategies st;
    st.backend = o.lookup.backend;
    st.vk_device = o.lookup.vk_device;
    st.hbig = o.lookup.hbig;
    return st;
}

Frame path_frame(const RenderStudyOptions& o)
{
    Frame f;
    f.width = o.quick ? 48 : o.paper ? 1920 : 480;
    f.height = o.quick ? 27 : o.paper ? 1080 : 270;
    f.threads = o.threads();
    f.integrator.max_depth = 1;
    return f;
}

Frame quilt_frame(const RenderStudyOptions& o)
{
    if (o.quick) return multiview_frame(16, 16, 4, 2, o.threads());
    if (o.paper) return multiview_frame(256, 256, 16, 8, o.threads());
    return multiview_frame(128, 128, 8, 4, o.threads());
}

std::string frame_name(const Frame& f)
{
    std::ostringstream s;
    if (f.cols * f.rows > 1) s << f.cols << "x" << f.rows << " views of ";
    s << f.width << "x" << f.height << ", " << f.spp << " spp, max depth " << f.integrator.max_depth
      << (f.integrator.shadows ? "" : ", no shadows") << (f.light_sampling.shade_candidates ? ", every candidate shaded" : "");
    return s.str();
}

nlohmann::json frame_json(const Frame& f)
{
    return {{"view_width", f.width},   {"view_height", f.height}, {"views", {f.cols, f.rows}},
            {"view_offset", f.offset}, {"spp", f.spp},            {"max_depth", f.integrator.max_depth},
            {"shadows", f.integrator.shadows}, {"shade_candidates", f.light_sampling.shade_candidates},
            {"light_sampling", f.light_sampling.sampler},
            {"light_samples", find_light_sampler(f.light_sampling.sampler)->samples(f.light_sampling)}};
}

}  // namespace hbig::bench
