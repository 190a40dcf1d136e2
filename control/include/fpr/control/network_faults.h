// Network faults, one description for both transports: the simulator's
// in-process bus (sim::MessageBus) and the flight program's real sockets
// (FaultyTransport around comms::DdsTransport, fpr-drone --faults). The
// kernel here has no netem, so faults on real sockets are injected where
// the messages are received: a drone sees what a lossy, late network would
// hand it. Time comes in as arguments; the windows are in seconds from the
// run's time zero (t0_ns on the caller's clock).
#pragma once

#include <cstdint>
#include <deque>
#include <random>
#include <utility>
#include <vector>

#include "fpr/common/config.h"
#include "fpr/control/transport.h"

namespace fpr::control {

struct NetworkFaults {
  double latency_s = 0.0;
  double jitter_s = 0.0;  // uniform in [0, jitter_s] on top of the latency
  double loss = 0.0;      // probability that one delivery is lost
  struct Blackout {
    double from_s = 0, to_s = 0;
    int drone = -1;  // whose messages are dropped; -1: everyone's, the operator's too
  };
  std::vector<Blackout> blackouts;
  bool any() const { return latency_s > 0 || jitter_s > 0 || loss > 0 || !blackouts.empty(); }
};

// A window of a scenario or faults file: `from_s` and `to_s` of node `e`,
// to after from, from within the duration (ConfigError naming the key).
std::pair<double, double> Interval(const ConfigNode& e, double duration_s);

// The `network:` map of a faults file (fpr-faults/1, docs/formats.md):
// latency_s, jitter_s, loss, blackouts [{from_s, to_s}] (nothing gets
// through), silent [{drone, from_s, to_s}] (one drone publishes nothing).
// Throws ConfigError naming the file and key.
NetworkFaults ParseNetworkFaults(const ConfigNode& network, int drones, double duration_s);

struct FaultCounters {
  long passed = 0;
  long lost = 0;     // to `loss`
  long blacked = 0;  // in a blackout or from a silent drone
  long delayed_max_ns = 0;
};

// A transport whose deliveries go through the faults: each message taken
// from `inner` at t is dropped (loss, a blackout of everyone or of its
// sender) or handed over at t + latency + U(0, jitter), in that order.
// Publishing goes straight through. Seeded: the same inputs, the same faults.
class FaultyTransport final : public Transport {
 public:
  FaultyTransport(Transport& inner, const NetworkFaults& faults, TimeNs t0_ns, std::uint64_t seed);
  void Publish(TimeNs t_ns, const InformationVector& zeta) override { inner_.Publish(t_ns, zeta); }
  void PublishOperator(TimeNs t_ns, const OperatorCommand& c) override { inner_.PublishOperator(t_ns, c); }
  void DeliverUntil(TimeNs t_ns, const std::function<void(int to, const InformationVector&)>& zeta,
                    const std::function<void(int to, const OperatorCommand&)>& command) override;
  const FaultCounters& counters() const { return counters_; }

 private:
  // Whether a message from `sender` (-1: the operator) taken at t gets
  // through, and when it is due.
  bool Admit(TimeNs t_ns, int sender, TimeNs& due_ns);
  Transport& inner_;
  NetworkFaults faults_;
  TimeNs t0_ns_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  struct Zeta {
    TimeNs due_ns;
    int to;
    InformationVector z;
  };
  struct Command {
    TimeNs due_ns;
    int to;
    OperatorCommand c;
  };
  std::deque<Zeta> zeta_;
  std::deque<Command> commands_;
  FaultCounters counters_;
};

}  // namespace fpr::control
