// The program's clocks, read here (operating-system I/O) and nowhere in the
// core libraries, which take time as arguments: the monotonic clock every
// stamp of a running program is on (CLOCK_MONOTONIC, which V4L2 drivers
// stamp frames with too), and its offset to the realtime clock that stamps
// on the wire use (DDS headers, MAVLink signing).
#pragma once

#include <chrono>

#include "fpr/common/time.h"

namespace fpr::io {

inline TimeNs MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Realtime minus monotonic, now (it moves when the realtime clock is set).
inline TimeNs UnixMinusMonotonicNs() {
  const TimeNs unix_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  return unix_ns - MonotonicNs();
}

}  // namespace fpr::io
