// leak_probe.cpp - a sanitized program that builds an HBIG on the Vulkan
// device with the validation layer on, destroys the context (the Vulkan
// loader closes the driver and the layer there), prints which of the two are
// still mapped, and with --plant-leak then loses a block of its own. The
// sanitize suite runs it both ways: lavapipe stays mapped and its memory is
// not reported, the layer is unmapped as usual, the planted leak is reported
// (tools/sanitize/defaults.cpp keeps only lavapipe loaded).
//
// Output: "device: NAME", then "mapped: LIB yes|no" for lavapipe and the
// validation layer. Exit: 0 done, 77 no Vulkan device, 1 any other failure;
// 99 is the sanitizers' (a report).
#include <hbig/gpu.h>

#include <link.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

namespace {

constexpr const char* kLavapipe = "libvulkan_lvp.so";
constexpr const char* kValidationLayer = "libVkLayer_khronos_validation.so";

/// True when a shared object of that file name is mapped in this process.
bool mapped(const char* file_name)
{
    struct Search {
        const char* name;
        bool found = false;
    } search{file_name};
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void* data) {
            auto* s = static_cast<Search*>(data);
            const char* slash = info->dlpi_name ? std::strrchr(info->dlpi_name, '/') : nullptr;
            const char* base = slash ? slash + 1 : info->dlpi_name;
            if (base && std::strcmp(base, s->name) == 0) s->found = true;
            return 0;
        },
        &search);
    return search.found;
}

// Allocates a block and drops its only pointer, on a thread of its own: when
// the thread has ended its stack is not scanned, so no stale copy of the
// pointer can keep the block reachable and the report is certain.
__attribute__((noinline)) void planted_leak()
{
    std::thread([] {
        auto* volatile block = static_cast<unsigned char*>(std::malloc(96));
        if (block) std::memset(block, 0x5a, 96);
    }).join();
}

int build_on_gpu()
{
    try {
        hbig::GpuContextOptions options;
        options.validation = true;
        hbig::GpuContext context(options);
        std::printf("device: %s\n", context.device().name.c_str());
        hbig::GpuBuilder builder(context);
        std::vector<hbig::Box> boxes;
        for (int i = 0; i < 2000; ++i) {
            const float x = float(i % 20), y = float((i / 20) % 10), z = float(i / 200);
            boxes.push_back(hbig::Box{{x, y, z}, {x + 1.5f, y + 1.5f, z + 1.5f}});
        }
        const hbig::Grid grid = builder.build(boxes);
        int found = 0;
        grid.for_each_candidate(hbig::Vec3{3.2f, 4.1f, 5.3f}, [&](std::uint32_t) { ++found; });
        if (found == 0) {
            std::fprintf(stderr, "leak_probe: the GPU grid returned no candidate\n");
            return 1;
        }
    } catch (const hbig::GpuUnavailable& e) {
        std::fprintf(stderr, "leak_probe: %s\n", e.what());
        return 77;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "leak_probe: %s\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv)
{
    const bool plant = argc > 1 && std::strcmp(argv[1], "--plant-leak") == 0;
    const int status = build_on_gpu();
    if (status != 0) return status;
    for (const char* lib : {kLavapipe, kValidationLayer}) std::printf("mapped: %s %s\n", lib, mapped(lib) ? "yes" : "no");
    if (plant) planted_leak();
    return 0;
}
