#include "render/environment.h"

#include <hbig/error.h>

#include "util/image_io.h"

#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>

namespace hbig {
namespace {

constexpr float kPi = glm::pi<float>();

/// Larger images are refused: 2^26 texels is a 16k x 4k lat-long map, 768 MiB as float RGB.
constexpr std::uint64_t kMaxTexels = std::uint64_t(1) << 26;

float max_channel(glm::vec3 c) { return std::max({c.r, c.g, c.b}); }

/// The index i with cdf[i] <= x < cdf[i + 1] in a non-decreasing run of
/// running sums, skipping empty intervals; cdf.front() = 0, cdf.back() > x.
std::size_t find_interval(const float* cdf, std::size_t n, float x)
{
    const float* it = std::upper_bound(cdf + 1, cdf + n + 1, x);
    std::size_t i = std::size_t(it - cdf) - 1;
    i = std::min(i, n - 1);
    while (i > 0 && !(cdf[i + 1] > cdf[i])) --i;  // x at the very top of a trailing empty run
    return i;
}

std::string describe_color(glm::vec3 c)
{
    char buf[96];
    std::snprintf(buf, sizeof buf, "color %g,%g,%g", double(c.r), double(c.g), double(c.b));
    return buf;
}

}  // namespace

glm::vec2 Environment::direction_to_uv(glm::vec3 d)
{
    const float u = 0.5f + std::atan2(d.x, -d.z) / (2.0f * kPi);
    const float v = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
    return {u - std::floor(u), v};
}

glm::vec3 Environment::uv_to_direction(glm::vec2 uv)
{
    const float phi = (uv.x - 0.5f) * 2.0f * kPi, theta = uv.y * kPi;
    const float s = std::sin(theta);
    return {s * std::sin(phi), std::cos(theta), -s * std::cos(phi)};
}

std::shared_ptr<const Environment> Environment::constant(glm::vec3 radiance)
{
    std::shared_ptr<Environment> e(new Environment);
    e->constant_ = true;
    e->texels_ = {glm::max(radiance, glm::vec3(0.0f))};
    e->total_ = max_channel(e->texels_[0]);
    e->description_ = describe_color(radiance);
    return e;
}

std::shared_ptr<const Environment> Environment::image(int width, int height, std::vector<glm::vec3> texels)
{
    return make_image(width, height, std::move(texels), "image " + std::to_string(width) + "x" + std::to_string(height));
}

std::shared_ptr<Environment> Environment::make_image(int width, int height, std::vector<glm::vec3> texels, std::string description)
{
    std::shared_ptr<Environment> e(new Environment);
    e->width_ = width;
    e->height_ = height;
    e->texels_ = std::move(texels);
    e->description_ = std::move(description);
    e->build_distribution();
    return e;
}

std::shared_ptr<const Environment> Environment::load(const std::filesystem::path& file, float intensity,
                                                     std::vector<std::string>* warnings)
{
    const std::string name = file.string();
    if (!std::isfinite(intensity) || intensity < 0) throw Error("--env-intensity: must be finite and non-negative");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) throw Error(name + ": environment image not found");
    // The header is checked before any pixel is decoded.
    ImageRead image;
    const std::string why = read_image(
        name,
        [&](const ImageInfo& info) {
            if (info.width <= 0 || info.height <= 0 || info.depth != 1) throw Error(name + ": environment image must be a 2D image");
            if (std::uint64_t(info.width) * std::uint64_t(info.height) > kMaxTexels)
                throw Error(name + ": environment image " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                            " is larger than " + std::to_string(kMaxTexels) + " texels");
            const int nch = info.channels;
            if (nch != 1 && nch != 3 && nch != 4)
                throw Error(name + ": environment image must have 1, 3 or 4 channels, not " + std::to_string(nch));
            return std::min(nch, 3);
        },
        image);
    if (!why.empty()) throw Error(name + ": cannot read the environment image (" + why + ")");
    const ImageInfo& spec = image.info;
    const int used = image.read;
    const std::vector<float>& pixels = image.pixels;

    std::vector<glm::vec3> texels(std::size_t(spec.width) * std::size_t(spec.height));
    std::size_t negative = 0;
    for (std::size_t i = 0; i < texels.size(); ++i) {
        glm::vec3 c = used == 1 ? glm::vec3(pixels[i]) : glm::vec3(pixels[i * 3], pixels[i * 3 + 1], pixels[i * 3 + 2]);
        for (int k = 0; k < 3; ++k) {
            if (!std::isfinite(c[k]))
                throw Error(name + ": environment texel (" + std::to_string(i % std::size_t(spec.width)) + ", " +
                            std::to_string(i / std::size_t(spec.width)) + ") is not finite");
            if (c[k] < 0) {
                c[k] = 0;
                ++negative;
            }
        }
        texels[i] = c * intensity;
        if (!std::isfinite(max_channel(texels[i]))) throw Error(name + ": environment radiance times --env-intensity is not finite");
    }
    if (negative && warnings) warnings->push_back(name + ": " + std::to_string(negative) + " negative environment values clamped to 0");
    return make_image(spec.width, spec.height, std::move(texels), name);
}

