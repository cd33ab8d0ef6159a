// Wall-clock timing for the stage times every command reports: steady_clock, in seconds.
#pragma once

#include <chrono>

namespace sel {

using Clock = std::chrono::steady_clock;

// Seconds from t0 to now.
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace sel
