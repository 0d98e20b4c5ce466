#include "gpu_fixture.h"

#include <cstdlib>
#include <memory>
#include <mutex>
#include <sstream>

namespace hbig::test {
namespace {

std::vector<std::string>& shared_log()
{
    static std::vector<std::string> log;
    return log;
}

struct Shared {
    std::unique_ptr<GpuContext> context;
    std::unique_ptr<GpuBuilder> builder;
    std::string reason;
};

Shared& shared()
{
    static Shared s = [] {
        Shared r;
        try {
            GpuContextOptions o;
            o.validation = true;
            o.on_validation_message = [](const std::string& m) { shared_log().push_back(m); };
            r.context = std::make_unique<GpuContext>(o);
            r.builder = std::make_unique<GpuBuilder>(*r.context);
        } catch (const GpuUnavailable& e) {
            r.reason = e.what();
        }
        return r;
    }();
    return s;
}

}  // namespace

GpuBuilder* shared_builder() { return shared().builder.get(); }
const std::string& no_device_reason() { return shared().reason; }
const std::vector<std::string>& validation_log() { return shared_log(); }

void Gpu::SetUp()
{
    builder_ = shared_builder();
    if (!builder_) {
        const char* allow = std::getenv("HBIG_ALLOW_NO_VULKAN");
        if (allow && std::string(allow) == "1")
            GTEST_SKIP() << "skipped: no Vulkan device (" << no_device_reason() << ") and HBIG_ALLOW_NO_VULKAN=1";
        FAIL() << "no Vulkan device: " << no_device_reason()
               << " (set HBIG_ALLOW_NO_VULKAN=1 to skip the GPU tests on such a machine)";
    }
    messages_before_ = validation_log().size();
}

void Gpu::TearDown()
{
    if (!builder_) return;
    const auto& log = validation_log();
    for (std::size_t i = messages_before_; i < log.size(); ++i) ADD_FAILURE() << log[i];
}

void Gpu::expect_same(const std::vector<Box>& entries, const BuildOptions& options, const GpuBuildOptions& gpu,
                      const std::string& what)
{
    const Grid cpu = Grid::build(entries, options);
    Grid g;
    builder().build(entries, options, g, gpu);
    const std::string diff = first_difference(cpu, g);
    EXPECT_EQ(diff, "") << what << " (n = " << entries.size() << ", R = " << options.resolution << ")";
}

std::string first_difference(const Grid& cpu, const Grid& gpu)
{
    std::ostringstream s;
    const GridLayout &a = cpu.layout(), &b = gpu.layout();
    if (a.entries != b.entries || a.resolution != b.resolution || a.sectors != b.sectors || a.units != b.units ||
        a.sorted != b.sorted || a.hierarchy != b.hierarchy) {
        s << "layouts differ";
        return s.str();
    }
    for (int ax = 0; ax < 3; ++ax)
        if (cpu.bounds().lo[ax] != gpu.bounds().lo[ax] || cpu.bounds().hi[ax] != gpu.bounds().hi[ax])
            return "bounds differ";
    const auto o1 = cpu.order(), o2 = gpu.order();
    for (std::size_t k = 0; k < o1.size(); ++k)
        if (o1[k] != o2[k]) {
            s << "order[" << k << "]: cpu " << o1[k] << ", gpu " << o2[k];
            return s.str();
        }
    const auto describe = [&](const char* what, std::size_t w, std::size_t row, std::uint32_t x, std::uint32_t y) {
        const std::size_t per_axis = std::size_t(a.resolution) * row;
        s << what << " word " << w << " (axis " << "xyz"[w / per_axis] << ", slab " << (w % per_axis) / row
          << ", " << (std::string(what) == "bitmask" ? "sector " : "hierarchy unit ")
          << (w % row) / kWordsPerSector << ", word " << w % kWordsPerSector << "): cpu 0x" << std::hex << x
          << ", gpu 0x" << y;
    };
    const auto b1 = cpu.bitmask(), b2 = gpu.bitmask();
    for (std::size_t w = 0; w < b1.size(); ++w)
        if (b1[w] != b2[w]) {
            describe("bitmask", w, a.row_words(), b1[w], b2[w]);
            return s.str();
        }
    const auto h1 = cpu.hierarchy(), h2 = gpu.hierarchy();
    for (std::size_t w = 0; w < h1.size(); ++w)
        if (h1[w] != h2[w]) {
            describe("hierarchy", w, a.unit_row_words(), h1[w], h2[w]);
            return s.str();
        }
    return "";
}

}  // namespace hbig::test