void Environment::build_distribution()
{
    const std::size_t w = std::size_t(width_), h = std::size_t(height_);
    weights_.assign(w * h, 0.0f);
    row_cdf_.assign((w + 1) * h, 0.0f);
    marginal_cdf_.assign(h + 1, 0.0f);
    // Largest channel per texel, then its max over each texel's 3x3
    // neighbourhood (wrapping in u, clamped in v): the bilinear lookup
    // anywhere inside a texel reads only those.
    std::vector<float> m(w * h);
    for (std::size_t i = 0; i < m.size(); ++i) m[i] = max_channel(texels_[i]);
    double total = 0;
    for (std::size_t y = 0; y < h; ++y) {
        const float sin_theta = std::sin((float(y) + 0.5f) / float(h) * kPi);
        double run = 0;
        for (std::size_t x = 0; x < w; ++x) {
            float v = 0;
            for (std::size_t dy = 0; dy < 3; ++dy) {
                const std::size_t yy = std::min(h - 1, (y + dy == 0) ? 0 : y + dy - 1);
                for (std::size_t dx = 0; dx < 3; ++dx) v = std::max(v, m[yy * w + (x + w + dx - 1) % w]);
            }
            weights_[y * w + x] = v * sin_theta;
            run += double(weights_[y * w + x]);
            row_cdf_[y * (w + 1) + x + 1] = float(run);
        }
        total += run;
        marginal_cdf_[y + 1] = float(total);
    }
    total_ = float(total);
}

glm::vec3 Environment::texel(int x, int y) const
{
    x = ((x % width_) + width_) % width_;
    y = std::clamp(y, 0, height_ - 1);
    return texels_[std::size_t(y) * std::size_t(width_) + std::size_t(x)];
}

glm::vec3 Environment::radiance(glm::vec3 d) const
{
    if (constant_) return texels_[0];
    const glm::vec2 uv = direction_to_uv(d);
    const float x = uv.x * float(width_) - 0.5f, y = uv.y * float(height_) - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y);
    const int ix = int(fx), iy = int(fy);
    const float tx = x - fx, ty = y - fy;
    return glm::mix(glm::mix(texel(ix, iy), texel(ix + 1, iy), tx), glm::mix(texel(ix, iy + 1), texel(ix + 1, iy + 1), tx), ty);
}

EnvironmentSample Environment::sample(float u0, float u1) const
{
    EnvironmentSample s;
    if (black()) return s;
    if (constant_) {
        const float z = 1.0f - 2.0f * u0, r = std::sqrt(std::max(0.0f, 1.0f - z * z)), phi = 2.0f * kPi * u1;
        s.wi = {r * std::cos(phi), z, r * std::sin(phi)};
        s.radiance = texels_[0];
        s.pdf = 1.0f / (4.0f * kPi);
        return s;
    }
    const std::size_t w = std::size_t(width_), h = std::size_t(height_);
    // Row by the marginal, then the texel in the row, then uniformly inside it.
    const float r = u1 * total_;
    const std::size_t y = find_interval(marginal_cdf_.data(), h, r);
    const float row_total = marginal_cdf_[y + 1] - marginal_cdf_[y];
    const float fy = std::clamp((r - marginal_cdf_[y]) / row_total, 0.0f, std::nextafter(1.0f, 0.0f));
    const float* row = row_cdf_.data() + y * (w + 1);
    const float c = u0 * row[w];
    const std::size_t x = find_interval(row, w, c);
    const float weight = row[x + 1] - row[x];
    const float fx = std::clamp((c - row[x]) / weight, 0.0f, std::nextafter(1.0f, 0.0f));
    const glm::vec2 uv((float(x) + fx) / float(w), (float(y) + fy) / float(h));
    const float sin_theta = std::sin(uv.y * kPi);
    if (!(sin_theta > 0.0f) || !(weight > 0.0f)) return s;
    s.wi = uv_to_direction(uv);
    s.radiance = radiance(s.wi);
    s.pdf = weight * float(w * h) / total_ / (2.0f * kPi * kPi * sin_theta);
    return s;
}

float Environment::pdf(glm::vec3 d) const
{
    if (black()) return 0.0f;
    if (constant_) return 1.0f / (4.0f * kPi);
    const glm::vec2 uv = direction_to_uv(d);
    const float sin_theta = std::sin(uv.y * kPi);
    if (!(sin_theta > 0.0f)) return 0.0f;
    const int x = std::min(width_ - 1, int(uv.x * float(width_))), y = std::min(height_ - 1, int(uv.y * float(height_)));
    const float weight = weights_[std::size_t(y) * std::size_t(width_) + std::size_t(x)];
    return weight * float(std::size_t(width_) * std::size_t(height_)) / total_ / (2.0f * kPi * kPi * sin_theta);
}

}  // namespace hbig
