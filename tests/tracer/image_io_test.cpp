// util/image_io.h: images through the OpenImageIO plugin, loaded on first
// use; programs that touch no image do not load OpenImageIO at all.
#include "tracer_util.h"
#include "util/image_io.h"

#include <hbig/error.h>

#include <gtest/gtest.h>

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <link.h>

namespace hbig::test {
namespace {

/// True when a library whose file name contains name is loaded in this process.
bool loaded(const std::string& name)
{
    struct Find {
        const std::string* name;
        bool found;
    } find{&name, false};
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void* data) {
            auto* f = static_cast<Find*>(data);
            if (info->dlpi_name && std::string(info->dlpi_name).find(*f->name) != std::string::npos) f->found = true;
            return 0;
        },
        &find);
    return find.found;
}

TEST(ImageIo, OpenImageIoIsLoadedOnlyByTheFirstImageCall)
{
    // This suite's first test: nothing has touched an image yet (the test
    // program links the tracer, which does not link OpenImageIO).
    EXPECT_FALSE(loaded("libOpenImageIO")) << "linked into the program, or loaded before any image call";
    EXPECT_FALSE(loaded("libhbig_oiio"));
    const std::string path = image_io_plugin_path();
    EXPECT_TRUE(std::filesystem::exists(path)) << path;
    EXPECT_EQ(std::filesystem::path(path).filename(), "libhbig_oiio.so");
    EXPECT_TRUE(loaded("libhbig_oiio"));
    EXPECT_TRUE(loaded("libOpenImageIO"));
}

TEST(ImageIo, AnExrRoundTripKeepsWindowsChannelsFormatsAndAttributes)
{
    const auto dir = fresh_dir();
    constexpr int w = 5, h = 3, nch = 3;
    std::vector<float> data(w * h * nch);
    for (std::size_t i = 0; i < data.size(); ++i) data[i] = 0.1f * float(i) - 1.0f + 1e-4f;
    ImageAttributes attributes;
    attributes.strings = {{"hbig:test", "a string"}};
    attributes.floats = {{"hbig:real", 2.5f}};
    attributes.ints = {{"hbig:count", -7}};
    glm::mat4 m(0.0f);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m[c][r] = float(c * 4 + r) + 0.25f;
    attributes.matrices = {{"hbig:matrix", m}};
    ImageWrite write;
    write.path = (dir / "a.exr").string();
    write.width = w;
    write.height = h;
    write.channels = nch;
    write.x = 2;
    write.y = 4;
    write.full_width = 10;
    write.full_height = 9;
    write.channel_names = {"Half.X", "Y", "Z"};  // OpenEXR keeps its channels sorted by name
    write.channel_formats = {PixelFormat::Half, PixelFormat::Float, PixelFormat::Float};
    write.z_channel = 2;
    write.compression = "zip";
    write.attributes = &attributes;
    write.data = data.data();
    ASSERT_EQ(write_image(write), "");

    ImageRead r;
    ASSERT_EQ(read_image(write.path, nullptr, r), "");
    EXPECT_EQ(r.info.width, w);
    EXPECT_EQ(r.info.height, h);
    EXPECT_EQ(r.info.x, 2);
    EXPECT_EQ(r.info.y, 4);
    EXPECT_EQ(r.info.full_width, 10);
    EXPECT_EQ(r.info.full_height, 9);
    // The channels come back by name (OpenEXR and OpenImageIO order them their own way).
    ASSERT_EQ(r.read, nch);
    ASSERT_EQ(r.pixels.size(), data.size());
    for (int c = 0; c < nch; ++c) {
        const auto at = std::find(r.info.channel_names.begin(), r.info.channel_names.end(), write.channel_names[std::size_t(c)]);
        ASSERT_NE(at, r.info.channel_names.end()) << write.channel_names[std::size_t(c)];
        const std::size_t k = std::size_t(at - r.info.channel_names.begin());
        for (std::size_t p = 0; p < std::size_t(w * h); ++p) {
            const float want = data[p * nch + std::size_t(c)], got = r.pixels[p * nch + k];
            if (write.channel_formats[std::size_t(c)] == PixelFormat::Half)
                EXPECT_NEAR(got, want, 1e-3f * std::max(1.0f, std::fabs(want))) << c << " " << p;  // stored as half
            else
                EXPECT_EQ(got, want) << c << " " << p;
        }
    }
    const ImageAttributes& a = r.info.attributes;
    ASSERT_NE(a.string("hbig:test"), nullptr);
    EXPECT_EQ(*a.string("hbig:test"), "a string");
    ASSERT_NE(a.real("hbig:real"), nullptr);
    EXPECT_EQ(*a.real("hbig:real"), 2.5f);
    ASSERT_NE(a.integer("hbig:count"), nullptr);
    EXPECT_EQ(*a.integer("hbig:count"), -7);
    ASSERT_NE(a.matrix("hbig:matrix"), nullptr);
    EXPECT_EQ(*a.matrix("hbig:matrix"), m);
    EXPECT_FALSE(a.has("hbig:absent"));
}

