#include "tracer_util.h"

#include "scene/gltf_loader.h"
#include "scene/gltf_model.h"
#include "scenegen/mesh_builder.h"
#include "scenegen/scenes.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

namespace hbig::test {

std::filesystem::path fresh_dir()
{
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::filesystem::path dir =
        std::filesystem::path(HBIG_TEST_TMP) / "tracer" / (std::string(info->test_suite_name()) + "." + info->name());
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

int run_hbig(const std::string& args, std::string* err)
{
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string log = (std::filesystem::path(HBIG_TEST_TMP) / "tracer" /
                             (std::string(info->test_suite_name()) + "." + info->name() + ".stderr.txt"))
                                .string();
    std::filesystem::create_directories(std::filesystem::path(HBIG_TEST_TMP) / "tracer");
    const std::string cmd = std::string(HBIG_EXE) + " " + args + " > /dev/null 2> " + log;
    const int raw = std::system(cmd.c_str());
    if (err) {
        std::ifstream in(log);
        std::stringstream ss;
        ss << in.rdbuf();
        *err = ss.str();
    }
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

void write_text(const std::filesystem::path& file, const std::string& text)
{
    std::ofstream(file, std::ios::binary) << text;
}

void write_bytes(const std::filesystem::path& file, const std::vector<unsigned char>& bytes)
{
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

bool write_test_image(const std::filesystem::path& file, int width, int height, int channels, PixelFormat format, const void* data,
                      std::string* why)
{
    ImageWrite w;
    w.path = file.string();
    w.width = width;
    w.height = height;
    w.channels = channels;
    w.data_format = format;
    w.data = data;
    const std::string error = write_image(w);
    if (why) *why = error;
    return error.empty();
}

int add_float_accessor(tinygltf::Model& m, const void* data, std::size_t bytes, int type, std::size_t count)
{
    const std::size_t offset = m.buffers[0].data.size();
    const auto* b = static_cast<const unsigned char*>(data);
    m.buffers[0].data.insert(m.buffers[0].data.end(), b, b + bytes);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = offset;
    view.byteLength = bytes;
    m.bufferViews.push_back(view);
    tinygltf::Accessor acc;
    acc.bufferView = int(m.bufferViews.size() - 1);
    acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    acc.type = type;
    acc.count = count;
    m.accessors.push_back(acc);
    return int(m.accessors.size() - 1);
}

std::string base64(const std::vector<unsigned char>& b)
{
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t i = 0; i < b.size(); i += 3) {
        const std::uint32_t v = (std::uint32_t(b[i]) << 16) | (i + 1 < b.size() ? std::uint32_t(b[i + 1]) << 8 : 0u) |
                                (i + 2 < b.size() ? std::uint32_t(b[i + 2]) : 0u);
        out += k[(v >> 18) & 63];
        out += k[(v >> 12) & 63];
        out += i + 1 < b.size() ? k[(v >> 6) & 63] : '=';
        out += i + 2 < b.size() ? k[v & 63] : '=';
    }
    return out;
}

std::vector<unsigned char> make_glb(const std::string& json, const std::vector<unsigned char>& bin)
{
    std::string j = json;
    while (j.size() % 4) j += ' ';
    std::vector<unsigned char> b = bin;
    while (b.size() % 4) b.push_back(0);
    std::vector<unsigned char> out;
    const auto u32 = [&](std::uint32_t v) {
        for (int k = 0; k < 4; ++k) out.push_back((unsigned char)(v >> (8 * k)));
    };
    const std::uint32_t total = std::uint32_t(12 + 8 + j.size() + (bin.empty() ? 0 : 8 + b.size()));
    u32(0x46546C67);
    u32(2);
    u32(total);
    u32(std::uint32_t(j.size()));
    u32(0x4E4F534A);
    out.insert(out.end(), j.begin(), j.end());
    if (!bin.empty()) {
        u32(std::uint32_t(b.size()));
        u32(0x004E4942);
        out.insert(out.end(), b.begin(), b.end());
    }
    return out;
}

RenderJob render_job(const std::filesystem::path& file, const RenderRequest& r)
{
    RenderJob job;
    job.scene_file = file;
    job.frame = r.frame;
    job.integrator = r.integrator;
    job.light_sampling = r.sampling;
    job.threads = r.threads;
    job.lookups.lights = r.strategy;
    job.lookups.light_cutoff = r.cutoff;
    LookupOptions& lo = job.lookups.options;
    lo.backend = Backend::Cpu;
    lo.hbig.resolution = r.resolution;
    lo.hbig.sort = r.sort_on ? Toggle::On : Toggle::Off;
    lo.hbig.hierarchy = r.hierarchy_on ? Toggle::On : Toggle::Off;
    return job;
}

RenderImage render_file(const std::filesystem::path& file, const RenderRequest& r) { return render(render_job(file, r)).image; }

std::filesystem::path many_lights_scene(const std::filesystem::path& dir)
{
    write_gltf_model(make_cornell(), dir / "cornell.glb");
    tinygltf::Model model = load_gltf_model(dir / "cornell.glb");
    scatter_lights(model, load_scene(dir / "cornell.glb"), 2048, 11, 24.0f, 5.0f / 256.0f);
    write_gltf_model(model, dir / "many.glb");
    return dir / "many.glb";
}

std::filesystem::path ranged_lights_scene(const std::filesystem::path& dir)
{
    const std::filesystem::path cornell = std::filesystem::path(HBIG_SOURCE_DIR) / "scenes" / "cornell" / "cornell.glb";
    tinygltf::Model model = load_gltf_model(cornell);
    scatter_lights(model, load_scene(cornell), 512, 3, 24.0f, 5.0f / 256.0f, /*ranged=*/true);
    write_gltf_model(model, dir / "ranged.glb");
    return dir / "ranged.glb";
}

void expect_same_image(const RenderImage& a, const RenderImage& b, const std::string& what)
{
    EXPECT_EQ(a.rgba, b.rgba) << what;
    EXPECT_EQ(a.albedo, b.albedo) << what;
    EXPECT_EQ(a.normal, b.normal) << what;
    EXPECT_EQ(a.depth, b.depth) << what;
    EXPECT_EQ(a.in_range, b.in_range) << what;
}

std::size_t file_count(const std::filesystem::path& dir)
{
    std::size_t n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.is_regular_file() ? 1 : 0;
    return n;
}

double mean_red(const RenderImage& img)
{
    double sum = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4) sum += img.rgba[i];
    return sum / double(img.rgba.size() / 4);
}

double rmse(const RenderImage& a, const RenderImage& b)
{
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) {
        if (i % 4 == 3) continue;
        const double d = double(a.rgba[i]) - b.rgba[i];
        sum += d * d;
        ++n;
    }
    return std::sqrt(sum / double(n));
}

std::filesystem::path lit_plane(const std::filesystem::path& dir, int n)
{
    GltfBuilder g;
    MeshBuilder plane;
    plane.add_quad({-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, {-20, 0, -20});
    MaterialDesc m{"diffuse", {0.5f, 0.5f, 0.5f, 1.0f}, 0.0f, 1.0f, {}};
    m.specular = 0.0f;
    g.add_mesh("plane", plane, g.add_material(m));
    g.add_camera("top", {0.0f, 14.0f, 6.0f}, {0.0f, 0.0f, 0.0f}, 1.2f, 1.0f);
    std::mt19937_64 rng(41);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < n; ++i) {
        const glm::vec3 p(30.0f * u(rng) - 15.0f, 0.5f + 3.5f * u(rng), 30.0f * u(rng) - 15.0f);
        const glm::vec3 color(0.3f + 0.7f * u(rng), 0.3f + 0.7f * u(rng), 0.3f + 0.7f * u(rng));
        const float intensity = 0.05f + 0.5f * u(rng);
        if (i % 3 == 0)
            g.add_spot_light("spot" + std::to_string(i), p, {u(rng) - 0.5f, -1.0f, u(rng) - 0.5f}, color, intensity, 0.3f, 0.9f);
        else
            g.add_point_light("point" + std::to_string(i), p, color, intensity);
    }
    write_gltf_model(g.model(), dir / "lit_plane.glb");
    return dir / "lit_plane.glb";
}

RenderRequest plane_request()
{
    RenderRequest r;
    r.frame.width = r.frame.height = 32;
    r.frame.spp = 1;
    r.frame.jitter = false;
    r.integrator.max_depth = 0;
    r.cutoff = 0.0f;
    r.strategy = "hbig";
    return r;
}

}  // namespace hbig::test
