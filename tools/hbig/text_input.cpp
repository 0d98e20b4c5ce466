#include "text_input.h"

#include <hbig/error.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace hbig {
namespace {

std::string read_file(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error(file.string() + ": cannot open the file");
    std::ostringstream s;
    s << in.rdbuf();
    if (in.bad()) throw Error(file.string() + ": cannot read the file");
    return s.str();
}

/// Parses one finite float that spans the whole token; empty string on success, else why not.
std::string parse_float(std::string_view token, float& value)
{
    std::string_view t = token;
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec == std::errc::result_out_of_range) return "'" + std::string(token) + "' is out of float range";
    if (ec != std::errc() || end != t.data() + t.size())
        return "'" + std::string(token) + "' is not a number";
    if (!std::isfinite(value)) return "'" + std::string(token) + "' is not finite";
    return {};
}

/// Calls fn(line_number, values) for every record of `columns` floats.
template <class Fn>
void for_each_record(const std::filesystem::path& file, std::size_t columns, const char* what, Fn&& fn)
{
    const std::string text = read_file(file);
    std::size_t line_no = 0, records = 0, pos = 0;
    std::vector<float> values;
    while (pos < text.size()) {
        std::size_t eol = text.find('\n', pos);
        if (eol == std::string::npos) eol = text.size();
        std::string_view line(text.data() + pos, eol - pos);
        pos = eol + 1;
        ++line_no;
        if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
        values.clear();
        std::size_t i = 0;
        const auto where = [&] { return file.string() + ":" + std::to_string(line_no) + ": "; };
        while (true) {
            while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
            if (i >= line.size()) break;
            std::size_t j = i;
            while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
            float v = 0;
            if (const std::string why = parse_float(line.substr(i, j - i), v); !why.empty())
                throw Error(where() + why);
            values.push_back(v);
            i = j;
        }
        if (values.empty()) continue;
        if (values.size() != columns)
            throw Error(where() + "expected " + std::to_string(columns) + " numbers (" + what +
                             "), found " + std::to_string(values.size()));
        fn(line_no, values, where);
        ++records;
    }
    if (records == 0) throw Error(file.string() + ": no " + std::string(what) + " in the file");
}

}  // namespace

std::vector<Box> read_boxes(const std::filesystem::path& file)
{
    std::vector<Box> boxes;
    for_each_record(file, 6, "lox loy loz hix hiy hiz", [&](std::size_t, const std::vector<float>& v, auto where) {
        const Box b{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
        for (int a = 0; a < 3; ++a)
            if (b.lo[a] > b.hi[a])
                throw Error(where() + "lo > hi on axis " + std::string(1, "xyz"[a]));
        boxes.push_back(b);
    });
    return boxes;
}

std::vector<Vec3> read_points(const std::filesystem::path& file)
{
    std::vector<Vec3> points;
    for_each_record(file, 3, "x y z", [&](std::size_t, const std::vector<float>& v, auto) {
        points.push_back({v[0], v[1], v[2]});
    });
    return points;
}

std::vector<float> parse_float_list(std::string_view text, std::size_t count, std::string_view what)
{
    std::vector<float> values;
    std::size_t pos = 0;
    while (true) {
        const std::size_t comma = text.find(',', pos);
        const std::string_view token = text.substr(pos, comma == std::string_view::npos ? text.npos : comma - pos);
        float v = 0;
        if (const std::string why = parse_float(token, v); !why.empty())
            throw Error(std::string(what) + ": " + why);
        values.push_back(v);
        if (comma == std::string_view::npos) break;
        pos = comma + 1;
    }
    if (values.size() != count)
        throw Error(std::string(what) + ": expected " + std::to_string(count) + " comma-separated numbers, found " +
                         std::to_string(values.size()));
    return values;
}

}  // namespace hbig
