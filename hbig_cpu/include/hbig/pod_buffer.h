// hbig/pod_buffer.h - uninitialised, 64-byte aligned storage for the grid's
// words and the builders' scratch: allocated once, resized without clearing,
// every element written by whoever fills it.
#ifndef HBIG_POD_BUFFER_H
#define HBIG_POD_BUFFER_H

#include <cstddef>
#include <cstdint>
#include <utility>

namespace hbig {

/// Uninitialised storage for `bytes` bytes, 64-byte aligned, from the
/// process's allocator (aligned operator new), never cleared. In a renderer
/// that has loaded a scene, the allocator hands back memory the loader has
/// already touched, so a build pays no page faults. (Private mappings with
/// transparent huge pages, used before, are faulted in anew by every build:
/// on the project's virtual machine builds were 2x slower in `hbig bench
/// build` and up to 10x in a fresh `hbig render`.) Throws std::bad_alloc.
void* allocate_large(std::size_t bytes);
/// Frees what allocate_large returned for the same size.
void free_large(void* p, std::size_t bytes) noexcept;

/// Uninitialised storage of trivially copyable T from allocate_large; every
/// builder writes every element. Resizing keeps a large enough allocation.
template <class T>
class PodBuffer {
public:
    PodBuffer() = default;
    explicit PodBuffer(std::size_t count) { resize(count); }
    ~PodBuffer() { free_large(data_, capacity_ * sizeof(T)); }
    PodBuffer(PodBuffer&& o) noexcept
        : data_(std::exchange(o.data_, nullptr)), size_(std::exchange(o.size_, 0)),
          capacity_(std::exchange(o.capacity_, 0))
    {
    }
    PodBuffer& operator=(PodBuffer&& o) noexcept
    {
        std::swap(data_, o.data_);
        std::swap(size_, o.size_);
        std::swap(capacity_, o.capacity_);
        return *this;
    }
    T* data() { return data_; }
    const T* data() const { return data_; }
    T* begin() { return data_; }
    T* end() { return data_ + size_; }
    T& operator[](std::size_t i) { return data_[i]; }
    const T& operator[](std::size_t i) const { return data_[i]; }
    std::size_t size() const { return size_; }
    std::size_t capacity() const { return capacity_; }
    /// Resizes; keeps the allocation when it is large enough (contents undefined).
    void resize(std::size_t count)
    {
        if (count > capacity_) {
            T* p = static_cast<T*>(allocate_large(count * sizeof(T)));
            free_large(data_, capacity_ * sizeof(T));
            data_ = p;
            capacity_ = count;
        }
        size_ = count;
    }
    void swap(PodBuffer& o) noexcept
    {
        std::swap(data_, o.data_);
        std::swap(size_, o.size_);
        std::swap(capacity_, o.capacity_);
    }

private:
    T* data_ = nullptr;
    std::size_t size_ = 0, capacity_ = 0;
};

using WordBuffer = PodBuffer<std::uint32_t>;

}  // namespace hbig

#endif  // HBIG_POD_BUFFER_H
