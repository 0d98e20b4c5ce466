// `hbig query` end to end (DESIGN.md §8, §9): output format, every strategy,
// --exact, --stats, atomic output, and malformed input giving exit 2 with a
// message that names the file and line.
#include "run_hbig.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

namespace fs = std::filesystem;

// Four boxes, five points; hand-worked exact answers.
const char* kBoxes =
    "# lox loy loz hix hiy hiz\n"
    "0 0 0 1 1 1\n"
    "\n"
    "0.5 0.5 0.5 2 2 2   # overlaps box 0\n"
    "  5 5 5 6 6 6\n"
    "0 0 0 6 6 6\n";
const char* kPoints =
    "0.75 0.75 0.75\n"  // boxes 0 1 3
    "1 1 1\n"           // corner of 0, inside 1 and 3
    "5.5 5.5 5.5\n"     // 2 3
    "3 3 3\n"           // 3
    "-1 0 0\n";         // none
const char* kExact = "0 1 3\n0 1 3\n2 3\n3\n\n";

class QueryCli : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = scratch_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
        write_text(dir_ / "boxes.txt", kBoxes);
        write_text(dir_ / "points.txt", kPoints);
    }
    std::string files() const
    {
        return "--boxes '" + (dir_ / "boxes.txt").string() + "' --points '" + (dir_ / "points.txt").string() + "'";
    }
    RunResult query(const std::string& extra) { return run_hbig("query " + files() + " " + extra, dir_); }
    fs::path dir_;
};

TEST_F(QueryCli, EveryStrategyGivesTheExactAnswerWithExact)
{
    for (const char* s : {"hbig", "grid:16", "grid:32", "embree", "brute"}) {
        const RunResult r = query(std::string("--exact --build cpu --strategy ") + s);
        EXPECT_EQ(r.status, 0) << s << ": " << r.err;
        EXPECT_EQ(r.out, kExact) << s;
    }
}

TEST_F(QueryCli, ExactStrategiesNeedNoExactFlag)
{
    for (const char* s : {"embree", "brute"}) EXPECT_EQ(query(std::string("--strategy ") + s).out, kExact) << s;
}

TEST_F(QueryCli, HbigCandidatesAreASupersetAscending)
{
    for (const char* opts : {"", "--sort on --hierarchy on", "--sort off --hierarchy off", "--resolution 1",
                             "--resolution 65536", "--bounds 0,0,0,6,6,6"}) {
        const RunResult r = query(std::string("--build cpu ") + opts);
        ASSERT_EQ(r.status, 0) << opts << ": " << r.err;
        std::istringstream got(r.out), want(kExact);
        std::string gl, wl;
        int lines = 0;
        while (std::getline(want, wl)) {
            ASSERT_TRUE(std::getline(got, gl)) << opts;
            std::istringstream gs(gl), ws(wl);
            std::vector<int> g{std::istream_iterator<int>(gs), {}}, w{std::istream_iterator<int>(ws), {}};
            EXPECT_TRUE(std::is_sorted(g.begin(), g.end())) << opts << ": " << gl;
            EXPECT_TRUE(std::includes(g.begin(), g.end(), w.begin(), w.end())) << opts << ": " << gl << " vs " << wl;
            ++lines;
        }
        EXPECT_EQ(lines, 5);
        EXPECT_FALSE(std::getline(got, gl)) << opts << ": extra output";
    }
    // Resolution 1: one cell, so every box overlapping the bounds is a candidate of every point inside.
    EXPECT_EQ(query("--build cpu --resolution 1").out, "0 1 2 3\n0 1 2 3\n0 1 2 3\n0 1 2 3\n\n");
}

TEST_F(QueryCli, GpuAndCpuBuildsPrintTheSameOutput)
{
    const RunResult cpu = query("--build cpu"), gpu = query("--build gpu");
    EXPECT_EQ(cpu.status, 0);
    EXPECT_EQ(gpu.status, 0) << gpu.err;
    EXPECT_EQ(cpu.out, gpu.out);
}

TEST_F(QueryCli, OutputFileIsWrittenWhole)
{
    const fs::path out = dir_ / "out.txt";
    const RunResult r = query("--exact --build cpu -o '" + out.string() + "'");
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(slurp(out), kExact);
    for (const auto& e : fs::directory_iterator(dir_))
        EXPECT_EQ(e.path().filename().string().find(".out.txt."), std::string::npos) << "temporary file left behind";
}

TEST_F(QueryCli, StatsArePrintedAsJsonOnStandardError)
{
    const RunResult r = query("--build cpu --stats --exact");
    ASSERT_EQ(r.status, 0) << r.err;
    const auto brace = r.err.find('{');
    ASSERT_NE(brace, std::string::npos) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.err.substr(brace));
    EXPECT_EQ(j["strategy"], "hbig");
    EXPECT_EQ(j["build"], "cpu");
    EXPECT_EQ(j["entries"], 4);
    EXPECT_EQ(j["points"], 5);
    EXPECT_EQ(j["resolution"], 512);
    EXPECT_GE(j["build_ms"].get<double>(), 0.0);
    EXPECT_GT(j["query_ns_per_point"].get<double>(), 0.0);
    EXPECT_GE(j["candidates_per_point"].get<double>(), 9.0 / 5.0);
    EXPECT_DOUBLE_EQ(j["exact_per_point"].get<double>(), 9.0 / 5.0);
    EXPECT_EQ(j["bytes"], 3 * 512 * 1 * 16 + 4 * 4);
}

