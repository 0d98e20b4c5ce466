// fuzz/fuzz_file.h - the fuzzers' scratch file: the loaders read paths, so
// each input is written to one file in a private temporary folder.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace hbig::fuzz {

/// Writes data to <private folder>/input<extension> and returns that path.
inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size, const std::string& extension)
{
    static const std::filesystem::path dir = [] {
        std::string t = (std::filesystem::temp_directory_path() / "hbig-fuzz-XXXXXX").string();
        if (!::mkdtemp(t.data())) std::abort();
        return std::filesystem::path(t);
    }();
    const std::filesystem::path file = dir / ("input" + extension);
    std::ofstream(file, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
    return file;
}

}  // namespace hbig::fuzz
