#include "util/prefault.h"

#include <tbb/parallel_for.h>

#include <algorithm>

namespace hbig {

void prefault(void* p, std::size_t bytes)
{
    constexpr std::size_t kPage = 4096, kMin = std::size_t(1) << 20;
    if (bytes < kMin) return;  // not worth a task
    auto* base = static_cast<volatile char*>(p);
    const std::size_t pages = (bytes + kPage - 1) / kPage;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pages, 64), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) base[std::min(i * kPage, bytes - 1)] = 0;
    });
}

}  // namespace hbig
