// Time stamps. Every stamp in the toolkit is a signed 64-bit count of nanoseconds
// (docs/frames.md): exact, totally ordered, and good for 292 years either side
// of the epoch. Core libraries receive stamps as arguments and never read a clock.
#pragma once

#include <cstdint>

namespace fpr {

using TimeNs = std::int64_t;

inline constexpr TimeNs kNsPerSecond = 1'000'000'000;

constexpr double SecondsFromNs(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }

// Rounds to the nearest nanosecond. Throws std::out_of_range for values that do
// not fit in TimeNs (|seconds| > ~9.2e9) and for NaN.
TimeNs NsFromSeconds(double seconds);

}  // namespace fpr
