// Wall-clock seconds for the figures in logs and summary.json (timings are measured by the
// benchmarks, not by tests).
#pragma once

#include <chrono>

namespace cosim {

using WallClock = std::chrono::steady_clock;

// Seconds of wall time since `start`.
inline double seconds_since(WallClock::time_point start) {
  return std::chrono::duration<double>(WallClock::now() - start).count();
}

}  // namespace cosim
