// hbig assemble: the tiles of a render (crops that keep the full display
// window) paste into the very image the whole render writes, every channel
// bit for bit; tiles of other renders, gaps and overlaps are refused with
// exit 2 and no output. And `hbig farm submit` refuses the render's bad
// options before anything is queued (no cluster needed for either).
#include "farm_util.h"
#include "tracer_util.h"

#include "output/exr_output.h"

#include <gtest/gtest.h>

namespace hbig::test {
namespace {

const std::string kOptions = " --res 45x31 --spp 3 --max-depth 2 --threads 2 --quiet --seed 11";

/// Renders the tiles [x0,x1) x [y0,y1) of the frame; their paths.
std::vector<std::string> render_tiles(const std::filesystem::path& scene, const std::filesystem::path& dir,
                                      const std::vector<std::array<int, 4>>& tiles, const std::string& extra = "")
{
    std::vector<std::string> paths;
    for (std::size_t t = 0; t < tiles.size(); ++t) {
        const auto& [x0, x1, y0, y1] = tiles[t];
        const std::string path = (dir / ("tile" + std::to_string(t) + ".exr")).string();
        std::string err;
        EXPECT_EQ(run_hbig("render " + scene.string() + " -o " + path + " --pixelbounds " + std::to_string(x0) + "," + std::to_string(x1) +
                               "," + std::to_string(y0) + "," + std::to_string(y1) + kOptions + extra,
                           &err),
                  0)
            << err;
        paths.push_back(path);
    }
    return paths;
}

std::string joined(const std::vector<std::string>& v)
{
    std::string s;
    for (const std::string& x : v) s += " " + x;
    return s;
}

// Uneven tiles, one a single column, the grid's corners in different tiles.
const std::vector<std::array<int, 4>> kTiles{{0, 20, 0, 13}, {20, 44, 0, 13}, {44, 45, 0, 13}, {0, 30, 13, 31}, {30, 45, 13, 31}};

TEST(Assemble, TheTilesOfARenderPasteIntoTheWholeRenderBitForBit)
{
    const auto dir = fresh_dir();
    const auto scene = animated_cornell(dir);
    for (const std::string extra : {"", " --half", " --aov none"}) {
        std::string err;
        ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + (dir / "whole.exr").string() + kOptions + extra, &err), 0) << err;
        const std::vector<std::string> tiles = render_tiles(scene, dir, kTiles, extra);
        ASSERT_EQ(run_hbig("assemble" + joined(tiles) + " -o " + (dir / "frame.exr").string(), &err), 0) << err;
        const Channels whole = channels(dir / "whole.exr"), frame = channels(dir / "frame.exr");
        EXPECT_EQ(frame.names, whole.names) << extra;
        EXPECT_EQ(frame.values, whole.values) << extra;
        EXPECT_EQ(frame, whole) << extra;
        // The metadata of the render, and the tiles' times summed.
        const ExrImage a = read_exr((dir / "frame.exr").string()), w = read_exr((dir / "whole.exr").string());
        for (const char* key : {"hbig:scene", "hbig:lights", "hbig:lightSampling", "hbig:estimator"})
            EXPECT_EQ(*a.attributes.string(key), *w.attributes.string(key)) << key;
        EXPECT_EQ(*a.attributes.integer("hbig:assembledTiles"), int(kTiles.size()));
        EXPECT_EQ(*a.attributes.matrix("worldToCamera"), *w.attributes.matrix("worldToCamera"));
        float sum = 0;
        for (const std::string& t : tiles) sum += *read_exr(t).attributes.real("renderTimeSeconds");
        EXPECT_FLOAT_EQ(*a.attributes.real("renderTimeSeconds"), sum);
    }
}

