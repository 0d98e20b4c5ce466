// One numeric admission rule for every command's options (hbig/option_checks.h):
// no wrap-around of negative or too large integers, no nan/inf/out-of-float
// numbers, whatever the command; each refused with exit 2 naming the option.
#include "run_hbig.h"

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

const std::string kCornell = std::string(HBIG_SOURCE_DIR) + "/scenes/cornell/cornell.glb";

struct Case {
    std::string args, option;
};

TEST(Options, BadNumbersAreRefusedByEveryCommand)
{
    const auto dir = scratch_dir("options");
    write_text(dir / "b.txt", "0 0 0 1 1 1\n");
    write_text(dir / "p.txt", "0.5 0.5 0.5\n");
    const std::string render = "render " + kCornell + " -o " + (dir / "o.exr").string() + " --res 8x8 --spp 1 --build cpu --quiet ";
    const std::string scatter = "scene scatter " + kCornell + " -o " + (dir / "s.glb").string() + " ";
    const std::string query = "query --boxes " + (dir / "b.txt").string() + " --points " + (dir / "p.txt").string() + " ";
    for (const Case& c : std::vector<Case>{
             {render + "--seed -1", "--seed"},
             {render + "--seed 18446744073709551616", "--seed"},
             {render + "--light-cutoff nan", "--light-cutoff"},
             {render + "--view-offset 1e39", "--view-offset"},
             {render + "--env-color 1,1,1 --env-intensity inf", "--env-intensity"},
             {render + "--threads -2", "--threads"},
             {render + "--max-depth 4294967297", "--max-depth"},
             {scatter + "--reach nan", "--reach"},
             {scatter + "--seed -5", "--seed"},
             {scatter + "--light-cutoff -inf", "--light-cutoff"},
             {query + "--resolution -1", "--resolution"},
             {query + "--resolution 4294967296", "--resolution"},
             {"bench stress --seed -1 --out " + (dir / "st").string(), "--seed"},
         }) {
        const RunResult r = run_hbig(c.args, dir);
        EXPECT_EQ(r.status, 2) << c.args << "\n" << r.err;
        EXPECT_NE(r.err.find(c.option), std::string::npos) << c.args << "\n" << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one message: " << r.err;
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "o.exr"));
    EXPECT_FALSE(std::filesystem::exists(dir / "s.glb"));
    // The largest seed is a seed.
    const RunResult ok = run_hbig(render + "--seed 18446744073709551615", dir);
    EXPECT_EQ(ok.status, 0) << ok.err;
}

}  // namespace
}  // namespace hbig::test
