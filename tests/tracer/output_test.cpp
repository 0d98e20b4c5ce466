// Output guarantees (DESIGN.md §9, util/atomic_file.h): a file is written
// whole or not at all; a failed write (here a file-size limit, as a full
// disk) exits 1 with the old file intact; SIGTERM mid-render leaves no
// temporary file; devices, pipes and `-` are written directly, never
// replaced by a regular file; a symlinked target keeps its link.
#include "tracer_util.h"

#include "util/atomic_file.h"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace hbig::test {
namespace {

const std::string kCornell = (std::filesystem::path(HBIG_SOURCE_DIR) / "scenes/cornell/cornell.glb").string();

std::string read_all(const std::filesystem::path& f)
{
    std::ifstream in(f, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

/// The names in dir that look like this project's temporary files.
std::vector<std::string> temporaries(const std::filesystem::path& dir)
{
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp.") != std::string::npos) out.push_back(e.path().filename().string());
    return out;
}

/// Boxes and points for a small query.
void query_files(const std::filesystem::path& dir)
{
    write_text(dir / "b.txt", "0 0 0 1 1 1\n0.5 0.5 0.5 2 2 2\n");
    write_text(dir / "p.txt", "0.75 0.75 0.75\n1.5 1.5 1.5\n5 5 5\n");
}

TEST(Output, DevicesArePassedThroughNotReplaced)
{
    const auto dir = fresh_dir();
    query_files(dir);
    const std::string q = "query --boxes " + (dir / "b.txt").string() + " --points " + (dir / "p.txt").string() + " --build cpu";
    std::string err;
    ASSERT_EQ(run_hbig(q + " -o /dev/null", &err), 0) << err;
    struct stat st {};
    ASSERT_EQ(::stat("/dev/null", &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/null must stay a character device";
    // `-` and a pipe get exactly what a file gets.
    ASSERT_EQ(run_hbig(q + " -o " + (dir / "file.txt").string(), &err), 0) << err;
    const std::string expected = read_all(dir / "file.txt");
    EXPECT_EQ(expected, "0 1\n1\n\n");
    FILE* p = ::popen((std::string(HBIG_EXE) + " " + q + " -o - 2>/dev/null").c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::string got;
    char buf[256];
    while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) got.append(buf, n);
    EXPECT_EQ(::pclose(p), 0);
    EXPECT_EQ(got, expected);

    const auto fifo = dir / "pipe";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
    std::string piped;
    std::thread reader([&] { piped = read_all(fifo); });
    EXPECT_EQ(run_hbig(q + " -o " + fifo.string(), &err), 0) << err;
    reader.join();
    EXPECT_EQ(piped, expected);
    ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
    EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the pipe must stay a pipe";
    EXPECT_TRUE(temporaries(dir).empty());
}

TEST(Output, AFailedWriteKeepsTheOldFileAndExitsOne)
{
    // A file-size limit of 8 KiB makes the EXR write fail part-way, like a full disk.
    const auto dir = fresh_dir();
    const auto out = dir / "out.exr";
    write_text(out, "the old image");
    const std::string cmd = "ulimit -f 8; exec " + std::string(HBIG_EXE) + " render " + kCornell + " -o " + out.string() +
                            " --res 96x96 --spp 1 --build cpu --quiet 2> " + (dir / "err.txt").string();
    const int raw = std::system(("sh -c '" + cmd + "'").c_str());
    ASSERT_TRUE(WIFEXITED(raw)) << "killed by a signal instead of failing the write";
    EXPECT_EQ(WEXITSTATUS(raw), 1);
    EXPECT_NE(read_all(dir / "err.txt").find(out.string()), std::string::npos) << read_all(dir / "err.txt");
    EXPECT_EQ(read_all(out), "the old image");
    EXPECT_TRUE(temporaries(dir).empty());
}

TEST(Output, SigtermMidRenderLeavesNoTemporaryFile)
{
    const auto dir = fresh_dir();
    const auto out = dir / "out.exr";
    write_text(out, "the old image");
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        const int devnull = ::open("/dev/null", O_WRONLY);
        ::dup2(devnull, 2);
        ::execl(HBIG_EXE, HBIG_EXE, "render", kCornell.c_str(), "-o", out.c_str(), "--res", "400x400", "--spp", "4096", "--build", "cpu",
                "--quiet", static_cast<char*>(nullptr));
        ::_exit(127);
    }
    // The temporary file exists from before the render starts.
    bool seen = false;
    for (int i = 0; i < 600 && !seen; ++i) {
        seen = !temporaries(dir).empty();
        if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_TRUE(seen) << "no temporary file appeared";
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ::kill(pid, SIGTERM);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM);
    EXPECT_TRUE(temporaries(dir).empty());
    EXPECT_EQ(read_all(out), "the old image");
}

TEST(Output, SymlinkedTargetKeepsItsLink)
{
    const auto dir = fresh_dir();
    std::filesystem::create_directories(dir / "real");
    write_text(dir / "real" / "t.txt", "old");
    std::filesystem::create_symlink("real/t.txt", dir / "link.txt");
    write_file_atomically(dir / "link.txt", "new");
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.txt"));
    EXPECT_EQ(read_all(dir / "real" / "t.txt"), "new");
}

TEST(Output, UncommittedOrFailedOutputLeavesNothing)
{
    const auto dir = fresh_dir();
    {
        AtomicOutput o(dir / "a.txt");
        o.write("half");
    }  // not committed
    EXPECT_FALSE(std::filesystem::exists(dir / "a.txt"));
    std::filesystem::create_directories(dir / "busy" / "x");
    {
        AtomicOutput o(dir / "busy");  // rename onto a non-empty folder fails
        o.write("x");
        EXPECT_THROW(o.commit(), OutputError);
    }
    EXPECT_TRUE(std::filesystem::is_directory(dir / "busy" / "x"));
    EXPECT_TRUE(temporaries(dir).empty());
    EXPECT_THROW(AtomicOutput(dir / "no" / "such" / "folder.txt"), OutputError);
}

}  // namespace
}  // namespace hbig::test
