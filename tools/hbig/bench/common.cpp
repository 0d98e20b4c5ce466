#include "bench/common.h"

#include "util/atomic_file.h"
#include "util/png_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cerrno>
#include <sys/wait.h>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

namespace hbig::bench {

std::vector<Box> room_lights(std::uint32_t n, double candidates, std::uint64_t seed)
{
    return room_boxes(n, seed, {.per_point = candidates});
}

std::vector<Vec3> coherent_points(std::size_t m)
{
    const std::size_t w = std::max<std::size_t>(1, std::size_t(std::sqrt(double(m) * 16.0 / 9.0)));
    const std::size_t h = std::max<std::size_t>(1, m / w);
    const Vec3 eye{0.5f, 6.5f, 7.0f};
    std::vector<Vec3> p;
    p.reserve(w * h);
    for (std::size_t y = 0; y < h; ++y)
        for (std::size_t x = 0; x < w; ++x) {
            const float u = (float(x) + 0.5f) / float(w) * 2 - 1, v = (float(y) + 0.5f) / float(h) * 2 - 1;
            const Vec3 d{1.0f, v * 0.5f, u * 0.9f};
            float t = 1e30f;
            for (int a = 0; a < 3; ++a) {
                if (d[a] > 0) t = std::min(t, (kRoom.hi[a] - eye[a]) / d[a]);
                if (d[a] < 0) t = std::min(t, (kRoom.lo[a] - eye[a]) / d[a]);
            }
            t *= 0.999f;  // just inside the wall
            p.push_back({eye.x + d.x * t, eye.y + d.y * t, eye.z + d.z * t});
        }
    return p;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
}

std::string machine_name()
{
    std::ifstream cpu("/proc/cpuinfo");
    std::string line, model = "unknown CPU";
    while (std::getline(cpu, line))
        if (line.rfind("model name", 0) == 0) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    return model + " (" + std::to_string(std::thread::hardware_concurrency()) + " hardware threads)";
}

void Table::add(std::vector<nlohmann::json> row)
{
    row.resize(columns_.size());
    rows_.push_back(std::move(row));
}

std::string Table::csv() const
{
    std::ostringstream s;
    for (std::size_t i = 0; i < columns_.size(); ++i) s << (i ? "," : "") << columns_[i];
    s << '\n';
    for (const auto& row : rows_) {
        for (std::size_t i = 0; i < row.size(); ++i) {
            if (i) s << ',';
            if (row[i].is_string())
                s << '"' << row[i].get<std::string>() << '"';
            else
                s << row[i].dump();
        }
        s << '\n';
    }
    return s.str();
}

nlohmann::json Table::json(const nlohmann::json& context) const
{
    nlohmann::json j;
    j["context"] = context;
    j["rows"] = nlohmann::json::array();
    for (const auto& row : rows_) {
        nlohmann::json r;
        for (std::size_t i = 0; i < columns_.size(); ++i) r[columns_[i]] = row[i];
        j["rows"].push_back(r);
    }
    return j;
}

bool plot_png(const std::filesystem::path& png, const std::string& title, const std::string& xlabel,
              const std::string& ylabel, const std::vector<Series>& series, bool logx, bool logy)
{
    // gnuplot draws into the temporary file of an atomic output, which
    // replaces png only once it is a whole PNG: a failed or cut-short plot
    // leaves the old one (or none) and no partial file.
    AtomicOutput out(png);
    std::ostringstream script;
    script << "set terminal pngcairo size 900,600 font 'sans,11'\n"
           << "set output '" << out.temp_path() << "'\n"
           << "set title \"" << title << "\" noenhanced\n"
           << "set xlabel \"" << xlabel << "\" noenhanced\nset ylabel \"" << ylabel << "\" noenhanced\n"
           << "set key left top noenhanced\nset grid\n"
           << (logx ? "set logscale x 2\n" : "") << (logy ? "set logscale y\n" : "") << "plot ";
    std::ostringstream data;
    for (std::size_t i = 0; i < series.size(); ++i) {
        script << (i ? ", " : "") << "'-' using 1:2 with linespoints lw 2 title \"" << series[i].title << "\"";
        for (const auto& [x, y] : series[i].points) data << x << ' ' << y << '\n';
        data << "e\n";
    }
    script << '\n' << data.str() << "unset output\n";
    // The script goes to gnuplot's standard input: no script file to leave behind.
    // No gnuplot (the shell's 127): a warning, the study's tables stand. A
    // gnuplot that ran but left no whole PNG (a full disk, a file-size
    // limit) is a failed output: exit 1, as for every other file.
    FILE* gp = ::popen("gnuplot 2>/dev/null", "w");
    if (!gp) throw OutputError(png.string() + ": cannot start gnuplot (" + std::strerror(errno) + ")");
    const std::string text = script.str();
    const bool sent = std::fwrite(text.data(), 1, text.size(), gp) == text.size();
    const int status = ::pclose(gp);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
        std::cerr << "hbig bench: gnuplot is missing; " << png.string() << " not drawn\n";
        return false;
    }
    if (!sent || status != 0 || !whole_png(out.temp_path()))
        throw OutputError(png.string() + ": cannot write (gnuplot failed or left an incomplete PNG)");
    out.commit();
    return true;
}

}  // namespace hbig::bench
