#include "fpr/common/time.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace fpr {

TimeNs NsFromSeconds(double seconds) {
  const double ns = std::round(seconds * 1e9);
  // 2^63 is exactly representable; anything at or beyond it overflows.
  constexpr double kLimit = 9223372036854775808.0;
  if (!(ns > -kLimit && ns < kLimit)) {
    // %.6g: std::to_string printed 1e300 with 300 digits.
    char text[96];
    std::snprintf(text, sizeof text, "a time of %.6g s does not fit in int64 nanoseconds (292 years)", seconds);
    throw std::out_of_range(text);
  }
  return static_cast<TimeNs>(ns);
}

}  // namespace fpr
