// embree/embree.h - RAII ownership of Embree 3 handles and one error callback.
#pragma once

#include <hbig/error.h>
#include <hbig/types.h>

#include <embree3/rtcore.h>

#include <algorithm>

#include <atomic>
#include <stdexcept>
#include <cstddef>
#include <string>
#include <utility>

namespace hbig {

/// A failure inside Embree (out of memory, an invalid operation): a run
/// failure, exit status 1, not bad input.
class EmbreeError : public RunError {
public:
    using RunError::RunError;
};

/// An Embree device whose errors are collected by one callback; check()
/// turns the first pending one into an EmbreeError.
class EmbreeDevice {
public:
    /// threads = 0: Embree's default (all hardware threads).
    explicit EmbreeDevice(unsigned threads = 0);
    ~EmbreeDevice();
    EmbreeDevice(const EmbreeDevice&) = delete;
    EmbreeDevice& operator=(const EmbreeDevice&) = delete;
    RTCDevice get() const { return device_; }
    /// Throws EmbreeError with Embree's message if an error was reported since the last check.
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

/// Embree discards primitives whose bounds reach beyond about 1.8e18, so box
/// lookups clamp bounds and query points to [-kEmbreeReach, kEmbreeReach].
/// Clamping is monotone (p in box implies clamp(p) in clamp(box)), so no
/// containing box is lost; callbacks test the original box and point.
inline constexpr float kEmbreeReach = 1e18f;
inline float clamp_to_embree_reach(float x) { return std::clamp(x, -kEmbreeReach, kEmbreeReach); }

/// A committed scene of one user geometry over n boxes (its user data),
/// with the given bounds and, optionally, intersect and occluded callbacks.
/// Throws EmbreeError with Embree's message if the build failed.
EmbreeScene make_box_scene(const EmbreeDevice& device, const Box* boxes, std::size_t n, RTCBoundsFunction bounds,
                           RTCIntersectFunctionN intersect = nullptr, RTCOccludedFunctionN occluded = nullptr);
/// A box scene of make_box_scene made over new boxes (its geometry's count,
/// user data and bounds), recommitted. Throws EmbreeError.
void update_box_scene(const EmbreeDevice& device, RTCScene scene, const Box* boxes, std::size_t n, RTCBoundsFunction bounds);

}  // namespace hbig
