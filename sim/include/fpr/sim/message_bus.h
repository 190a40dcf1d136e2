// The simulator's stand-in for the network between the drones: each published
// information vector (eq. 28) reaches every other drone after a latency with
// jitter, or is lost; blackouts drop everything in a time window. Seeded, so
// the same seed gives the same deliveries. Time comes in as stamps.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <random>
#include <vector>

#include "fpr/common/time.h"
#include "fpr/control/drone_agent.h"

namespace fpr::sim {

struct BusConfig {
  double latency_s = 0.0;
  double jitter_s = 0.0;  // uniform in [0, jitter_s] on top of the latency
  double loss = 0.0;      // probability that one delivery is lost
  struct Blackout {
    double from_s = 0, to_s = 0;
    int drone = -1;  // whose messages are dropped; -1: everyone's
  };
  std::vector<Blackout> blackouts;
};

class MessageBus {
 public:
  MessageBus(const BusConfig& config, int drones, std::uint64_t seed);

  // Drone zeta.drone publishes at t_ns: one delivery per other drone.
  void Publish(TimeNs t_ns, const control::InformationVector& zeta);
  // Hands every delivery due by t_ns to `deliver(to, zeta)`, in time order.
  void DeliverUntil(TimeNs t_ns, const std::function<void(int to, const control::InformationVector&)>& deliver);

  long published() const { return published_; }
  long delivered() const { return delivered_; }
  long lost() const { return lost_; }

 private:
  struct Pending {
    TimeNs due;
    int to;
    control::InformationVector zeta;
  };
  BusConfig config_;
  int drones_;
  std::mt19937_64 rng_;
  std::deque<Pending> pending_;  // sorted by due
  long published_ = 0, delivered_ = 0, lost_ = 0;
};

}  // namespace fpr::sim
