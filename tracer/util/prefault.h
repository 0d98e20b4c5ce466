// util/prefault.h - first touch of a large fresh array on every thread.
//
// A fresh page costs a fault when first written (about 4-5 us on the
// virtual machines this project is measured on: filling 100 MB of fresh
// memory costs more in faults than in work). Faults on different pages are
// served in parallel, so touching the pages of an array about to be filled
// from all threads first takes a fraction of the serial fill's faults.
#pragma once

#include <cstddef>
#include <vector>

namespace hbig {

/// Writes a zero to every page of [p, p + bytes), in parallel. The memory
/// must be writable and hold no object yet (a buffer before it is filled,
/// a vector's reserved capacity before it is constructed).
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
