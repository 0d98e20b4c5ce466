// The project's decal textures and the glTF pieces of a decal node.
#include "scenegen/decals.h"

#include "scene/decal.h"
#include "util/atomic_file.h"

#include "util/image_io.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

namespace hbig {
namespace {

/// (grey level, alpha) of a pattern at (x, y) in [0, 1]^2, y = 0 on the first row.
using Shader = std::function<glm::vec2(float x, float y)>;

float soft(float d, float width) { return std::clamp(0.5f - d / width, 0.0f, 1.0f); }

bool in_rect(float x, float y, float x0, float y0, float x1, float y1) { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }

glm::vec2 splat(float x, float y)
{
    const float dx = x - 0.5f, dy = y - 0.5f, d = std::sqrt(dx * dx + dy * dy), a = std::atan2(dy, dx);
    const float r = 0.34f + 0.07f * std::sin(5.0f * a) + 0.04f * std::sin(9.0f * a + 1.0f);
    return {1.0f - 0.4f * d, soft(d - r, 0.04f)};
}

glm::vec2 stripes(float x, float y)
{
    // Diagonal (x + y) stripes inside a frame: a mirror image runs the other way.
    if (!in_rect(x, y, 0.05f, 0.05f, 0.95f, 0.95f)) return {0.0f, 0.0f};
    const float t = (x + y) * 4.0f;
    return {t - std::floor(t) < 0.5f ? 1.0f : 0.1f, 1.0f};
}

glm::vec2 arrow(float x, float y)
{
    // Points to the first row; a bar on the left tells a mirror image.
    const bool shaft = in_rect(x, y, 0.44f, 0.35f, 0.56f, 0.9f);
    const bool head = y >= 0.08f && y <= 0.4f && std::fabs(x - 0.5f) <= (y - 0.08f) * 0.75f;
    const bool bar = in_rect(x, y, 0.08f, 0.1f, 0.16f, 0.9f);
    return {1.0f, shaft || head || bar ? 1.0f : 0.0f};
}

glm::vec2 digit(float x, float y)
{
    // A seven-segment "2" and a notch in the top-right corner.
    constexpr float l = 0.3f, r = 0.7f, t = 0.15f, m = 0.5f, b = 0.85f, w = 0.07f;
    const bool a = in_rect(x, y, l, t - w, r, t + w), upper_right = in_rect(x, y, r - w, t, r + w, m);
    const bool g = in_rect(x, y, l, m - w, r, m + w), lower_left = in_rect(x, y, l - w, m, l + w, b);
    const bool d = in_rect(x, y, l, b - w, r, b + w), notch = in_rect(x, y, 0.84f, 0.02f, 0.98f, 0.16f);
    return {1.0f, a || upper_right || g || lower_left || d || notch ? 1.0f : 0.0f};
}

Shader shader(DecalPattern p)
{
    switch (p) {
        case DecalPattern::Splat: return splat;
        case DecalPattern::Stripes: return stripes;
        case DecalPattern::Arrow: return arrow;
        case DecalPattern::Digit: return digit;
    }
    return splat;
}

std::uint8_t byte(float v) { return std::uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

}  // namespace

const char* decal_pattern_name(DecalPattern p)
{
    switch (p) {
        case DecalPattern::Splat: return "splat";
        case DecalPattern::Stripes: return "stripes";
        case DecalPattern::Arrow: return "arrow";
        case DecalPattern::Digit: return "digit";
    }
    return "splat";
}

DecalImage make_decal_image(DecalPattern pattern, int size)
{
    DecalImage im{size, size, std::vector<std::uint8_t>(std::size_t(size) * std::size_t(size) * 4)};
    const Shader f = shader(pattern);
    // 2x2 supersampling for smooth edges.
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
            glm::vec2 sum(0.0f);
            for (int s = 0; s < 4; ++s)
                sum += f((float(i) + 0.25f + 0.5f * float(s & 1)) / float(size), (float(j) + 0.25f + 0.5f * float(s >> 1)) / float(size));
            const glm::vec2 v = sum * 0.25f;
            std::uint8_t* px = &im.rgba[(std::size_t(j) * std::size_t(size) + std::size_t(i)) * 4];
            px[0] = px[1] = px[2] = byte(v.x);
            px[3] = byte(v.y);
        }
    return im;
}

int add_decal_node(tinygltf::Model& model, const DecalNode& d)
{
    tinygltf::Value::Object ext;
    ext["baseColorFactor"] = tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(double(d.color.r)), tinygltf::Value(double(d.color.g)),
                                                                    tinygltf::Value(double(d.color.b)), tinygltf::Value(double(d.color.a))});
    if (d.texture >= 0) {
        tinygltf::Value::Object info;
        info["index"] = tinygltf::Value(d.texture);
        ext["baseColorTexture"] = tinygltf::Value(info);
    }
    if (d.roughness) ext["roughnessFactor"] = tinygltf::Value(double(*d.roughness));
    if (d.metallic) ext["metallicFactor"] = tinygltf::Value(double(*d.metallic));
    if (d.order != 0) ext["order"] = tinygltf::Value(d.order);
    tinygltf::Node node;
    node.name = d.name;
    const float* m = glm::value_ptr(d.transform);
    node.matrix.assign(m, m + 16);
    node.extensions[kDecalExtension] = tinygltf::Value(ext);
    model.nodes.push_back(std::move(node));
    if (model.scenes.empty()) {
        model.scenes.emplace_back();
        model.defaultScene = 0;
    }
    model.scenes[std::size_t(std::max(0, model.defaultScene))].nodes.push_back(int(model.nodes.size() - 1));
    if (std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), kDecalExtension) == model.extensionsUsed.end())
        model.extensionsUsed.push_back(kDecalExtension);
    return int(model.nodes.size() - 1);
}

