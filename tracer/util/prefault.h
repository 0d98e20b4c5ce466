// util/prefault.h - first touch of a large fresh array on every thread, in
// transparent huge pages where the kernel has them.
//
// A fresh page costs a fault when first written, and the kernel zeroes it
// (4-12 us a 4 KiB page on the virtual machines this project is measured
// on: 1 GiB of fresh memory takes 3 s to touch, more than a million
// decals' work). Two things cut that: transparent huge pages (one fault and
// one zeroing per 2 MiB: the same GiB in 1.6 s), which Debian's kernels give
// to memory that asks for them (madvise mode), and faults on different
// pages served in parallel, so touching the pages of an array about to be
// filled from all threads first takes a fraction of the serial fill's.
#pragma once

#include <cstddef>
#include <vector>

namespace hbig {

/// Asks for transparent huge pages (madvise MADV_HUGEPAGE) for the 2 MiB
/// pages that lie wholly inside [p, p + bytes), where that is at least
/// 4 MiB and not yet touched. Harmless where the kernel has no THP, or has
/// them always (then it is what already happens).
void advise_huge_pages(void* p, std::size_t bytes);

/// advise_huge_pages, then writes a zero to every page of [p, p + bytes),
/// in parallel. The memory must be writable and hold no object yet (a
/// buffer before it is filled, a vector's reserved capacity before it is
/// constructed).
void prefault(void* p, std::size_t bytes);

/// v.reserve(n) and prefault of the new storage: for an empty vector about
/// to be resized to n elements.
template <class T>
void reserve_prefaulted(std::vector<T>& v, std::size_t n)
{
    if (!v.empty() || n <= v.capacity()) return;
    v.reserve(n);
    prefault(v.data(), n * sizeof(T));
}

}  // namespace hbig
