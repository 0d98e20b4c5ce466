// hbig/stopwatch.h - the project's one wall-clock timer (steady clock, ms).
#ifndef HBIG_STOPWATCH_H
#define HBIG_STOPWATCH_H

#include <chrono>

namespace hbig {

/// Started when made; ms() is the time since then.
class Stopwatch {
public:
    double ms() const
    {
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
    }
    /// Starts again from now.
    void restart() { t0_ = std::chrono::steady_clock::now(); }

private:
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace hbig

#endif  // HBIG_STOPWATCH_H