TEST(Assemble, GapsOverlapsAndTilesOfOtherRendersAreRefusedWithExit2AndNoOutput)
{
    const auto dir = fresh_dir();
    const auto scene = animated_cornell(dir);
    const std::vector<std::string> tiles = render_tiles(scene, dir, kTiles);
    std::string err;
    const std::string out = " -o " + (dir / "frame.exr").string();
    // A gap: the last tile left out.
    EXPECT_EQ(run_hbig("assemble" + joined({tiles.begin(), tiles.end() - 1}) + out, &err), 2);
    EXPECT_NE(err.find("a tile is missing"), std::string::npos) << err;
    // An overlap: a tile twice.
    EXPECT_EQ(run_hbig("assemble" + joined(tiles) + " " + tiles[1] + out, &err), 2);
    EXPECT_NE(err.find("must not overlap"), std::string::npos) << err;
    // Another seed's tile, another frame size's, another option's.
    std::string other = (dir / "other.exr").string();
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + other + " --pixelbounds 44,45,0,13 --res 45x31 --spp 3 --max-depth 2 --threads 2 --quiet --seed 12", &err), 0);
    EXPECT_EQ(run_hbig("assemble" + joined({tiles[0], tiles[1], other, tiles[3], tiles[4]}) + out, &err), 2);
    EXPECT_NE(err.find("hbig:seed differs"), std::string::npos) << err;
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + other + " --pixelbounds 44,45,0,13 --res 45x31 --spp 4 --max-depth 2 --threads 2 --quiet --seed 11", &err), 0);
    EXPECT_EQ(run_hbig("assemble" + joined({tiles[0], tiles[1], other, tiles[3], tiles[4]}) + out, &err), 2);
    EXPECT_NE(err.find("samplesPerPixel differs"), std::string::npos) << err;
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + other + " --pixelbounds 44,45,0,13 --res 46x31 --spp 3 --max-depth 2 --quiet --seed 11",
                       &err),
              0);
    EXPECT_EQ(run_hbig("assemble" + joined({tiles[0], tiles[1], other, tiles[3], tiles[4]}) + out, &err), 2);
    EXPECT_NE(err.find("display window"), std::string::npos) << err;
    ASSERT_EQ(run_hbig("render " + scene.string() + " -o " + other + " --pixelbounds 44,45,0,13 --aov none" + kOptions, &err), 0);
    EXPECT_EQ(run_hbig("assemble" + joined({tiles[0], tiles[1], other, tiles[3], tiles[4]}) + out, &err), 2);
    EXPECT_NE(err.find("channels"), std::string::npos) << err;
    // Not an image.
    write_text(dir / "notes.exr", "not an image");
    EXPECT_EQ(run_hbig("assemble" + joined({tiles[0], (dir / "notes.exr").string()}) + out, &err), 2);
    EXPECT_NE(err.find("notes.exr"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "frame.exr"));
}

TEST(FarmSubmit, TheRendersBadOptionsAreRefusedBeforeAnythingIsQueued)
{
    const auto dir = fresh_dir();
    const auto scene = animated_cornell(dir);
    const std::string out = " -o " + (dir / "shot.####.exr").string();
    std::string err;
    EXPECT_EQ(run_hbig("farm submit " + scene.string() + out + " --frames 0-3 --spp 0", &err), 2);
    EXPECT_NE(err.find("--spp"), std::string::npos) << err;
    EXPECT_EQ(run_hbig("farm submit " + scene.string() + out + " --frames 0-3 --light-sampling nonesuch", &err), 2);
    EXPECT_EQ(run_hbig("farm submit " + scene.string() + out + " --frames 3-1", &err), 2);
    EXPECT_EQ(run_hbig("farm submit " + scene.string() + out + " --tiles 2x0", &err), 2);
    EXPECT_NE(err.find("--tiles"), std::string::npos) << err;
    EXPECT_EQ(run_hbig("farm submit " + scene.string() + out + " --cropwindow 0,0.5,0,1", &err), 2);
    EXPECT_NE(err.find("--tiles"), std::string::npos) << err;
    EXPECT_EQ(run_hbig("farm submit " + scene.string() + " -o " + (dir / "shot.exr").string() + " --frames 0-3", &err), 2);
    EXPECT_NE(err.find("#"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "shot.farm"));
    EXPECT_EQ(run_hbig("farm status " + (dir / "nothing").string(), &err), 2);
    EXPECT_NE(err.find("job.json"), std::string::npos) << err;
}

}  // namespace
}  // namespace hbig::test
