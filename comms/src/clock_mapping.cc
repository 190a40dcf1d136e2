#include "fpr/comms/clock_mapping.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "fpr/common/error.h"

namespace fpr::comms {

namespace {
bool Sane(TimeNs t) { return t >= -ClockMapping::kMaxClockNs && t <= ClockMapping::kMaxClockNs; }
}  // namespace

bool ClockMapping::AddRoundTrip(TimeNs local_sent_ns, TimeNs remote_ns, TimeNs local_received_ns) {
  if (!Sane(local_sent_ns) || !Sane(remote_ns) || !Sane(local_received_ns)) {
    ++rejected_;
    return false;
  }
  const TimeNs rtt = local_received_ns - local_sent_ns;
  if (rtt < 0 || rtt > config_.max_rtt_ns) {
    ++rejected_;
    return false;
  }
  const TimeNs mid = local_sent_ns + rtt / 2;
  const TimeNs offset = remote_ns - mid;
  // (In double: the fit's offset may be anywhere a past sample put it.)
  if (count_ > 0 &&
      std::abs(static_cast<double>(offset) - FitOffset(mid)) > static_cast<double>(config_.reset_jump_ns)) {
    count_ = 0;  // the autopilot's clock jumped (a reboot): what we knew is void
    next_ = 0;
    ++resets_;
  }
  // The fastest recent round trip sets what "fast" is; the first sample is
  // taken as it comes.
  TimeNs window_min = rtt;
  for (std::size_t k = 0; k < count_; ++k) window_min = std::min(window_min, samples_[k].rtt);
  if (count_ > 0 && static_cast<double>(rtt) > static_cast<double>(window_min) * config_.rtt_factor +
                                                   static_cast<double>(config_.rtt_slack_ns)) {
    ++rejected_;
    return false;
  }
  samples_[next_] = {mid, offset, rtt};
  next_ = (next_ + 1) % kWindow;
  count_ = std::min(count_ + 1, kWindow);
  min_rtt_ = window_min;
  ++used_;
  Fit();
  return true;
}

void ClockMapping::Fit() {
  // Least squares of offset against local time, about the newest sample (so
  // that the numbers stay small), weighting each sample by 1 / rtt: a fast
  // round trip bounds the offset more tightly.
  const Sample& newest = samples_[(next_ + kWindow - 1) % kWindow];
  origin_ = newest.local_mid;
  TimeNs oldest = newest.local_mid;
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < count_; ++k) {
    const Sample& s = samples_[k];
    oldest = std::min(oldest, s.local_mid);
    const double w = 1.0 / (1e3 + static_cast<double>(s.rtt));
    const double x = SecondsFromNs(s.local_mid - origin_);
    const double y = static_cast<double>(s.offset - newest.offset);
    sw += w;
    sx += w * x;
    sy += w * y;
    sxx += w * x * x;
    sxy += w * x * y;
  }
  const double var = sxx - sx * sx / sw;
  if (newest.local_mid - oldest >= config_.min_span_for_skew_ns && var > 0) {
    const double slope = (sxy - sx * sy / sw) / var;  // ns per s
    skew_ = slope * 1e-9;
    offset0_ = static_cast<double>(newest.offset) + (sy - slope * sx) / sw;
  } else {
    skew_ = 0;
    offset0_ = static_cast<double>(newest.offset) + sy / sw;
  }
}

namespace {
// A double of nanoseconds as TimeNs, saturated at the sane range.
TimeNs Saturated(double ns) {
  constexpr double kMax = static_cast<double>(ClockMapping::kMaxClockNs);
  return static_cast<TimeNs>(std::llround(std::clamp(ns, -kMax, kMax)));
}
TimeNs SaturatingAdd(TimeNs a, TimeNs b) {
  TimeNs sum = 0;
  if (__builtin_add_overflow(a, b, &sum)) {
    return a > 0 ? std::numeric_limits<TimeNs>::max() : std::numeric_limits<TimeNs>::min();
  }
  return sum;
}
}  // namespace

double ClockMapping::FitOffset(TimeNs local_ns) const {
  return offset0_ + skew_ * (static_cast<double>(local_ns) - static_cast<double>(origin_));
}

TimeNs ClockMapping::offset_ns(TimeNs local_ns) const { return Saturated(FitOffset(local_ns)); }

TimeNs ClockMapping::ToRemote(TimeNs local_ns) const {
  FPR_INVARIANT(converged(), "the autopilot's clock is not mapped yet");
  return SaturatingAdd(local_ns, offset_ns(local_ns));
}

TimeNs ClockMapping::ToLocal(TimeNs remote_ns) const {
  FPR_INVARIANT(converged(), "the autopilot's clock is not mapped yet");
  // remote = local + offset0 + skew (local - origin): solve for local about origin.
  const TimeNs remote = std::clamp(remote_ns, -kMaxClockNs, kMaxClockNs);
  const double r = static_cast<double>(remote) - static_cast<double>(origin_);  // exact below 2^53 ns (104 days)
  return SaturatingAdd(origin_, Saturated((r - offset0_) / (1.0 + skew_)));
}

}  // namespace fpr::comms
