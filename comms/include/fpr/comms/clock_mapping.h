// The autopilot's clock on the program's: from MAVLink TIMESYNC (#111) round
// trips, a filtered line remote = local + offset + skew (local - origin), so
// that the autopilot's attitude and gyro stamps and the camera's exposure
// stamps share one time line (the estimator fuses them at the stamp, paper
// section 3.3).
//
// A round trip: we send tc1 = 0, ts1 = our clock; the autopilot answers with
// tc1 = its clock and ts1 echoed; we read it at our clock t_received. Its
// stamp is assumed taken at the midpoint (the error is half the asymmetry of
// the two directions' delays, which nobody can observe). Round trips much
// slower than the fastest recent one carry queueing delay and are left out;
// the line is fit by least squares over the last kWindow kept samples. A jump
// of the offset (the autopilot rebooted) starts the fit over.
//
// Why not PX4's own filter: it runs in the autopilot, on its side; ours must
// map the other way, with the drift (crystals drift tens of ppm: 50 ppm is
// 3 ms a minute, a tenth of a camera period) estimated rather than ignored.
// No allocation; time comes in as arguments.
#pragma once

#include <array>
#include <cstddef>

#include "fpr/common/time.h"

namespace fpr::comms {

struct ClockMappingConfig {
  // A round trip slower than min_rtt * rtt_factor + rtt_slack is not used.
  double rtt_factor = 2.0;
  TimeNs rtt_slack_ns = 500'000;
  TimeNs max_rtt_ns = 100'000'000;              // never trusted beyond: 100 ms
  TimeNs reset_jump_ns = 500'000'000;           // an offset this far from the fit: the autopilot rebooted
  std::size_t min_samples = 5;                  // before converged()
  TimeNs min_span_for_skew_ns = 2'000'000'000;  // fit the drift only over at least 2 s
};

class ClockMapping {
 public:
  static constexpr std::size_t kWindow = 64;
  // Beyond this (146 years from a clock's epoch) a stamp is no clock's: a
  // round trip with one is not used, and ToLocal saturates there, so that
  // the arithmetic on a stranger's stamps cannot overflow (the MAVLink fuzz
  // target found a TIMESYNC that did).
  static constexpr TimeNs kMaxClockNs = TimeNs{1} << 62;
  explicit ClockMapping(const ClockMappingConfig& config = {}) : config_(config) {}

  // One round trip; returns whether the sample was used.
  bool AddRoundTrip(TimeNs local_sent_ns, TimeNs remote_ns, TimeNs local_received_ns);

  bool converged() const { return count_ >= config_.min_samples; }
  // The remote stamp on the local clock (requires converged()); a stamp
  // beyond +-kMaxClockNs is taken as that bound.
  TimeNs ToLocal(TimeNs remote_ns) const;
  TimeNs ToRemote(TimeNs local_ns) const;

  double skew() const { return skew_; }     // remote seconds per local second, minus 1
  TimeNs offset_ns(TimeNs local_ns) const;  // remote - local at local_ns
  TimeNs min_rtt_ns() const { return min_rtt_; }
  long used() const { return used_; }
  long rejected() const { return rejected_; }
  long resets() const { return resets_; }

 private:
  struct Sample {
    TimeNs local_mid = 0;
    TimeNs offset = 0;  // remote - local_mid
    TimeNs rtt = 0;
  };
  void Fit();
  ClockMappingConfig config_;
  std::array<Sample, kWindow> samples_{};
  std::size_t next_ = 0, count_ = 0;
  TimeNs min_rtt_ = 0;
  // The fit's offset at local_ns, unrounded and unbounded (offset_ns rounds
  // and saturates it).
  double FitOffset(TimeNs local_ns) const;
  // The fit: offset(local) = offset0_ + skew_ (local - origin_).
  TimeNs origin_ = 0;
  double offset0_ = 0;
  double skew_ = 0;
  long used_ = 0, rejected_ = 0, resets_ = 0;
};

}  // namespace fpr::comms
