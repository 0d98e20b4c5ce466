// hbig farm on a Slurm cluster (tools/slurm_local.sh's one-node cluster in
// CI): a shot in frames and tiles through Slurm equals the same shot in one
// process pixel for pixel; a task killed mid-render leaves no partial file
// and the resubmitted shot equals it too; a bad scene's failure reaches the
// user with the render's message and exit 2, and the assembly never runs.
#include "farm_util.h"
#include "tracer_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <thread>

namespace hbig::test {
namespace {

using nlohmann::json;

#define REQUIRE_SLURM()                                                                 \
    do {                                                                                \
        std::string why;                                                                \
        if (!slurm_available(&why)) {                                                   \
            if (std::getenv("HBIG_REQUIRE_SLURM")) FAIL() << why;                       \
            GTEST_SKIP() << why;                                                        \
        }                                                                               \
    } while (0)

/// Every frame of the shot against the same frame rendered in one process.
void expect_frames_equal(const std::filesystem::path& a, const std::filesystem::path& b, int frames)
{
    for (int f = 0; f < frames; ++f) {
        const std::string name = "shot." + std::string(3, '0') + std::to_string(f) + ".exr";
        ASSERT_TRUE(std::filesystem::exists(a / name)) << name;
        const Channels x = channels(a / name), y = channels(b / name);
        EXPECT_EQ(x.names, y.names) << name;
        EXPECT_TRUE(x == y) << name << ": the farm's frame differs from the single process's";
    }
}

/// The files under dir, recursively (what a shot leaves).
std::vector<std::string> files_under(const std::filesystem::path& dir)
{
    std::vector<std::string> v;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
        if (e.is_regular_file()) v.push_back(std::filesystem::relative(e.path(), dir).string());
    std::sort(v.begin(), v.end());
    return v;
}

json status_of(const std::filesystem::path& job)
{
    std::string out;
    EXPECT_EQ(run_shell(std::string(HBIG_EXE) + " farm status --json " + job.string(), &out), 0);
    return json::parse(out);
}

TEST(Farm, AShotInTilesThroughSlurmEqualsTheSingleProcessRenderPixelForPixel)
{
    REQUIRE_SLURM();
    const auto dir = fresh_dir();
    const auto scene = animated_atrium(dir);  // frames 0-3 of the 8 s shot: lights, spots and camera moving
    const std::string options = " --frames 0-3 --fps 2 --res 48x27 --spp 2 --max-depth 2 --quiet";
    std::string err;
    ASSERT_EQ(run_hbig("farm submit " + scene.string() + " -o " + (dir / "farm" / "shot.####.exr").string() + options +
                           " --tiles 2x2 --frames-per-task 2 --wait",
                       &err),
              0)
        << err;
    std::filesystem::create_directories(dir / "one");
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + (dir / "one" / "shot.####.exr").string() + options + " --threads 2", &err), 0)
        << err;
    expect_frames_equal(dir / "farm", dir / "one", 4);
    const json s = status_of(dir / "farm" / "shot.farm");
    EXPECT_EQ(s["done"], json({0, 1, 2, 3}));
    EXPECT_EQ(s["succeeded"].size(), 8u);  // 2 chunks x 4 tiles
    // The frames beside the job folder, whose tiles are gone: nothing partial anywhere.
    std::vector<std::string> frames;
    for (const std::string& f : files_under(dir / "farm")) {
        EXPECT_EQ(f.find(".tmp."), std::string::npos) << f;
        if (f.find("shot.farm/") != 0) frames.push_back(f);
    }
    EXPECT_EQ(frames, (std::vector<std::string>{"shot.0000.exr", "shot.0001.exr", "shot.0002.exr", "shot.0003.exr"}));
    EXPECT_FALSE(std::filesystem::exists(dir / "farm" / "shot.farm" / "tiles"));
}

