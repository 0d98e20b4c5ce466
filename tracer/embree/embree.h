// embree/embree.h - RAII ownership of Embree 3 handles and one error callback.
#pragma once

#include <embree3/rtcore.h>

#include <atomic>
#include <cstddef>
#include <string>
#include <utility>

namespace hbig {

/// An Embree device whose errors are collected by one callback; check()
/// turns the first pending one into an hbig::Error.
class EmbreeDevice {
public:
    /// threads = 0: Embree's default (all hardware threads).
    explicit EmbreeDevice(unsigned threads = 0);
    ~EmbreeDevice();
    EmbreeDevice(const EmbreeDevice&) = delete;
    EmbreeDevice& operator=(const EmbreeDevice&) = delete;
    RTCDevice get() const { return device_; }
    /// Throws Error with Embree's message if an error was reported since the last check.
    void check(const char* what) const;
    /// Bytes Embree holds now (its memory monitor), BVHs included.
    std::size_t allocated_bytes() const { return std::size_t(bytes_.load() > 0 ? bytes_.load() : 0); }

private:
    static void on_error(void* self, RTCError code, const char* message);
    static bool on_memory(void* self, ssize_t bytes, bool post);
    std::atomic<long long> bytes_{0};
    RTCDevice device_ = nullptr;
    mutable std::string error_;
};

/// Owns one reference to an Embree handle (scene, geometry).
template <class Handle, void (*Release)(Handle)>
class EmbreeRef {
public:
    EmbreeRef() = default;
    explicit EmbreeRef(Handle h) : h_(h) {}
    ~EmbreeRef()
    {
        if (h_) Release(h_);
    }
    EmbreeRef(EmbreeRef&& o) noexcept : h_(std::exchange(o.h_, nullptr)) {}
    EmbreeRef& operator=(EmbreeRef&& o) noexcept
    {
        std::swap(h_, o.h_);
        return *this;
    }
    Handle get() const { return h_; }

private:
    Handle h_ = nullptr;
};

using EmbreeScene = EmbreeRef<RTCScene, rtcReleaseScene>;
using EmbreeGeometry = EmbreeRef<RTCGeometry, rtcReleaseGeometry>;

}  // namespace hbig
