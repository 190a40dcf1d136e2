#include "fpr/sim/message_bus.h"

#include <algorithm>

namespace fpr::sim {

MessageBus::MessageBus(const BusConfig& config, int drones, std::uint64_t seed)
    : config_(config), drones_(drones), rng_(seed * 6364136223846793005ull + 1442695040888963407ull) {
  for (int i = 0; i < drones; ++i) endpoints_.emplace_back(*this, i);
}

bool MessageBus::Blacked(double t, int drone) const {
  for (const BusConfig::Blackout& b : config_.blackouts) {
    if (t >= b.from_s && t < b.to_s && (b.drone < 0 || b.drone == drone)) return true;
  }
  return false;
}

void MessageBus::Queue(TimeNs t_ns, Pending p) {
  std::uniform_real_distribution<double> u(0, 1);
  if (u(rng_) < config_.loss) {
    ++lost_;
    return;
  }
  p.due = t_ns + NsFromSeconds(config_.latency_s + config_.jitter_s * u(rng_));
  pending_.insert(std::upper_bound(pending_.begin(), pending_.end(), p,
                                   [](const Pending& a, const Pending& b) { return a.due < b.due; }),
                  std::move(p));
}

void MessageBus::Publish(TimeNs t_ns, const control::InformationVector& zeta) {
  ++published_;
  if (Blacked(SecondsFromNs(t_ns), zeta.drone)) {
    lost_ += drones_ - 1;
    return;
  }
  for (int to = 0; to < drones_; ++to) {
    if (to != zeta.drone) Queue(t_ns, Pending{0, to, false, zeta, {}});
  }
}

void MessageBus::PublishOperator(TimeNs t_ns, const control::OperatorCommand& command) {
  ++published_;
  if (Blacked(SecondsFromNs(t_ns), -2)) {  // only an everyone blackout cuts the operator
    lost_ += drones_;
    return;
  }
  for (int to = 0; to < drones_; ++to) Queue(t_ns, Pending{0, to, true, {}, command});
}

void MessageBus::DeliverUntil(TimeNs t_ns, const std::function<void(int to, const control::InformationVector&)>& zeta,
                              const std::function<void(int to, const control::OperatorCommand&)>& command) {
  while (!pending_.empty() && pending_.front().due <= t_ns) {
    const Pending p = std::move(pending_.front());
    pending_.pop_front();
    Hand(p, zeta, command);
  }
}

void MessageBus::DeliverUntil(TimeNs t_ns, int to,
                              const std::function<void(int to, const control::InformationVector&)>& zeta,
                              const std::function<void(int to, const control::OperatorCommand&)>& command) {
  for (auto it = pending_.begin(); it != pending_.end() && it->due <= t_ns;) {
    if (it->to != to) {
      ++it;
      continue;
    }
    const Pending p = std::move(*it);
    it = pending_.erase(it);
    Hand(p, zeta, command);
  }
}

void MessageBus::Hand(const Pending& p, const std::function<void(int to, const control::InformationVector&)>& zeta,
                      const std::function<void(int to, const control::OperatorCommand&)>& command) {
  ++delivered_;
  if (!p.is_operator) {
    if (zeta) zeta(p.to, p.zeta);
  } else if (command) {
    command(p.to, p.command);
  }
}

void MessageBus::DeliverUntil(TimeNs t_ns, const std::function<void(int to, const control::InformationVector&)>& zeta) {
  DeliverUntil(t_ns, zeta, nullptr);
}

}  // namespace fpr::sim