TEST_F(QueryCli, UnwritableOutputExitsOneAndWritesNothing)
{
    const RunResult r = query("-o '" + (dir_ / "no" / "such" / "dir" / "out.txt").string() + "'");
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("out.txt"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "no"));
}

struct BadInput {
    const char* name;
    const char* boxes;   // nullptr: missing file
    const char* points;  // the points file's text
    const char* expect;  // part of the message: file name and line
};

class QueryBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(QueryBadInput, ExitsTwoNamingFileAndLine)
{
    const BadInput& c = GetParam();
    const fs::path dir = scratch_dir(std::string("bad_") + c.name);
    if (c.boxes) write_text(dir / "b.txt", c.boxes);
    write_text(dir / "p.txt", c.points);
    const fs::path out = dir / "out.txt";
    const RunResult r = run_hbig("query --boxes '" + (dir / "b.txt").string() + "' --points '" + (dir / "p.txt").string() +
                                     "' -o '" + out.string() + "'",
                                 dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << "message: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_FALSE(fs::exists(out)) << "partial output";
}

INSTANTIATE_TEST_SUITE_P(
    Files, QueryBadInput,
    ::testing::Values(BadInput{"bad_number", "0 0 0 1 1 1\n0 0 x 1 1 1\n", "0 0 0\n", "b.txt:2: 'x' is not a number"},
                      BadInput{"trailing_junk", "0 0 0 1 1 1z\n", "0 0 0\n", "b.txt:1: '1z' is not a number"},
                      BadInput{"few_columns", "0 0 0 1 1\n", "0 0 0\n", "b.txt:1: expected 6 numbers"},
                      BadInput{"many_columns", "# c\n0 0 0 1 1 1 1\n", "0 0 0\n", "b.txt:2: expected 6 numbers"},
                      BadInput{"lo_above_hi", "0 0 0 1 1 1\n0 2 0 1 1 1\n", "0 0 0\n", "b.txt:2: lo > hi on axis y"},
                      BadInput{"nan", "0 0 0 nan 1 1\n", "0 0 0\n", "b.txt:1: 'nan' is not finite"},
                      BadInput{"inf", "0 0 0 1 inf 1\n", "0 0 0\n", "b.txt:1: 'inf' is not finite"},
                      BadInput{"out_of_range", "0 0 0 1 1 1e39\n", "0 0 0\n", "b.txt:1: '1e39' is out of float range"},
                      BadInput{"empty", "", "0 0 0\n", "b.txt: no "},
                      BadInput{"only_comments", "# nothing\n\n   \n", "0 0 0\n", "b.txt: no "},
                      BadInput{"missing", nullptr, "0 0 0\n", "b.txt: cannot open"},
                      BadInput{"points_columns", "0 0 0 1 1 1\n", "0 0\n", "p.txt:1: expected 3 numbers"},
                      BadInput{"points_number", "0 0 0 1 1 1\n", "0 0 0\n1 2 --3\n", "p.txt:2: '--3' is not a number"},
                      BadInput{"points_empty", "0 0 0 1 1 1\n", "", "p.txt: no "}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(QueryOptions, BadOptionsExitTwo)
{
    const fs::path dir = scratch_dir("bad_options");
    write_text(dir / "b.txt", "0 0 0 1 1 1\n");
    write_text(dir / "p.txt", "0 0 0\n");
    const std::string files = "--boxes '" + (dir / "b.txt").string() + "' --points '" + (dir / "p.txt").string() + "' ";
    for (const char* bad : {"--strategy nope", "--strategy grid:0", "--resolution 0", "--resolution 65537",
                            "--resolution x", "--sort maybe", "--build tpu", "--bounds 0,0,0,1,1",
                            "--bounds 0,0,0,1,1,nan", "--bounds 2,0,0,1,1,1", "--no-such-option"}) {
        const RunResult r = run_hbig("query " + files + bad, dir);
        EXPECT_EQ(r.status, 2) << bad << ": " << r.err;
        EXPECT_FALSE(r.err.empty()) << bad;
        EXPECT_EQ(r.out, "") << bad;
    }
    EXPECT_EQ(run_hbig("query --points '" + (dir / "p.txt").string() + "'", dir).status, 2);  // --boxes missing
    EXPECT_EQ(run_hbig("frobnicate", dir).status, 2);
}

TEST(QueryOptions, ADenseGridTooLargeIsRefusedBeforeAllocating)
{
    // 64 boxes each over the whole grid: 64 * 512^3 cell entries, more
    // than 2^32 (and than this machine's memory); refused up front, like
    // the HBIG's sizes, not an out-of-memory crash.
    const fs::path dir = scratch_dir("grid_size");
    std::string boxes;
    for (int i = 0; i < 64; ++i) boxes += "0 0 0 1 1 1\n";
    write_text(dir / "b.txt", boxes);
    write_text(dir / "p.txt", "0.5 0.5 0.5\n");
    const RunResult r = run_hbig("query --boxes '" + (dir / "b.txt").string() + "' --points '" + (dir / "p.txt").string() +
                                     "' --strategy grid:512",
                                 dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("grid:512"), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "");
}

TEST(QueryOptions, HelpListsEveryOption)
{
    const fs::path dir = scratch_dir("help");
    const RunResult r = run_hbig("query --help", dir);
    EXPECT_EQ(r.status, 0);
    for (const char* o : {"--boxes", "--points", "--output", "--strategy", "--build", "--resolution", "--bounds",
                          "--sort", "--hierarchy", "--exact", "--stats"})
        EXPECT_NE(r.out.find(o), std::string::npos) << o;
}

}  // namespace
}  // namespace hbig::test
