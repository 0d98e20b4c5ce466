// util/sort_distinct.h - sorting a short list of distinct indices (the
// handful of lights in range of a point) without branches.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hbig {

/// Sorts distinct values ascending: a short list (the lights in range of a
/// point, a few dozen) by rank, each value's place being how many are
/// smaller (n^2 compares the compiler vectorizes, no branch to mispredict:
/// at 64 values still a fraction of std::sort's time on random input); a
/// long one with std::sort.
inline void sort_distinct(std::vector<std::uint32_t>& v)
{
    constexpr std::size_t kShort = 64;
    const std::size_t n = v.size();
    if (n > kShort) {
        std::sort(v.begin(), v.end());
        return;
    }
    std::uint32_t in[kShort];
    std::copy(v.begin(), v.end(), in);
    for (std::size_t i = 0; i < n; ++i) {
        std::uint32_t rank = 0;
        for (std::size_t j = 0; j < n; ++j) rank += in[j] < in[i] ? 1u : 0u;
        v[rank] = in[i];
    }
}

}  // namespace hbig
