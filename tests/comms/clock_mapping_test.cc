// The autopilot's clock onto ours, against a stand-in clock that is offset
// and drifts (50 ppm, a poor crystal), with delays that jitter and spike.
#include "fpr/comms/clock_mapping.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

#include "fpr/common/error.h"

namespace fpr::comms {
namespace {

struct RemoteClock {
  TimeNs boot_offset_ns = -3'700'000'000;  // the autopilot booted 3.7 s after our clock's zero
  double drift = 50e-6;
  TimeNs At(TimeNs local_ns) const {
    return static_cast<TimeNs>(std::llround(static_cast<double>(local_ns + boot_offset_ns) * (1.0 + drift)));
  }
};

// Round trips every `period` from `t0` for `duration`, each direction's delay
// 0.2 ms plus an exponential jitter of mean 0.3 ms, one in ten delayed 20 ms
// more (a busy UART, a scheduler hiccup).
TimeNs Exchange(ClockMapping& map, const RemoteClock& remote, TimeNs t0, TimeNs duration, TimeNs period,
                std::mt19937& rng) {
  std::exponential_distribution<double> jitter(1.0 / 0.3e6);
  std::uniform_real_distribution<double> u(0, 1);
  TimeNs t = t0;
  for (; t < t0 + duration; t += period) {
    const auto up = static_cast<TimeNs>(0.2e6 + jitter(rng) + (u(rng) < 0.1 ? 20e6 : 0));
    const auto down = static_cast<TimeNs>(0.2e6 + jitter(rng) + (u(rng) < 0.1 ? 20e6 : 0));
    map.AddRoundTrip(t, remote.At(t + up), t + up + down);
  }
  return t;
}

TEST(ClockMapping, FollowsAnOffsetAndADrift) {
  ClockMapping map;
  RemoteClock remote;
  std::mt19937 rng(7);
  TimeNs t = 10 * kNsPerSecond;
  t = Exchange(map, remote, t, kNsPerSecond, 100'000'000, rng);  // fast at first, as the client does
  ASSERT_TRUE(map.converged());
  t = Exchange(map, remote, t, 60 * kNsPerSecond, kNsPerSecond, rng);
  EXPECT_GT(map.rejected(), 0) << "the 20 ms spikes were left out";
  // The drift: 50 ppm within 5 ppm.
  EXPECT_NEAR(map.skew(), 50e-6, 5e-6);
  // A stamp now, and one second ahead (extrapolated): within 0.3 ms. The
  // jitter's asymmetry alone is about 0.2 ms; a mapping without the drift
  // would be 3 ms off after a minute.
  for (const TimeNs local : {t, t + kNsPerSecond}) {
    EXPECT_LT(std::llabs(map.ToLocal(remote.At(local)) - local), 300'000) << SecondsFromNs(local);
    EXPECT_LT(std::llabs(map.ToRemote(local) - remote.At(local)), 300'000);
  }
}

TEST(ClockMapping, StartsOverWhenTheAutopilotReboots) {
  ClockMapping map;
  RemoteClock remote;
  std::mt19937 rng(3);
  TimeNs t = Exchange(map, remote, 0, 5 * kNsPerSecond, 100'000'000, rng);
  remote.boot_offset_ns = -t;  // rebooted now: its clock starts again at zero
  t = Exchange(map, remote, t, 2 * kNsPerSecond, 100'000'000, rng);
  EXPECT_EQ(map.resets(), 1);
  ASSERT_TRUE(map.converged());
  EXPECT_LT(std::llabs(map.ToLocal(remote.At(t)) - t), 300'000);
}

TEST(ClockMapping, RefusesImpossibleRoundTrips) {
  ClockMapping map;
  EXPECT_FALSE(map.AddRoundTrip(1000, 5, 900)) << "received before sent";
  EXPECT_FALSE(map.AddRoundTrip(0, 5, 200'000'000)) << "slower than 100 ms";
  EXPECT_EQ(map.rejected(), 2);
  EXPECT_FALSE(map.converged());
  EXPECT_THROW(map.ToLocal(0), InvariantError);
}

// A stranger's TIMESYNC and stamps at the ends of int64 (the MAVLink fuzz
// target's find: the offset's arithmetic overflowed): not used, and a
// converged mapping saturates instead of wrapping around.
TEST(ClockMapping, ClockReadingsNoClockGivesAreRefusedAndSaturated) {
  ClockMapping map;
  const TimeNs lowest = std::numeric_limits<TimeNs>::min(), highest = std::numeric_limits<TimeNs>::max();
  EXPECT_FALSE(map.AddRoundTrip(1'000'000, lowest, 1'500'000));
  EXPECT_FALSE(map.AddRoundTrip(1'000'000, highest, 1'500'000));
  EXPECT_EQ(map.rejected(), 2);
  const RemoteClock remote;
  std::mt19937 rng(3);
  Exchange(map, remote, 1'000'000'000, 3'000'000'000, 100'000'000, rng);
  ASSERT_TRUE(map.converged());
  EXPECT_FALSE(map.AddRoundTrip(4'000'000'000, highest, 4'000'500'000)) << "no jump to the end of time";
  ASSERT_TRUE(map.converged()) << "the mapping was not reset by it";
  EXPECT_GT(map.ToLocal(highest), 0);
  EXPECT_LE(map.ToLocal(highest), ClockMapping::kMaxClockNs + 4'000'000'000);
  EXPECT_LT(map.ToLocal(lowest), 0);
  EXPECT_NEAR(static_cast<double>(map.ToLocal(remote.At(2'000'000'000))), 2e9, 1e6) << "ordinary stamps unchanged";
}

}  // namespace
}  // namespace fpr::comms
