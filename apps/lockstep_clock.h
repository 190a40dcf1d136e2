// The lockstep clock of fpr-drone and fpr-teleop (fpr-sitl --lockstep).
#pragma once
#include <algorithm>
#include <atomic>
#include <string>

#include "fpr/common/config.h"
#include "fpr/common/time.h"
#include "fpr/comms/dds.h"
#include "fpr/io/clock.h"

namespace fpr::apps {

// Lockstep (fpr-sitl --lockstep): the program's time is the simulator's
// /clock, and it answers each tick on its own topic once the tick's work is
// done and flushed, so the world advances only when every program has
// answered. A tick seen again (the world's answer was lost, or the start's
// handshake) is answered again. The world gone (no tick for 30 s of wall
// time) ends the program: nothing else would.
class LockstepClock {
 public:
  // `program`: drone<i> or operator; `signals`: the program's count of
  // SIGINT/SIGTERM (a second one leaves at once).
  LockstepClock(comms::DdsParticipant& p, const std::string& program, const std::atomic<int>& signals)
      : ticks_(p, {"/clock"}), answer_(p, comms::LockstepAnswerTopic(program)), signals_(signals) {}
  // Waits for the first tick (the program's start), up to `timeout_s`.
  TimeNs First(double timeout_s) {
    const TimeNs until = io::MonotonicNs() + NsFromSeconds(timeout_s);
    while (now_ < 0 && io::MonotonicNs() < until && signals_.load() == 0) {
      ticks_.Wait(100'000'000);
      ticks_.Take([&](int, TimeNs t) { now_ = std::max(now_, t); });
    }
    if (now_ < 0) {
      throw ConfigError("--lockstep: no tick of /clock within " + std::to_string(static_cast<int>(timeout_s)) +
                        " s on this DDS domain (is fpr-sitl --lockstep running on it?)");
    }
    return now_;
  }
  // Waits for a tick after the one answered; false when the world has gone
  // silent for 30 s or a second signal asks to leave at once.
  bool Next() {
    TimeNs since = io::MonotonicNs();
    for (;;) {
      bool later = false, again = false;
      ticks_.Wait(100'000'000);
      ticks_.Take([&](int, TimeNs t) {
        if (t > now_) now_ = t, later = true;
        if (t == now_ && !later) again = true;
      });
      if (later) return true;
      if (again) {
        answer_.Publish(now_);
        since = io::MonotonicNs();
      }
      if (signals_.load() > 1 || SecondsFromNs(io::MonotonicNs() - since) > 30.0) return false;
    }
  }
  void Answer() {
    answer_.Publish(now_);
    ++ticks_answered_;
  }
  TimeNs now() const { return now_; }
  long ticks_answered() const { return ticks_answered_; }

 private:
  comms::DdsClockSubscriber ticks_;
  comms::DdsClockPublisher answer_;
  TimeNs now_ = -1;
  long ticks_answered_ = 0;
  const std::atomic<int>& signals_;
};

}  // namespace fpr::apps
