// text_input.h - strict readers for the plain-text box and point files of
// `hbig query` (DESIGN.md §8): one record per line, `#` starts a comment,
// blank lines are skipped. Every error names the file and line.
#pragma once

#include <hbig/types.h>

#include <filesystem>
#include <string_view>
#include <vector>

namespace hbig {

/// Boxes `lox loy loz hix hiy hiz`; throws Error on a bad number, a
/// wrong column count, NaN/Inf, lo > hi, a missing or empty file.
std::vector<Box> read_boxes(const std::filesystem::path& file);

/// Points `x y z`; throws Error as read_boxes does.
std::vector<Vec3> read_points(const std::filesystem::path& file);

/// Parses `count` comma-separated finite floats (an option value); what names
/// the option in the message.
std::vector<float> parse_float_list(std::string_view text, std::size_t count, std::string_view what);

}  // namespace hbig
