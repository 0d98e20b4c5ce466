// util/png_check.h - whether a file is a whole PNG, without decoding it: the
// signature, and the IEND chunk as its last 12 bytes (a PNG cut short
// anywhere lacks it). The image writer's read-back (util/oiio_plugin.cpp)
// and `hbig bench`'s gnuplot plots check their files with it.
#pragma once

#include <cstdio>
#include <cstring>
#include <string>

namespace hbig {

inline bool whole_png(const std::string& path)
{
    static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    static constexpr unsigned char kEnd[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82};
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    unsigned char head[8] = {}, tail[12] = {};
    const bool ok = std::fread(head, 1, 8, f) == 8 && std::memcmp(head, kSignature, 8) == 0 && std::fseek(f, -12, SEEK_END) == 0 &&
                    std::fread(tail, 1, 12, f) == 12 && std::memcmp(tail, kEnd, 12) == 0;
    std::fclose(f);
    return ok;
}

}  // namespace hbig
