// Output guarantees (DESIGN.md §9, util/atomic_file.h): a file is written
// whole or not at all; a failed write (here a file-size limit, as a full
// disk) exits 1 with the old file intact; SIGTERM mid-render leaves no
// temporary file; devices, pipes and `-` are written directly, never
// replaced by a regular file; a symlinked target keeps its link.
#include "tracer_util.h"

#include "util/atomic_file.h"
#include "util/image_io.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <functional>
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

// ---------------------------------------------------------------------------
// Every atomic writer under faults (issue 26): each output hbig writes, run as
// a user would under a file-size limit from below a header to past the data,
// and on a full file system. A run that fails exits 1 naming the file, the
// old output intact, no temporary file left; a run that succeeds wrote the
// whole file.

/// One writer: the command that writes `out` (a path in dir), and what a
/// whole output looks like.
struct Writer {
    std::string name;
    std::string file;  ///< the output's name in the folder
    std::function<std::string(const std::filesystem::path& dir, const std::filesystem::path& out)> command;
    std::function<bool(const std::filesystem::path& out)> whole;
};

bool whole_image(const std::filesystem::path& f)
{
    ImageRead r;
    return read_image(f.string(), nullptr, r).empty() && r.read > 0 && !r.pixels.empty();
}

bool whole_json(const std::filesystem::path& f)
{
    const std::string t = read_all(f);
    return t.size() > 2 && t.front() == '{' && t.find_last_not_of("\n") != std::string::npos && t[t.find_last_not_of("\n")] == '}';
}

bool whole_glb(const std::filesystem::path& f)
{
    const std::string t = read_all(f);
    if (t.size() < 12 || t.compare(0, 4, "glTF") != 0) return false;
    std::uint32_t length = 0;
    std::memcpy(&length, t.data() + 8, 4);
    return length == t.size();
}

std::vector<Writer> atomic_writers()
{
    const std::string cornell = kCornell;
    const auto render = [cornell](const std::string& extra) {
        return [cornell, extra](const std::filesystem::path&, const std::filesystem::path& out) {
            return "render " + cornell + " -o " + out.string() + " --spp 1 --build cpu --quiet " + extra;
        };
    };
    std::vector<Writer> w;
    for (const char* res : {"1x1", "4x4", "16x16", "64x64"})
        w.push_back({std::string("EXR ") + res, "out.exr", render(std::string("--res ") + res), whole_image});
    w.push_back({"EXR, half beauty", "out.exr", render("--res 8x8 --half"), whole_image});
    w.push_back({"--stats JSON", "out.json",
                 [cornell](const std::filesystem::path&, const std::filesystem::path& out) {
                     // The image goes to /dev/null (through a temporary file in the temporary folder).
                     return "render " + cornell + " -o /dev/null --res 1x1 --spp 1 --build cpu --quiet --aov none --stats " + out.string();
                 },
                 whole_json});
    w.push_back({"GLB", "out.glb",
                 [](const std::filesystem::path&, const std::filesystem::path& out) { return "scene cornell -o " + out.string(); }, whole_glb});
    w.push_back({"glTF text", "out.gltf",
                 [](const std::filesystem::path&, const std::filesystem::path& out) { return "scene cornell -o " + out.string(); },
                 whole_json});
    w.push_back({"query output", "out.txt",
                 [](const std::filesystem::path& dir, const std::filesystem::path& out) {
                     return "query --boxes " + (dir / "b.txt").string() + " --points " + (dir / "p.txt").string() + " --build cpu -o " +
                            out.string();
                 },
                 [](const std::filesystem::path& out) { return read_all(out).size() == 3000 * 4; }});
    w.push_back({"decal texture PNG", "decal_arrow.png",
                 [](const std::filesystem::path& dir, const std::filesystem::path&) {
                     return "scene decal-textures -o " + dir.string() + " --size 64";
                 },
                 whole_image});
    w.push_back({"bench table JSON", "b.json",
                 [](const std::filesystem::path& dir, const std::filesystem::path&) {
                     return "bench build --quick --out " + (dir / "b").string();
                 },
                 whole_json});
    w.push_back({"bench plot PNG", "b_time.png",
                 [](const std::filesystem::path& dir, const std::filesystem::path&) {
                     return "bench build --quick --out " + (dir / "b").string();
                 },
                 whole_image});
    return w;
}

/// The query's inputs: 3,000 points each in boxes 0 and 1 ("0 1\n" a line).
void big_query_files(const std::filesystem::path& dir)
{
    write_text(dir / "b.txt", "0 0 0 1 1 1\n0 0 0 2 2 2\n");
    std::string points;
    for (int i = 0; i < 3000; ++i) points += "0.5 0.5 0.5\n";
    write_text(dir / "p.txt", points);
}

struct FaultRun {
    int status = -1;  ///< exit status; -1: killed by a signal
    std::string err;
};

