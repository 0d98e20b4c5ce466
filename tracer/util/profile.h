// util/profile.h - time stamps for --profile: where a frame's path tracing
// time goes, counted in ticks and compared as shares (render/integrator.h's
// FrameProfile).
#pragma once

#include <chrono>
#include <cstdint>

#if defined(__x86_64__)
#include <x86intrin.h>
#endif

namespace hbig {

/// A time stamp: the CPU's time-stamp counter on x86-64, else steady_clock's
/// nanoseconds.
inline std::uint64_t profile_ticks()
{
#if defined(__x86_64__)
    return __rdtsc();
#else
    return std::uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
#endif
}

/// Adds the ticks from construction to destruction to *into (nothing, and no
/// time stamp read, when into is null).
class ProfileScope {
public:
    explicit ProfileScope(std::uint64_t* into) : into_(into), t0_(into ? profile_ticks() : 0) {}
    ~ProfileScope()
    {
        if (into_) *into_ += profile_ticks() - t0_;
    }
    ProfileScope(const ProfileScope&) = delete;
    ProfileScope& operator=(const ProfileScope&) = delete;

private:
    std::uint64_t* into_;
    std::uint64_t t0_;
};

}  // namespace hbig
