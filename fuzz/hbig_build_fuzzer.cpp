// fuzz_hbig_build: arbitrary boxes (any float bits: NaN, infinities, huge,
// degenerate, identical) and options into Grid::build, then the query
// contract checked against brute force: every box that contains a probe
// point is a candidate (DESIGN.md §3), candidates are distinct and in range.
#include <hbig/error.h>
#include <hbig/grid.h>

#include <cstdlib>
#include <cstring>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size < 4) return 0;
    hbig::BuildOptions options;
    options.resolution = 1u + (std::uint32_t(data[0]) | (std::uint32_t(data[1] & 0x3) << 8));  // 1..1024
    options.sort = data[2] & 1 ? hbig::Toggle::On : hbig::Toggle::Off;
    options.hierarchy = data[2] & 2 ? hbig::Toggle::On : hbig::Toggle::Off;
    options.threads = 1;
    const std::size_t box_count = std::min<std::size_t>(data[3], (size - 4) / 24);
    std::vector<hbig::Box> boxes(box_count);
    if (box_count) std::memcpy(boxes.data(), data + 4, box_count * sizeof(hbig::Box));
    const std::uint8_t* rest = data + 4 + box_count * 24;
    const std::size_t point_count = std::min<std::size_t>((size - 4 - box_count * 24) / 12, 64);
    std::vector<hbig::Vec3> points(point_count);
    if (point_count) std::memcpy(points.data(), rest, point_count * sizeof(hbig::Vec3));
    // Probe the boxes' own corners and centres too: the faces are where
    // slab rounding bites.
    for (const hbig::Box& b : boxes) {
        points.push_back(b.lo);
        points.push_back(b.hi);
        points.push_back(hbig::centroid(b));
    }
    hbig::Grid grid;
    try {
        grid = hbig::Grid::build(boxes, options);
    } catch (const hbig::Error&) {
        return 0;  // invalid entries or sizes are refused, by contract
    }
    std::vector<std::uint8_t> seen(boxes.size());
    for (const hbig::Vec3& p : points) {
        std::fill(seen.begin(), seen.end(), 0);
        grid.for_each_candidate(p, [&](std::uint32_t e) {
            if (e >= boxes.size() || seen[e]++) std::abort();  // out of range or reported twice
        });
        for (std::size_t e = 0; e < boxes.size(); ++e)
            if (boxes[e].contains(p) && grid.bounds().contains(p) && !seen[e]) std::abort();  // a false negative
    }
    return 0;
}
