// leak_test.cpp - LeakSanitizer in the sanitized build still reports hbig's
// leaks after a GPU build, and does not report the memory the Vulkan driver
// (lavapipe) leaves at vkDestroyInstance (tools/sanitize/defaults.cpp keeps
// only that driver loaded). Runs leak_probe, a sanitized program.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

struct ProbeRun {
    int status = -1;
    std::string out, err;
};

std::string slurp(const std::filesystem::path& p)
{
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

ProbeRun run_probe(const std::string& args)
{
    const std::filesystem::path dir = std::filesystem::path(HBIG_TEST_TMP) / ("leak." + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const std::string cmd = std::string("'") + HBIG_LEAK_PROBE + "' " + args + " > '" + out.string() + "' 2> '" + err.string() + "'";
    const int raw = std::system(cmd.c_str());
    ProbeRun r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    std::filesystem::remove_all(dir);
    return r;
}

// Skips without a Vulkan device only where HBIG_ALLOW_NO_VULKAN=1, as the GPU
// suites do; fails otherwise.
bool no_device(const ProbeRun& r)
{
    if (r.status != 77) return false;
    const char* allow = std::getenv("HBIG_ALLOW_NO_VULKAN");
    if (allow && std::string(allow) == "1") return true;
    ADD_FAILURE() << "no Vulkan device (set HBIG_ALLOW_NO_VULKAN=1 to skip): " << r.err;
    return true;
}

TEST(LeakSanitizer, AGpuBuildEndsWithoutAReportOfTheDriversMemory)
{
    const ProbeRun r = run_probe("");
    if (no_device(r)) GTEST_SKIP() << "no Vulkan device: " << r.err;
    EXPECT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_EQ(r.err.find("LeakSanitizer"), std::string::npos) << r.err;
}

TEST(LeakSanitizer, OnlyLavapipeStaysLoadedAfterItsInstanceIsDestroyed)
{
    const ProbeRun r = run_probe("");
    if (no_device(r)) GTEST_SKIP() << "no Vulkan device: " << r.err;
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    // The loader's dlclose reached the interposer: lavapipe is still mapped
    // (only where it is the device: a GPU's driver is closed as usual) ...
    if (r.out.find("device: llvmpipe") != std::string::npos)
        EXPECT_NE(r.out.find("mapped: libvulkan_lvp.so yes"), std::string::npos) << r.out;
    else
        EXPECT_NE(r.out.find("mapped: libvulkan_lvp.so no"), std::string::npos) << r.out;
    // ... and the validation layer, closed by the same loader at the same
    // vkDestroyInstance, is unmapped: nothing else is kept.
    EXPECT_NE(r.out.find("mapped: libVkLayer_khronos_validation.so no"), std::string::npos) << r.out;
}

TEST(LeakSanitizer, ALeakOfTheProgramsOwnAfterAGpuBuildIsStillReported)
{
    const ProbeRun r = run_probe("--plant-leak");
    if (no_device(r)) GTEST_SKIP() << "no Vulkan device: " << r.err;
    EXPECT_EQ(r.status, 99) << r.err;
    EXPECT_NE(r.err.find("ERROR: LeakSanitizer: detected memory leaks"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("96 byte(s) in 1 object(s)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("leak_probe.cpp"), std::string::npos) << "the report names the probe's source:\n" << r.err;
    // The planted block is the only one reported: the driver's is not.
    EXPECT_EQ(r.err.find("<unknown module>"), std::string::npos) << r.err;
}

}  // namespace
