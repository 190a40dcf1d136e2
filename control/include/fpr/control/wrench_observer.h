// Momentum-based external wrench observer (paper section 2.2, eq. 9; Liu et
// al. 2022): with the generalized momentum P = M(q) nu,
//   tau_e_hat(t) = K_O [P(t) - P(t0) - int_t0^t (C^T nu - g + tau + tau_e_hat) dt],
// which, since dP/dt = C^T nu - g + tau + tau_e for M nudot + C nu + g =
// tau + tau_e (eq. 7), is a first-order filter of the true tau_e with time
// constants 1 / K_O.
//
// Discrete at the control rate: the integral by the rectangle rule with the
// previous estimate (as eq. 9 writes it). Time comes in as stamps; no
// allocation after construction.
#pragma once

#include <Eigen/Core>

#include "fpr/common/time.h"
#include "fpr/model/robot_model.h"

namespace fpr::control {

struct ObserverGains {
  // Diagonal of K_O (1/s) by group: platform force, platform moment, legs.
  // The authors' values (docs/control.md).
  double position = 2.0;
  double orientation = 1.0;
  double leg = 1.0;
};

class WrenchObserver {
 public:
  WrenchObserver(const model::RobotModel& model, const ObserverGains& gains);

  // One step at t_ns with the velocity nu, the dynamics ws.M, ws.C, ws.g at
  // this state (RobotModel::ComputeDynamics) and the actuation wrench tau
  // (eq. 8) applied since the previous step (ignored on the first). The first
  // call, or the first after Reset, starts the integral: the estimate is zero
  // there. A stamp not after the previous one (repeated, or out of order) is
  // rejected and counted: the estimate is kept (restarting would drop a
  // load's compensation to zero for a second or more).
  // Returns tau_e_hat (6 + n), the wrench the environment applies.
  const Eigen::VectorXd& Update(TimeNs t_ns, const Eigen::Ref<const Eigen::VectorXd>& nu,
                                const model::ModelWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& tau);
  void Reset();

  const Eigen::VectorXd& estimate() const { return estimate_; }
  const Eigen::VectorXd& gains() const { return k_; }
  long rejected_samples() const { return rejected_; }  // stamps not after the previous one

 private:
  Eigen::VectorXd k_;         // diagonal of K_O
  Eigen::VectorXd p0_;        // P(t0)
  Eigen::VectorXd integral_;  // of C^T nu - g + tau + tau_e_hat
  Eigen::VectorXd rate_;      // C^T nu - g at the previous step
  Eigen::VectorXd momentum_;
  Eigen::VectorXd estimate_;
  TimeNs last_t_ = 0;
  bool started_ = false;
  long rejected_ = 0;
};

}  // namespace fpr::control
