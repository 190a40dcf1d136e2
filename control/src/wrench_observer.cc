#include "fpr/control/wrench_observer.h"

namespace fpr::control {

WrenchObserver::WrenchObserver(const model::RobotModel& model, const ObserverGains& gains)
    : k_(model.nv()),
      p0_(Eigen::VectorXd::Zero(model.nv())),
      integral_(Eigen::VectorXd::Zero(model.nv())),
      rate_(Eigen::VectorXd::Zero(model.nv())),
      momentum_(Eigen::VectorXd::Zero(model.nv())),
      estimate_(Eigen::VectorXd::Zero(model.nv())) {
  k_.head<3>().setConstant(gains.position);
  k_.segment<3>(3).setConstant(gains.orientation);
  k_.tail(model.num_legs()).setConstant(gains.leg);
}

void WrenchObserver::Reset() {
  started_ = false;
  estimate_.setZero();
  integral_.setZero();
}

const Eigen::VectorXd& WrenchObserver::Update(TimeNs t_ns, const Eigen::Ref<const Eigen::VectorXd>& nu,
                                              const model::ModelWorkspace& ws,
                                              const Eigen::Ref<const Eigen::VectorXd>& tau) {
  if (started_ && t_ns <= last_t_) {
    ++rejected_;
    return estimate_;
  }
  momentum_.noalias() = ws.M * nu;
  if (!started_) {
    // t0: P(t0) is this momentum (the paper initializes it to zero with the
    // robot at rest, the same thing then).
    p0_ = momentum_;
    integral_.setZero();
    estimate_.setZero();
  } else {
    // The integrand over the last interval, held from its start: the model's
    // C^T nu - g there, the actuation applied during it, and the previous
    // estimate (eq. 9).
    const double dt = SecondsFromNs(t_ns - last_t_);
    integral_ += (rate_ + tau + estimate_) * dt;
    estimate_ = k_.cwiseProduct(momentum_ - p0_ - integral_);
  }
  rate_.noalias() = ws.C.transpose() * nu;
  rate_ -= ws.g;
  last_t_ = t_ns;
  started_ = true;
  return estimate_;
}

}  // namespace fpr::control
