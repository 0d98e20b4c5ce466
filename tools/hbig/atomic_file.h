// atomic_file.h - an output file is written whole or not at all (DESIGN.md §9):
// the data goes to a temporary file beside the target, then a rename.
#pragma once

#include <filesystem>
#include <string_view>

namespace hbig {

/// Writes data to path atomically; throws RunError naming the file on failure
/// (and leaves no partial or temporary file behind).
void write_file_atomically(const std::filesystem::path& path, std::string_view data);

}  // namespace hbig
