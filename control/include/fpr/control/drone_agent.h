// One quadrotor's share of the decentralized interaction controller (paper
// section 4): from what this drone knows alone (its filtered relative pose
// X_PB, its autopilot's attitude, its body velocity) and the information
// vectors zeta_j of its peers (eq. 28), it reconstructs the robot's state in
// the platform's flat frame H (eq. 22-26 and the FKM), runs the observer and
// the impedance law on the whole robot (as every drone does), and applies
// its own f_i: eq. 29 in H, eq. 30 into its autopilot's frame. It then
// publishes its own zeta_i.
//
// Peers whose last zeta is older than `peer_timeout_s` are replaced by the
// desired values (the non-communicating controller of Liu et al. 2021): leg
// angle theta_d, velocity J nu_d, and for the observer the force this
// drone's own law computed for them. Time comes in as stamps; no allocation
// after construction.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "fpr/common/pose.h"
#include "fpr/common/time.h"
#include "fpr/control/impedance_controller.h"
#include "fpr/control/messages.h"
#include "fpr/control/reference.h"
#include "fpr/control/thrust_command.h"
#include "fpr/control/wrench_observer.h"
#include "fpr/estimation/reconstruction.h"
#include "fpr/model/robot_model.h"

namespace fpr::control {

struct CentralizedControllerConfig;  // centralized_controller.h

// What the agent does this step, besides the normal law.
struct AgentMode {
  bool holding = false;         // own relative pose lost: on the filter's prediction
  bool failsafe = false;        // descending: own loss beyond camera_hold_s, or a fresh peer's failsafe flag
  bool landing = false;         // the operator's landing (Land): the failsafe's descent, not flagged in zeta
  bool landed = false;          // the descent's touchdown: minimum thrust
  bool operator_stale = false;  // no operator command within operator_timeout_s: hold, velocities zero
  bool singular = false;        // the FKM (eq. 6) below the robot's singularity margin: nu from the truncated SVD
  bool legs_limited = false;    // a desired leg angle outside the robot file's limits, clamped to them
  int stale_peers = 0;          // peers run on desired values this step
};

// The gains with zero stiffness on the platform's position and yaw, which no
// drone observes (docs/control.md).
ImpedanceGains VelocityLevel(ImpedanceGains gains);

struct DroneAgentConfig {
  ImpedanceGains impedance = VelocityLevel(ImpedanceGains{});  // the authors' values, velocity-level
  ObserverGains observer;
  ThrustLimits limits;
  double thrust_curve_factor = 0.0;  // THR_MDL_FAC: the robot file's (FromController, sim::AgentConfigFor)
  double peer_timeout_s = 0.1;       // five control periods
  // Camera loss: the filter reports its relative pose lost. For this long the
  // agent flies on the filter's prediction (docs/control.md says why not on
  // a held or a desired leg angle); after it, the robot-wide failsafe,
  // latched for the rest of the flight: the agent flags it in zeta and every
  // drone seeing the flag flies the platform level, legs back to nominal
  // (where the marker is in view), down at failsafe_descent_m_s.
  double camera_hold_s = 1.0;
  double failsafe_descent_m_s = 0.3;
  // Touchdown: the observer's upward force on the platform (in H) above
  // land_force_n for land_time_s while descending in the failsafe; then
  // minimum thrust, level.
  double land_force_n = 2.0;
  double land_time_s = 0.3;
  // Operator commands older than this (or none yet): the last reference is
  // held with zero velocity, so that a lost link does not keep the robot moving.
  double operator_timeout_s = 0.5;
  bool use_wrench_estimate = true;
  // Issue 30, experimental (in-process simulation only: zeta's thetadot is
  // not on DDS yet): the leg rates from each drone's motion relative to the
  // platform (estimation::LegRate of the filter's v_PB_P, shared in zeta),
  // and the platform's twist from every drone's velocity in least squares
  // with those rates known (3n equations in 6), instead of eq. 6 (3n in 6 + n).
  bool velocity_from_geometry = false;
  // Its complementary filter's time constant: slower than the filter's noise
  // and lag, faster than the body velocity's drift (correlated over ~2 s).
  double velocity_from_geometry_tau_s = 1.0;

  // The centralized controller's settings as the drones run them: the same
  // observer, limits and thrust curve, its gains made velocity-level.
  static DroneAgentConfig FromController(const CentralizedControllerConfig& c);
};
// FromController(ControllerConfigFor(robot)): what fpr-sim and fpr-drone fly.
DroneAgentConfig AgentConfigFor(const model::RobotDescription& robot);

// What the drone measures at a control step.
struct DroneMeasurement {
  Pose X_PB = Pose::Identity();                      // its filtered relative pose
  Eigen::Vector3d rpy_O = Eigen::Vector3d::Zero();   // its autopilot's roll, pitch, yaw (in O_i)
  Eigen::Vector3d v_WB_B = Eigen::Vector3d::Zero();  // its body velocity
  bool relative_pose_tracking = true;                // false: the filter reports the marker lost (X_PB predicted)
  Eigen::Vector3d v_PB_P =
      Eigen::Vector3d::Zero();  // its filtered velocity relative to P, in P (zero unless estimated)
};

// The operator's reference in W (TeleopReference::Fill) as the drones take
// it, in the platform's flat frame H: position and yaw zero (neither is
// observed on board; their stiffness is zero), roll, pitch and legs kept,
// velocities, accelerations and the desired force turned into H by the
// desired yaw. As in the paper, the terms of H's own rotation are neglected.
void FlatReferenceFromWorld(const ControlReference& world, ControlReference& flat);

class DroneAgent {
 public:
  DroneAgent(const model::RobotModel& model, int drone, const DroneAgentConfig& config);

