#include "fpr/common/time.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace fpr {

TimeNs NsFromSeconds(double seconds) {
  const double ns = std::round(seconds * 1e9);
  // 2^63 is exactly representable; anything at or beyond it overflows.
  constexpr double kLimit = 9223372036854775808.0;
  if (!(ns > -kLimit && ns < kLimit)) {
    throw std::out_of_range("NsFromSeconds: " + std::to_string(seconds) + " s does not fit in int64 nanoseconds");
  }
  return static_cast<TimeNs>(ns);
}

}  // namespace fpr
