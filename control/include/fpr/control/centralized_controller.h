// The interaction controller on one computer with the whole robot's state
// (ground truth, as with the motion-capture system of the authors' earlier
// work): observer (eq. 9), impedance law (10-12) and, per quadrotor, eq. 29-30
// and the thrust curve, giving every autopilot its command. The decentralized
// controller (drone_agent.h) runs the same pieces per drone.
//
// The frame F of the law is W here (gravity-aligned). No allocation after
// construction.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fpr/common/time.h"
#include "fpr/control/impedance_controller.h"
#include "fpr/control/reference.h"
#include "fpr/control/thrust_command.h"
#include "fpr/control/wrench_observer.h"
#include "fpr/model/robot_model.h"

namespace fpr::control {

struct CentralizedControllerConfig {
  ImpedanceGains impedance;
  ObserverGains observer;
  ThrustLimits limits;               // min/max thrust from the robot file unless set
  double thrust_curve_factor = 0.0;  // the autopilots' THR_MDL_FAC: the robot file's (sim::ControllerConfigFor)
  bool use_wrench_estimate = true;   // feed tau_e_hat back (eq. 11-12)
};

// The configuration with the robot file's thrust limits and thrust model.
CentralizedControllerConfig ControllerConfigFor(const model::RobotDescription& robot);

// What the controller knows of quadrotor i at a step.
struct QuadrotorMeasurement {
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();  // attitude in W (F)
  double yaw_O = 0;                                          // its yaw in the autopilot's frame O_i
};

class CentralizedController {
 public:
  CentralizedController(const model::RobotModel& model, const CentralizedControllerConfig& config);

  // One control step at t_ns with the robot's state and the quadrotors'
  // attitudes. commands()[i] goes to autopilot i.
  ControlStatus Step(TimeNs t_ns, const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& nu, const std::vector<QuadrotorMeasurement>& quads,
                     const ControlReference& reference);

  const std::vector<AutopilotCommand>& commands() const { return commands_; }
  const std::vector<AttitudeThrust>& attitude_thrusts() const { return attitude_thrust_; }  // in W
  const Eigen::VectorXd& thrust_forces() const { return law_.thrust_forces(); }             // f of eq. 12
  const Eigen::VectorXd& wrench_estimate() const { return observer_.estimate(); }
  const Eigen::VectorXd& pose_error() const { return law_.pose_error(); }
  long saturation_count() const { return saturations_; }
  const model::ModelWorkspace& workspace() const { return ws_; }

 private:
  const model::RobotModel& model_;
  CentralizedControllerConfig config_;
  model::ModelWorkspace ws_;
  WrenchObserver observer_;
  ImpedanceController law_;
  ThrustCurve curve_;
  Eigen::VectorXd tau_applied_, f_applied_, zero_;
  std::vector<AutopilotCommand> commands_;
  std::vector<AttitudeThrust> attitude_thrust_;
  long saturations_ = 0;
};

}  // namespace fpr::control