  // A peer's information vector (the latest kept; older ones ignored).
  void Receive(const InformationVector& zeta);
  // The operator's command (the latest kept), for Step without a reference.
  void ReceiveOperator(const OperatorCommand& command);

  // One control step at t_ns. `reference` is in H: q_d's position and yaw
  // are not used (zero stiffness), its roll, pitch and leg angles are;
  // nu_d's linear part is the platform's velocity in H. Desired leg angles
  // outside the robot file's limits are clamped to them (their rates zeroed
  // there) and the step flagged: the marker leaves the cameras' view beyond
  // them (paper section 5).
  ControlStatus Step(TimeNs t_ns, const DroneMeasurement& m, const ControlReference& reference);
  // The same on the last operator command received (held with zero
  // velocity once older than operator_timeout_s; the nominal configuration
  // before any).
  ControlStatus Step(TimeNs t_ns, const DroneMeasurement& m);

  // The operator's landing: from the next step, the failsafe's descent
  // (level, legs nominal, down at failsafe_descent_m_s) and its touchdown
  // detection, without the failsafe flag in zeta (every drone is told to
  // land, none is in trouble). Latched, as the failsafe is.
  void Land() { landing_ = true; }

  const AutopilotCommand& command() const { return command_; }
  const InformationVector& zeta() const { return zeta_; }
  // The reconstruction of the last step: the robot in H.
  const Eigen::VectorXd& q_H() const { return q_; }
  const Eigen::VectorXd& nu_H() const { return nu_; }
  const Eigen::VectorXd& wrench_estimate() const { return observer_.estimate(); }
  const Eigen::VectorXd& thrust_forces() const { return f_last_; }  // f of eq. 12, in H
  bool peer_fresh(int j) const { return fresh_[static_cast<std::size_t>(j)]; }
  long stale_peer_steps() const { return stale_steps_; }  // peer-steps run on desired values
  const AgentMode& mode() const { return mode_; }
  long holding_steps() const { return holding_steps_; }
  long failsafe_steps() const { return failsafe_steps_; }
  long operator_stale_steps() const { return operator_stale_steps_; }
  long singular_steps() const { return singular_steps_; }        // AgentMode::singular
  long leg_limited_steps() const { return leg_limited_steps_; }  // AgentMode::legs_limited
  long saturation_count() const { return saturations_; }
  int drone() const { return drone_; }

 private:
  // The parts of a step, in order.
  void UpdateModes(TimeNs t_ns, const DroneMeasurement& m);               // camera loss, peers, failsafe
  const ControlReference& LimitedReference(const ControlReference& ref);  // failsafe, leg limits
  void Reconstruct(TimeNs t_ns, const DroneMeasurement& m, const ControlReference& ref);  // q, nu in H (eq. 22-26, 6)
  ControlStatus ObserveAndControl(TimeNs t_ns, const ControlReference& ref);              // eq. 9-12
  void CommandAndShare(TimeNs t_ns, const DroneMeasurement& m);                           // touchdown, eq. 29-30, 28

  const model::RobotModel& model_;
  int drone_, n_;
  DroneAgentConfig config_;
  model::ModelWorkspace ws_;
  WrenchObserver observer_;
  ImpedanceController law_;
  ThrustCurve curve_;
  std::vector<InformationVector> peers_;
  std::vector<bool> has_peer_, fresh_;
  Eigen::VectorXd q_, nu_, theta_, v_H_, leg_rate_correction_, f_applied_, tau_, zero_, f_last_;
  TimeNs last_step_ns_ = 0;
  AutopilotCommand command_;
  InformationVector zeta_;
  double own_thrust_ = 0;
  long stale_steps_ = 0, saturations_ = 0, holding_steps_ = 0, failsafe_steps_ = 0, operator_stale_steps_ = 0;
  long singular_steps_ = 0, leg_limited_steps_ = 0;
  AgentMode mode_;
  Eigen::VectorXd nominal_legs_;
  TimeNs lost_since_ns_ = 0;
  bool lost_ = false, own_failsafe_ = false, failsafe_ = false, landed_ = false, landing_ = false;
  bool descending() const { return failsafe_ || landing_; }
  bool touching_ = false;
  TimeNs touching_since_ns_ = 0;
  // This drone's own reconstruction at the step (eq. 22-26).
  struct Own {
    double theta = 0;
    double thetadot = 0;  // from the relative motion (velocity_from_geometry)
    Pose X_HB = Pose::Identity();
    Eigen::Vector3d v_H = Eigen::Vector3d::Zero();
    Eigen::Quaterniond q_HB = Eigen::Quaterniond::Identity();
  } own_;
  OperatorCommand operator_;
  bool has_operator_ = false;
  ControlReference held_, failsafe_ref_, limited_;
};

}  // namespace fpr::control
