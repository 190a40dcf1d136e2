#include "fpr/common/time.h"

#include <gtest/gtest.h>

#include <limits>

namespace fpr {
namespace {

TEST(Time, ConvertsAndRoundsToTheNearestNanosecond) {
  EXPECT_EQ(NsFromSeconds(1.5), 1'500'000'000);
  EXPECT_EQ(NsFromSeconds(-0.25), -250'000'000);
  EXPECT_EQ(NsFromSeconds(1e-9 * 0.6), 1);
  EXPECT_EQ(NsFromSeconds(1e-9 * 0.4), 0);
  EXPECT_DOUBLE_EQ(SecondsFromNs(2'500'000'000), 2.5);
  // 50 Hz control ticks stay exact over an hour: the reason stamps are integers.
  EXPECT_EQ(NsFromSeconds(0.02) * 180000, 3600 * kNsPerSecond);
}

TEST(Time, RejectsValuesOutsideInt64AndNaN) {
  EXPECT_THROW(NsFromSeconds(1e10), std::out_of_range);
  EXPECT_THROW(NsFromSeconds(-1e10), std::out_of_range);
  EXPECT_THROW(NsFromSeconds(std::numeric_limits<double>::quiet_NaN()), std::out_of_range);
  EXPECT_NO_THROW(NsFromSeconds(9.2e9));
}

}  // namespace
}  // namespace fpr