TEST(Farm, ATaskKilledMidRenderLeavesNoPartialFileAndTheResubmittedShotIsTheSame)
{
    REQUIRE_SLURM();
    const auto dir = fresh_dir();
    const auto scene = animated_cornell(dir);
    // Enough samples that a task renders for seconds.
    const std::string options = " --frames 0-3 --res 48x36 --spp 1024 --max-depth 2 --quiet";
    const auto job = dir / "farm" / "shot.farm";
    std::string out;
    ASSERT_EQ(run_shell(std::string(HBIG_EXE) + " farm submit " + scene.string() + " -o " + (dir / "farm" / "shot.####.exr").string() +
                            options + " --tiles 2x1",
                        &out),
              0)
        << out;
    std::ifstream in(job / "job.json");
    const std::string id = json::parse(in)["submissions"][0]["render_job"];
    // Task 1 (frame 0's right half), once it runs and has begun rendering.
    const std::filesystem::path log = job / "logs" / ("render_" + id + "_1.log");
    bool running = false;
    for (int k = 0; k < 600 && !running; ++k) {
        std::string q;
        run_shell("squeue -h -r -j " + id + " -o '%i %T' 2>/dev/null", &q);
        std::ifstream l(log);
        const std::string text((std::istreambuf_iterator<char>(l)), std::istreambuf_iterator<char>());
        running = q.find(id + "_1 RUNNING") != std::string::npos && text.find("hbig farm: task 1") != std::string::npos;
        if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_TRUE(running) << "task 1 never ran";
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ASSERT_EQ(run_shell("scancel --signal=KILL " + id + "_1"), 0);
    // Everything else finishes; the assembly is cancelled (its dependency failed).
    for (int k = 0; k < 1200; ++k) {
        std::string q;
        run_shell("squeue -h -r -o %i 2>/dev/null", &q);
        if (q.find(id) == std::string::npos && q.find(std::to_string(std::stoi(id) + 1)) == std::string::npos) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const json s = status_of(job);
    EXPECT_EQ(s["lost"], json({1})) << s.dump();
    EXPECT_EQ(s["to_resubmit"], json({1})) << s.dump();
    EXPECT_FALSE(std::filesystem::exists(dir / "farm" / "shot.0000.exr"));
    // No partial file of the killed frame anywhere but where it renders.
    for (const std::string& f : files_under(dir / "farm"))
        EXPECT_TRUE(f.find(".tmp.") == std::string::npos || f.find("shot.farm/tiles/1/") == 0) << f;
    std::string err;
    ASSERT_EQ(run_hbig("farm resubmit " + job.string() + " --wait", &err), 0) << err;
    std::filesystem::create_directories(dir / "one");
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + (dir / "one" / "shot.####.exr").string() + options + " --threads 2", &err), 0)
        << err;
    expect_frames_equal(dir / "farm", dir / "one", 4);
    for (const std::string& f : files_under(dir / "farm")) EXPECT_EQ(f.find(".tmp."), std::string::npos) << f;
}

TEST(Farm, ABadScenesFailureReachesTheUserWithTheRendersMessageAndExit2)
{
    REQUIRE_SLURM();
    const auto dir = fresh_dir();
    write_text(dir / "bad.gltf", R"({"asset": {"version": "2.0"}, "nodes": [{"mesh": 7}]})");
    std::string err;
    EXPECT_EQ(run_hbig("farm submit " + (dir / "bad.gltf").string() + " -o " + (dir / "out" / "shot.####.exr").string() +
                           " --frames 0-2 --res 16x16 --wait",
                       &err),
              2);
    EXPECT_NE(err.find("nodes[0].mesh"), std::string::npos) << err;  // the render's own message
    EXPECT_NE(err.find("task 0 exited 2"), std::string::npos) << err;
    // The assembly never ran: no log of it, no frame.
    for (const std::string& f : files_under(dir / "out")) {
        EXPECT_EQ(f.find("assemble_"), std::string::npos) << f;
        EXPECT_EQ(f.find(".exr"), std::string::npos) << f;
    }
}

}  // namespace
}  // namespace hbig::test
