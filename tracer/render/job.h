// render/job.h - what a render is asked to do (DESIGN.md §2): a RenderJob,
// the one description of a render from the command line to the renderer:
// the scene, camera, frame (or quilt), lookup strategies, light sampling,
// environment, integrator settings, threads and progress. render/session.h
// renders it; render/renderer.h reads its frame, integrator, threads and
// progress as they are.
#pragma once

#include "lights/light.h"
#include "lights/sampler_registry.h"
#include "lookup/lookup.h"
#include "lookup/registry.h"
#include "render/environment.h"
#include "render/image.h"
#include "render/integrator.h"
#include "scene/gltf_loader.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace hbig {

class PreparedScene;

/// The lookup strategies of a render and how to build them.
struct LookupChoice {
    Strategy lights{"hbig"};  ///< a registry strategy (lookup/registry.h) that serves lights
    /// One that serves decals (not built for a scene without decals); none:
    /// no decal structure at all, decals are not applied.
    std::optional<Strategy> decals{Strategy("hbig")};
    /// Builder, HBIG resolution, sort and hierarchy, Vulkan device, notices;
    /// the bounds and threads are set by the session.
    LookupOptions options;
    /// Radius of a light without `range` for the samplers that look lights
    /// up: sqrt(max(color * intensity) / cutoff) (stochastic light culling:
    /// at its random number 1); 0: no cutoff, such a light reaches every
    /// point unwindowed (the converged reference; every light is then a
    /// candidate everywhere). The light BVH never cuts such lights off.
    /// None: the light sampler's default (LightSamplerRow::default_cutoff).
    std::optional<float> light_cutoff;
};

/// The frame: one view or a quilt of views (DESIGN.md §7 `--views`), the window and the samples.
struct Frame {
    int width = 640, height = 360;     ///< of one view
    int view_cols = 1, view_rows = 1;  ///< quilt views, tiled row-major from the top-left
    float view_offset = 0.1f;          ///< distance between neighbouring views' cameras
    PixelBounds window;                ///< pixels of the whole quilt to render; empty: all
    int spp = 16;
    std::uint64_t seed = 0;
    bool jitter = true;  ///< false: every sample through the pixel centre
    int full_width() const { return width * view_cols; }
    int full_height() const { return height * view_rows; }
};

/// The environment light (DESIGN.md §6): a lat-long image or a constant
/// colour, times intensity; neither: none (black).
struct EnvironmentChoice {
    std::filesystem::path file;      ///< --env: OpenEXR or Radiance .hdr
    std::optional<glm::vec3> color;  ///< --env-color
    float intensity = 1.0f;          ///< --env-intensity
    /// One loaded before (renders many times over); wins over file and color.
    std::shared_ptr<const Environment> loaded;
    bool empty() const { return file.empty() && !color && !loaded; }
};

struct RenderJob {
    std::filesystem::path scene_file;            ///< loaded when scene is null
    std::shared_ptr<const PreparedScene> scene;  ///< a scene loaded before (rendered many times)
    SceneReading reading;  ///< how scene_file is read (--light-units); a loaded scene was read as it says
    std::string camera;  ///< a camera's name or index; empty: the first, or one framing the scene
    Frame frame;
    LookupChoice lookups;
    LightSamplingChoice light_sampling;  ///< the light sampler (lights/sampler_registry.h) and its options
    EnvironmentChoice environment;
    IntegratorSettings integrator;
    unsigned threads = 0;  ///< for the BVH, the lookup builds and the render; 0: all cores
    /// Called now and then with the fraction done (never concurrently).
    std::function<void(double)> progress;
};

}  // namespace hbig
