#include "fpr/sim/message_bus.h"

#include <algorithm>

namespace fpr::sim {

MessageBus::MessageBus(const BusConfig& config, int drones, std::uint64_t seed)
    : config_(config), drones_(drones), rng_(seed * 6364136223846793005ull + 1442695040888963407ull) {}

void MessageBus::Publish(TimeNs t_ns, const control::InformationVector& zeta) {
  ++published_;
  const double t = SecondsFromNs(t_ns);
  for (const BusConfig::Blackout& b : config_.blackouts) {
    if (t >= b.from_s && t < b.to_s && (b.drone < 0 || b.drone == zeta.drone)) {
      lost_ += drones_ - 1;
      return;
    }
  }
  std::uniform_real_distribution<double> u(0, 1);
  for (int to = 0; to < drones_; ++to) {
    if (to == zeta.drone) continue;
    if (u(rng_) < config_.loss) {
      ++lost_;
      continue;
    }
    const TimeNs due = t_ns + NsFromSeconds(config_.latency_s + config_.jitter_s * u(rng_));
    const Pending p{due, to, zeta};
    pending_.insert(std::upper_bound(pending_.begin(), pending_.end(), p,
                                     [](const Pending& a, const Pending& b) { return a.due < b.due; }),
                    p);
  }
}

void MessageBus::DeliverUntil(TimeNs t_ns,
                              const std::function<void(int to, const control::InformationVector&)>& deliver) {
  while (!pending_.empty() && pending_.front().due <= t_ns) {
    const Pending p = pending_.front();
    pending_.pop_front();
    ++delivered_;
    deliver(p.to, p.zeta);
  }
}

}  // namespace fpr::sim