/// Runs `hbig ARGS` with a file-size limit of limit bytes (none when 0),
/// SIGXFSZ left to hbig (which ignores it, so writes fail with EFBIG).
FaultRun run_limited(const std::string& args, std::uint64_t limit, const std::filesystem::path& dir)
{
    const std::filesystem::path err = dir / ".err.log";
    // Standard error through a pipe: a file would be held to the limit too.
    const std::string prefix = limit ? "prlimit --fsize=" + std::to_string(limit) + " " : std::string();
    const std::string inner = prefix + "'" + std::string(HBIG_EXE) + "' " + args + " 2>&1 > /dev/null < /dev/null | cat > '" +
                              err.string() + "'; exit \\${PIPESTATUS[0]}";
    const int raw = std::system(("bash -c \"" + inner + "\"").c_str());
    FaultRun r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.err = read_all(err);
    std::filesystem::remove(err);
    return r;
}

/// Checks one faulted run of w: exit 0 with a whole output, or exit 1
/// naming a file of dir with the old output intact; never a temporary file.
void expect_whole_or_old(const Writer& w, const std::filesystem::path& out, const FaultRun& r, const std::string& old,
                         const std::string& what)
{
    ASSERT_NE(r.status, -1) << what << ": killed by a signal";
    ASSERT_TRUE(r.status == 0 || r.status == 1) << what << ": exit " << r.status << "\n" << r.err;
    if (r.status == 0) {
        EXPECT_NE(read_all(out), old) << what << ": exit 0 without writing";
        EXPECT_TRUE(w.whole(out)) << what << ": exit 0 with an incomplete file";
    } else {
        EXPECT_EQ(read_all(out), old) << what << ": the old output was replaced\n" << r.err;
        EXPECT_NE(r.err.find("cannot"), std::string::npos) << what << ": no reason given\n" << r.err;
    }
    EXPECT_TRUE(temporaries(out.parent_path()).empty()) << what << ": a temporary file was left";
}

TEST(OutputFaults, EveryAtomicWriterUnderAFileSizeLimitWritesWholeOrKeepsTheOldFile)
{
    // Limits from below any header to past every output: each writer must
    // fail cleanly at the small ones and succeed at the large one.
    const std::vector<std::uint64_t> limits{1, 300, 1200, 2000, 3000, 8000, 20000, 100000, 0};
    for (const Writer& w : atomic_writers()) {
        const auto dir = fresh_dir() / w.name.substr(0, w.name.find(' '));
        std::filesystem::create_directories(dir);
        big_query_files(dir);
        const auto out = dir / w.file;
        bool failed = false, succeeded = false;
        for (const std::uint64_t limit : limits) {
            const std::string old = "the old output of " + w.name;
            write_text(out, old);
            const FaultRun r = run_limited(w.command(dir, out), limit, dir);
            expect_whole_or_old(w, out, r, old, w.name + " at a limit of " + std::to_string(limit) + " bytes");
            failed = failed || r.status == 1;
            succeeded = succeeded || r.status == 0;
        }
        EXPECT_TRUE(failed) << w.name << ": no limit made it fail (the test exercised nothing)";
        EXPECT_TRUE(succeeded) << w.name << ": it never succeeded";
    }
}

TEST(OutputFaults, EveryAtomicWriterOnAFullFileSystemKeepsTheOldFile)
{
    // A small tmpfs, filled: every write fails with ENOSPC. Needs mount
    // rights (root); skipped where the test cannot make one.
    const auto dir = fresh_dir();
    const auto fs = dir / "full";
    std::filesystem::create_directories(fs);
    if (std::system(("mount -t tmpfs -o size=64k tmpfs '" + fs.string() + "' 2>/dev/null").c_str()) != 0)
        GTEST_SKIP() << "cannot mount a tmpfs here (not root, or no mount rights)";
    struct Unmount {
        std::filesystem::path at;
        ~Unmount() { std::system(("umount '" + at.string() + "'").c_str()); }
    } unmount{fs};
    big_query_files(dir);
    for (const Writer& w : atomic_writers()) {
        const auto out = fs / w.file;
        const std::string old = "the old output of " + w.name;
        write_text(out, old);
        {
            // Fill what is left (write until ENOSPC), then run the writer.
            std::ofstream filler(fs / "filler", std::ios::binary);
            const std::string block(4096, 'x');
            while (filler.write(block.data(), std::streamsize(block.size()))) filler.flush();
        }
        std::string args = w.command(fs, out);
        for (const char* input : {"b.txt", "p.txt"})  // inputs from outside the full folder
            for (std::size_t at; (at = args.find((fs / input).string())) != std::string::npos;)
                args.replace(at, (fs / input).string().size(), (dir / input).string());
        const FaultRun r = run_limited(args, 0, dir);
        EXPECT_EQ(r.status, 1) << w.name << " on a full file system\n" << r.err;
        EXPECT_EQ(read_all(out), old) << w.name << ": the old output was replaced\n" << r.err;
        EXPECT_TRUE(temporaries(fs).empty()) << w.name << ": a temporary file was left";
        std::filesystem::remove(fs / "filler");
        std::error_code ec;
        for (const auto& e : std::filesystem::directory_iterator(fs)) std::filesystem::remove(e.path(), ec);
    }
}

}  // namespace
}  // namespace hbig::test