int add_decal_texture(tinygltf::Model& model, const DecalImage& image, const std::string& name, bool nearest)
{
    tinygltf::Image im;
    im.name = name;
    im.width = image.width;
    im.height = image.height;
    im.component = 4;
    im.bits = 8;
    im.pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    im.image = image.rgba;
    im.mimeType = "image/png";  // the writer embeds it as a PNG
    model.images.push_back(std::move(im));
    tinygltf::Sampler s;
    s.wrapS = s.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    s.magFilter = nearest ? TINYGLTF_TEXTURE_FILTER_NEAREST : TINYGLTF_TEXTURE_FILTER_LINEAR;
    s.minFilter = nearest ? TINYGLTF_TEXTURE_FILTER_NEAREST : TINYGLTF_TEXTURE_FILTER_LINEAR;
    model.samplers.push_back(s);
    tinygltf::Texture t;
    t.name = name;
    t.source = int(model.images.size() - 1);
    t.sampler = int(model.samplers.size() - 1);
    model.textures.push_back(t);
    return int(model.textures.size() - 1);
}

void write_decal_textures(const std::filesystem::path& dir, int size)
{
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw OutputError(dir.string() + ": cannot create the folder (" + ec.message() + ")");
    for (DecalPattern p : kDecalPatterns) {
        const DecalImage im = make_decal_image(p, size);
        const std::filesystem::path file = dir / (std::string("decal_") + decal_pattern_name(p) + ".png");
        AtomicOutput out(file);
        ImageWrite w;
        w.path = out.temp_path();
        w.format = "png";
        w.width = im.width;
        w.height = im.height;
        w.channels = 4;
        w.alpha_channel = 3;
        w.data_format = PixelFormat::UInt8;
        w.data = im.rgba.data();
        if (const std::string why = write_image(w); !why.empty()) throw OutputError(file.string() + ": cannot write PNG (" + why + ")");
        out.commit();
    }
}

}  // namespace hbig
