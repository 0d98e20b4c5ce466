// bench/common.h - what every `hbig bench` study shares: the light-like test
// data, medians, the machine's name, and results written as a table (CSV,
// JSON) and a gnuplot PNG. Benchmarks print ratios measured side by side in
// one run; they never pass or fail on time.
#pragma once

#include <hbig/grid.h>

#include "scenegen/room.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace hbig::bench {

// The benchmark room (kRoom) and points uniform in it (room_points): scenegen/room.h.

/// n cubes with centres uniform in the room and sides jittered by +-50%
/// around the side that gives about `candidates` containing boxes per point.
std::vector<Box> room_lights(std::uint32_t n, double candidates, std::uint64_t seed);

/// A camera-like sweep: a pinhole at one end of the room looking down its
/// length; each pixel (scanline order) gives the point where its ray leaves
/// the room, so neighbouring points are close, as shading points are.
std::vector<Vec3> coherent_points(std::size_t m);

double median(std::vector<double> v);

/// CPU model and hardware thread count.
std::string machine_name();

/// Rows of named values, written as CSV and JSON (with the run's context).
class Table {
public:
    explicit Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}
    /// One value per column, in column order.
    void add(std::vector<nlohmann::json> row);
    const std::vector<std::vector<nlohmann::json>>& rows() const { return rows_; }
    std::string csv() const;
    /// {"context": context, "rows": [{column: value, ...}, ...]}.
    nlohmann::json json(const nlohmann::json& context) const;

private:
    std::vector<std::string> columns_;
    std::vector<std::vector<nlohmann::json>> rows_;
};

/// One line of a plot: its title and (x, y) points.
struct Series {
    std::string title;
    std::vector<std::pair<double, double>> points;
};

/// Curves by title, each (x, y) points.
using Curves = std::map<std::string, std::vector<std::pair<double, double>>>;

/// Draws the series into a PNG with gnuplot (log scales where asked),
/// written whole or not at all (util/atomic_file.h); a missing gnuplot gives
/// a warning on standard error and false, not a failure; a gnuplot that
/// leaves no whole PNG throws OutputError (exit 1), the old PNG intact.
bool plot_png(const std::filesystem::path& png, const std::string& title, const std::string& xlabel,
              const std::string& ylabel, const std::vector<Series>& series, bool logx, bool logy);

}  // namespace hbig::bench
