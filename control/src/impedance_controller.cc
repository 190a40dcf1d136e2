#include "fpr/control/impedance_controller.h"

#include "fpr/common/pose.h"

namespace fpr::control {

void PoseError(const Eigen::Ref<const Eigen::VectorXd>& q_d, const Eigen::Ref<const Eigen::VectorXd>& q,
               Eigen::Ref<Eigen::VectorXd> eps_q) {
  const int n = static_cast<int>(q.size()) - 7;
  eps_q.head<3>() = q_d.head<3>() - q.head<3>();
  const Eigen::Quaterniond R = model::PlatformQuaternion(q), R_d = model::PlatformQuaternion(q_d);
  eps_q.segment<3>(3) = QuaternionLog(R.conjugate() * R_d);
  eps_q.tail(n) = q_d.tail(n) - q.tail(n);
}

ImpedanceController::ImpedanceController(const model::RobotModel& model, const ImpedanceGains& g)
    : n_(model.num_legs()),
      m_(model.nv()),
      b_(model.nv()),
      k_(model.nv()),
      eps_q_(Eigen::VectorXd::Zero(model.nv())),
      nu_d_(model.nv()),
      nudot_d_(model.nv()),
      u_(Eigen::VectorXd::Zero(model.nv())),
      w_(Eigen::VectorXd::Zero(model.nv())),
      f_(Eigen::VectorXd::Zero(3 * model.num_legs())),
      y_(model.nv()),
      JtJ_(model.nv(), model.nv()),
      llt_(model.nv()) {
  m_ << g.position_mass, g.orientation_mass, Eigen::VectorXd::Constant(n_, g.leg_mass);
  b_ << g.position_damping, g.orientation_damping, Eigen::VectorXd::Constant(n_, g.leg_damping);
  k_ << g.position_stiffness, g.orientation_stiffness, Eigen::VectorXd::Constant(n_, g.leg_stiffness);
}

ControlStatus ImpedanceController::Compute(const Eigen::Ref<const Eigen::VectorXd>& q,
                                           const Eigen::Ref<const Eigen::VectorXd>& nu, const model::ModelWorkspace& ws,
                                           const Eigen::Ref<const Eigen::VectorXd>& q_d,
                                           const Eigen::Ref<const Eigen::VectorXd>& nu_d,
                                           const Eigen::Ref<const Eigen::VectorXd>& nudot_d,
                                           const Eigen::Ref<const Eigen::VectorXd>& tau_e_hat,
                                           const Eigen::Ref<const Eigen::VectorXd>& tau_e_d) {
  PoseError(q_d, q, eps_q_);
  // The desired angular velocity and acceleration from P_d into P.
  const Eigen::Matrix3d R_PPd =
      (model::PlatformQuaternion(q).conjugate() * model::PlatformQuaternion(q_d)).toRotationMatrix();
  nu_d_ = nu_d;
  nudot_d_ = nudot_d;
  nu_d_.segment<3>(3) = R_PPd * nu_d.segment<3>(3);
  nudot_d_.segment<3>(3) = R_PPd * nudot_d.segment<3>(3);
  // Eq. 11, with eps_tau = -tau_e_hat - tau_e_d.
  u_ = nudot_d_ + (b_.cwiseProduct(nu_d_ - nu) + k_.cwiseProduct(eps_q_) + tau_e_hat + tau_e_d).cwiseQuotient(m_);
  // Eq. 12: w = M u + C nu + g - tau_e_hat, f = [J^T]^+ w. J (3n x (6+n)) has
  // full column rank away from singularities, so the minimum-norm solution of
  // J^T f = w is f = J (J^T J)^-1 w (for n = 3, J is square and this is J^-T w).
  w_.noalias() = ws.M * u_;
  w_.noalias() += ws.C * nu;
  w_ += ws.g - tau_e_hat;
  JtJ_.noalias() = ws.J.transpose() * ws.J;
  llt_.compute(JtJ_);
  if (llt_.info() != Eigen::Success) return ControlStatus::kSingular;
  y_ = w_;
  llt_.solveInPlace(y_);
  f_.noalias() = ws.J * y_;
  return ControlStatus::kOk;
}

}  // namespace fpr::control
