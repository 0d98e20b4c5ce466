#include "option_checks.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

namespace hbig {
namespace {

bool starts_with(const std::string& s, std::string_view prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

/// The whole of text parses as T (std::from_chars: no wrap, no overflow).
template <class T>
bool parses_as(const std::string& text, T& value)
{
    const char* end = text.data() + text.size();
    const char* begin = text.data();
    if constexpr (std::is_floating_point_v<T>) {
        if (begin != end && *begin == '+') ++begin;  // from_chars takes no leading '+'
    }
    const auto [p, ec] = std::from_chars(begin, end, value);
    return ec == std::errc() && p == end;
}

const CLI::Validator kUnsigned(
    [](std::string& s) -> std::string {
        std::uint64_t v = 0;
        return parses_as(s, v) ? std::string() : "'" + s + "' is not a non-negative integer up to " + std::to_string(UINT64_MAX);
    },
    "", "unsigned");

const CLI::Validator kSigned(
    [](std::string& s) -> std::string {
        std::int64_t v = 0;
        return parses_as(s, v) ? std::string() : "'" + s + "' is not an integer in 64 bits";
    },
    "", "signed");

const CLI::Validator kFinite(
    [](std::string& s) -> std::string {
        float v = 0;
        return parses_as(s, v) && std::isfinite(v) ? std::string() : "'" + s + "' is not a finite number in float range";
    },
    "", "finite");

}  // namespace

void add_number_checks(CLI::App& app)
{
    for (CLI::Option* o : app.get_options()) {
        const std::string type = o->get_type_name();
        // The first check runs first; CLI11 still converts to the exact
        // width after it (a uint32_t option refuses 2^32 there).
        if (starts_with(type, "UINT")) o->check(kUnsigned);
        else if (starts_with(type, "INT")) o->check(kSigned);
        else if (starts_with(type, "FLOAT")) o->check(kFinite);
    }
    for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) add_number_checks(*sub);
}

}  // namespace hbig
