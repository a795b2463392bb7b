// Wall-clock intervals in milliseconds on the monotonic clock: what every timing the
// commands report (load, build, render) is measured with.
#pragma once

#include <chrono>

namespace util {

class Stopwatch {
public:
    Stopwatch() : start_(Clock::now()) {}
    void restart() { start_ = Clock::now(); }
    double ms() const { return std::chrono::duration<double, std::milli>(Clock::now() - start_).count(); }

private:
    using Clock = std::chrono::steady_clock;
    Clock::time_point start_;
};

}  // namespace util
