// render/environment.h - the environment light (DESIGN.md §6, §7): a
// lat-long image (OpenEXR or Radiance .hdr, linear radiance) or a constant
// colour, scaled by an intensity, importance-sampled by a piecewise-constant
// 2D distribution over its texels. Like directional lights it is never a
// lookup entry: every shading point samples it once.
//
// Mapping (+Y up; the image's centre column looks down -Z, its right half
// towards +X; the top row is +Y): for a unit direction d,
//   u = 0.5 + atan2(d.x, -d.z) / (2 pi),   v = acos(d.y) / pi,
// (u, v) in [0, 1]^2 across the image, v = 0 the top row. Radiance is
// bilinear between texel centres, wrapping in u and clamped in v.
#pragma once

#include <glm/glm.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace hbig {

struct EnvironmentSample {
    glm::vec3 wi{0.0f};        ///< unit, towards the environment
    glm::vec3 radiance{0.0f};  ///< arriving along -wi
    float pdf = 0;             ///< solid-angle density; 0: no sample
};

class Environment {
public:
    /// A constant radiance from every direction (--env-color times --env-intensity).
    static std::shared_ptr<const Environment> constant(glm::vec3 radiance);
    /// A lat-long image read through OpenImageIO, times intensity. Throws
    /// Error (exit 2) naming the file for one that cannot be read, is not
    /// 1, 3 or 4 channels, is too large, or holds a non-finite texel;
    /// negative texels are clamped to 0 with one warning in *warnings.
    static std::shared_ptr<const Environment> load(const std::filesystem::path& file, float intensity,
                                                   std::vector<std::string>* warnings = nullptr);
    /// An image given in memory: width x height RGB texels (finite, non-negative), row-major, top row first.
    static std::shared_ptr<const Environment> image(int width, int height, std::vector<glm::vec3> texels);

    /// Radiance arriving along -d (d unit, pointing away from the scene).
    glm::vec3 radiance(glm::vec3 d) const;
    /// A direction drawn with density pdf(wi) from two uniforms in [0, 1).
    EnvironmentSample sample(float u0, float u1) const;
    /// The solid-angle density sample() draws d with.
    float pdf(glm::vec3 d) const;
    /// True when no direction carries radiance (nothing to sample).
    bool black() const { return total_ <= 0.0f; }
    /// "color R,G,B" or the file name, for metadata and the summary.
    const std::string& description() const { return description_; }

    static glm::vec2 direction_to_uv(glm::vec3 d);
    static glm::vec3 uv_to_direction(glm::vec2 uv);

private:
    Environment() = default;
    static std::shared_ptr<Environment> make_image(int width, int height, std::vector<glm::vec3> texels, std::string description);
    void build_distribution();
    glm::vec3 texel(int x, int y) const;

    bool constant_ = false;  ///< one radiance everywhere: uniform sphere sampling
    int width_ = 1, height_ = 1;
    std::vector<glm::vec3> texels_;  ///< radiance, width_ x height_, top row first
    /// The distribution: a texel's weight is the largest channel over the
    /// texels its bilinear footprint reaches (so every direction with
    /// radiance has density) times sin(theta) of its row's centre; per row
    /// the running sums of its weights (width_ + 1 each, from 0), over rows
    /// the running sums of row totals (height_ + 1).
    std::vector<float> weights_, row_cdf_, marginal_cdf_;
    float total_ = 0;  ///< sum of all weights
    std::string description_;
};

}  // namespace hbig