TEST(ImageIo, TheReaderSeesTheHeaderFirstAndReadsOnlyWhatItAsksFor)
{
    const auto dir = fresh_dir();
    const unsigned char texels[2 * 2 * 4] = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255};  // opaque: PNG reads associate alpha
    ASSERT_TRUE(write_test_image(dir / "t.png", 2, 2, 4, PixelFormat::UInt8, texels));
    const std::string path = (dir / "t.png").string();

    ImageRead r;
    int seen = 0;
    ASSERT_EQ(read_image(path, [&](const ImageInfo& info) { seen = info.channels; return 3; }, r), "");
    EXPECT_EQ(seen, 4);
    ASSERT_EQ(r.read, 3);
    ASSERT_EQ(r.pixels.size(), 12u);
    EXPECT_EQ(r.pixels[0], 1.0f);
    EXPECT_EQ(r.pixels[4], 1.0f);   // second texel's green
    EXPECT_EQ(r.pixels[11], 1.0f);  // last texel's blue

    ASSERT_EQ(read_image(path, [](const ImageInfo&) { return 0; }, r), "");
    EXPECT_EQ(r.read, 0);
    EXPECT_TRUE(r.pixels.empty());
    EXPECT_EQ(r.info.width, 2);

    // A refusal thrown from the header check reaches the caller as thrown.
    EXPECT_THROW(read_image(path, [](const ImageInfo&) -> int { throw Error("refused"); }, r), Error);
}

TEST(ImageIo, FailuresAreReportedNotThrownOrCrashed)
{
    const auto dir = fresh_dir();
    ImageRead r;
    EXPECT_NE(read_image((dir / "missing.exr").string(), nullptr, r), "");
    write_text(dir / "junk.exr", "not an image at all");
    EXPECT_NE(read_image((dir / "junk.exr").string(), nullptr, r), "");

    const float pixel[3] = {1, 2, 3};
    ImageWrite w;
    w.path = (dir / "no_such_folder" / "a.exr").string();
    w.width = w.height = 1;
    w.channels = 3;
    w.data = pixel;
    EXPECT_NE(write_image(w), "");
    w.path = (dir / "a.unknownformat").string();
    EXPECT_NE(write_image(w), "");
    w.path = (dir / "a.exr").string();
    w.channel_names = {"R", "G"};  // three channels, two names
    EXPECT_NE(write_image(w), "");
    w.channel_names.clear();
    w.data = nullptr;
    EXPECT_NE(write_image(w), "");
    EXPECT_FALSE(std::filesystem::exists(dir / "a.exr"));
}

TEST(ImageIo, AMissingOrForeignPluginIsOneClearErrorAndNoOutput)
{
    // The plugin loads once per process: the program is run afresh for each.
    const auto dir = fresh_dir();
    const std::string scene = (std::filesystem::path(HBIG_SOURCE_DIR) / "scenes/cornell/cornell.glb").string();
    const auto render = [&](const std::string& plugin, std::string& err) {
        setenv("HBIG_OIIO_PLUGIN", plugin.c_str(), 1);
        const int rc = run_hbig("render " + scene + " -o " + (dir / "out.exr").string() + " --res 8x6 --spp 1 --build cpu", &err);
        unsetenv("HBIG_OIIO_PLUGIN");
        return rc;
    };
    std::string err;
    EXPECT_EQ(render((dir / "absent.so").string(), err), 2);
    EXPECT_NE(err.find("cannot load the OpenImageIO plugin"), std::string::npos) << err;
    EXPECT_NE(err.find("HBIG_OIIO_PLUGIN"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.exr"));

    // A shared library that is not the plugin (the C library is one).
    Dl_info info{};
    ASSERT_NE(dladdr(reinterpret_cast<void*>(&std::getenv), &info), 0);
    EXPECT_EQ(render(info.dli_fname, err), 2);
    EXPECT_NE(err.find("not this build's OpenImageIO plugin"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.exr"));

    EXPECT_EQ(render(image_io_plugin_path(), err), 0) << err;  // named explicitly, it is used
    EXPECT_TRUE(std::filesystem::exists(dir / "out.exr"));
}

}  // namespace
}  // namespace hbig::test
