// The simulator's stand-in for the network between the drones and the
// operator (control::Transport): each published information vector (eq. 28)
// reaches every other drone, and each operator command every drone, after a
// latency with jitter, or is lost; blackouts drop everything in a time window
// (one drone's messages, or everyone's and the operator's). Seeded, so the
// same seed gives the same deliveries. Time comes in as stamps.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <random>
#include <vector>

#include "fpr/common/time.h"
#include "fpr/control/network_faults.h"
#include "fpr/control/transport.h"

namespace fpr::sim {

// The network's faults (control's: the flight program applies the same
// description to its real sockets).
using BusConfig = control::NetworkFaults;

class MessageBus : public control::Transport {
 public:
  MessageBus(const BusConfig& config, int drones, std::uint64_t seed);
  // Its ends point back at it.
  MessageBus(const MessageBus&) = delete;
  MessageBus& operator=(const MessageBus&) = delete;

  // Drone `drone`'s end of the bus, as its onboard program sees the network:
  // it publishes through the bus and is handed only what is addressed to it.
  control::Transport& endpoint(int drone) { return endpoints_.at(static_cast<std::size_t>(drone)); }

  // Drone zeta.drone publishes at t_ns: one delivery per other drone.
  void Publish(TimeNs t_ns, const control::InformationVector& zeta) override;
  // The operator publishes at t_ns: one delivery per drone.
  void PublishOperator(TimeNs t_ns, const control::OperatorCommand& command) override;
  // Hands every delivery due by t_ns over, in time order.
  void DeliverUntil(TimeNs t_ns, const std::function<void(int to, const control::InformationVector&)>& zeta,
                    const std::function<void(int to, const control::OperatorCommand&)>& command) override;
  // Only the information vectors (operator commands due are dropped).
  void DeliverUntil(TimeNs t_ns, const std::function<void(int to, const control::InformationVector&)>& zeta);
  // Only what is addressed to drone `to`, in time order; the rest waits.
  void DeliverUntil(TimeNs t_ns, int to, const std::function<void(int to, const control::InformationVector&)>& zeta,
                    const std::function<void(int to, const control::OperatorCommand&)>& command);

  // An everyone blackout at t (s): nothing gets through. The centralized
  // baseline's link to the drones is cut by the same windows.
  bool CutOff(double t) const { return Blacked(t, -2); }

  long published() const { return published_; }
  long delivered() const { return delivered_; }
  long lost() const { return lost_; }

 private:
  struct Pending {
    TimeNs due;
    int to;
    bool is_operator;
    control::InformationVector zeta;
    control::OperatorCommand command;
  };
  class Endpoint : public control::Transport {
   public:
    Endpoint(MessageBus& bus, int drone) : bus_(&bus), drone_(drone) {}
    void Publish(TimeNs t_ns, const control::InformationVector& zeta) override { bus_->Publish(t_ns, zeta); }
    void PublishOperator(TimeNs t_ns, const control::OperatorCommand& command) override {
      bus_->PublishOperator(t_ns, command);
    }
    void DeliverUntil(TimeNs t_ns, const std::function<void(int to, const control::InformationVector&)>& zeta,
                      const std::function<void(int to, const control::OperatorCommand&)>& command) override {
      bus_->DeliverUntil(t_ns, drone_, zeta, command);
    }

   private:
    MessageBus* bus_;
    int drone_;
  };
  bool Blacked(double t, int drone) const;
  void Hand(const Pending& p, const std::function<void(int to, const control::InformationVector&)>& zeta,
            const std::function<void(int to, const control::OperatorCommand&)>& command);
  // Queues one delivery, or counts it lost.
  void Queue(TimeNs t_ns, Pending p);
  BusConfig config_;
  int drones_;
  std::mt19937_64 rng_;
  std::deque<Pending> pending_;  // sorted by due
  std::vector<Endpoint> endpoints_;
  long published_ = 0, delivered_ = 0, lost_ = 0;
};

}  // namespace fpr::sim
