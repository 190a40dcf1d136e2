#include "fpr/control/centralized_controller.h"

#include <cmath>

#include "fpr/common/pose.h"

namespace fpr::control {

CentralizedControllerConfig ControllerConfigFor(const model::RobotDescription& robot) {
  CentralizedControllerConfig c;
  c.limits.min_thrust_n = robot.thrust_min;
  c.limits.max_thrust_n = robot.thrust_max;
  c.thrust_curve_factor = robot.thrust_model_factor;
  return c;
}

CentralizedController::CentralizedController(const model::RobotModel& model, const CentralizedControllerConfig& config)
    : model_(model),
      config_(config),
      ws_(model),
      observer_(model, config.observer),
      law_(model, config.impedance),
      curve_{config.limits.max_thrust_n, config.thrust_curve_factor},
      tau_applied_(Eigen::VectorXd::Zero(model.nv())),
      f_applied_(Eigen::VectorXd::Zero(3 * model.num_legs())),
      zero_(Eigen::VectorXd::Zero(model.nv())),
      commands_(static_cast<std::size_t>(model.num_legs())),
      attitude_thrust_(static_cast<std::size_t>(model.num_legs())) {}

ControlStatus CentralizedController::Step(TimeNs t_ns, const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const Eigen::Ref<const Eigen::VectorXd>& nu,
                                          const std::vector<QuadrotorMeasurement>& quads, const ControlReference& ref) {
  const int n = model_.num_legs();
  model_.ComputeKinematics(q, ws_);
  model_.ComputeDynamics(q, nu, ws_);
  // The actuation since the last step: the commanded thrust magnitudes along
  // the quadrotors' actual thrust axes (what the paper shares, section 4.2).
  for (int i = 0; i < n; ++i) {
    f_applied_.segment<3>(3 * i) = attitude_thrust_[static_cast<std::size_t>(i)].thrust_n *
                                   (quads[static_cast<std::size_t>(i)].q_WB * Eigen::Vector3d::UnitZ());
  }
  model::RobotModel::ActuationWrench(ws_.J, f_applied_, tau_applied_);
  const Eigen::VectorXd& tau_e_hat = observer_.Update(t_ns, nu, ws_, tau_applied_);
  const ControlStatus status = law_.Compute(q, nu, ws_, ref.q_d, ref.nu_d, ref.nudot_d,
                                            config_.use_wrench_estimate ? tau_e_hat : zero_, ref.tau_e_d);
  if (status != ControlStatus::kOk) return status;
  const Eigen::Vector3d p_WP = q.head<3>();
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const double yaw_d = FacingYaw(ws_.p_WB.segment<3>(3 * i), p_WP);
    AttitudeThrust& a = attitude_thrust_[k];
    a = AttitudeThrustFromForce(law_.thrust_forces().segment<3>(3 * i), yaw_d, config_.limits);  // eq. 29
    if (a.saturated()) ++saturations_;
    const double yaw_W = RollPitchYawFromRotation(quads[k].q_WB.toRotationMatrix()).z();
    commands_[k] = OnboardCommand(a, quads[k].yaw_O, yaw_W, curve_);  // eq. 30
  }
  return status;
}

}  // namespace fpr::control
