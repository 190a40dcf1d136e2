// What the drones and the operator exchange, behind one interface: each
// drone's information vector zeta_i (eq. 28) to its peers, and the operator's
// command (the reference in the platform's flat frame H) to every drone. The
// simulator's in-process bus (sim::MessageBus: latency, jitter, loss,
// blackouts, seeded) implements it; the network transport of the flight
// program plugs into the same calls. Time comes in as stamps.
#pragma once

#include <functional>

#include "fpr/common/time.h"
#include "fpr/control/messages.h"

namespace fpr::control {

class Transport {
 public:
  virtual ~Transport() = default;
  // Drone zeta.drone publishes to its peers.
  virtual void Publish(TimeNs t_ns, const InformationVector& zeta) = 0;
  // The operator publishes to every drone.
  virtual void PublishOperator(TimeNs t_ns, const OperatorCommand& command) = 0;
  // Hands over everything due by t_ns, in time order: zeta to drone `to`,
  // operator commands to drone `to`.
  virtual void DeliverUntil(TimeNs t_ns, const std::function<void(int to, const InformationVector&)>& zeta,
                            const std::function<void(int to, const OperatorCommand&)>& command) = 0;
};

}  // namespace fpr::control
