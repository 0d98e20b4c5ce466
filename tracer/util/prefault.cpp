#include "util/prefault.h"

#include <tbb/parallel_for.h>

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>

namespace hbig {

void advise_huge_pages(void* p, std::size_t bytes)
{
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    const auto begin = reinterpret_cast<std::uintptr_t>(p);
    const std::uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1), hi = (begin + bytes) & ~(kHuge - 1);
    if (hi <= lo || hi - lo < 2 * kHuge) return;
    (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // advice: failure changes nothing
}

void prefault(void* p, std::size_t bytes)
{
    constexpr std::size_t kPage = 4096, kMin = std::size_t(1) << 20;
    if (bytes < kMin) return;  // not worth a task
    advise_huge_pages(p, bytes);
    auto* base = static_cast<volatile char*>(p);
    const std::size_t pages = (bytes + kPage - 1) / kPage;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pages, 64), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) base[std::min(i * kPage, bytes - 1)] = 0;
    });
}

}  // namespace hbig
