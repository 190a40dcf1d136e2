// What the drones and the operator exchange (paper section 4): each drone's
// information vector zeta_i (eq. 28) and the operator's stamped reference.
// Plain structs: the transports (control/transport.h) carry them and know
// nothing of the method.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "fpr/common/time.h"
#include "fpr/control/reference.h"

namespace fpr::control {

// Eq. 28: what drone i shares at the control rate.
struct InformationVector {
  int drone = -1;
  TimeNs t_ns = 0;
  double theta = 0;                                          // its leg angle, rad
  Eigen::Vector3d v_WB_H = Eigen::Vector3d::Zero();          // its velocity in H, m/s
  Eigen::Quaterniond q_HB = Eigen::Quaterniond::Identity();  // its attitude in H
  double thrust_n = 0;                                       // the thrust it last commanded, N
  // Not in eq. 28 (issue 30, DroneAgentConfig::velocity_from_geometry): its
  // leg's rate from its motion relative to the platform, rad/s. In-process
  // transports only for now.
  double thetadot = 0;
  // Not in eq. 28: this drone has lost its relative pose for longer than
  // DroneAgentConfig::camera_hold_s and asks the robot to descend.
  bool failsafe = false;
};

// The operator's reference as the drones take it (FlatReferenceFromWorld), stamped.
struct OperatorCommand {
  TimeNs t_ns = 0;
  ControlReference reference;
};

// What the operator tells the drones besides the reference.
enum class OperatorAction : std::uint8_t {
  kArm = 1,          // arm and fly (all n drones ready)
  kLand = 2,         // descend, touch down, disarm
  kKill = 3,         // motors off now, wherever the robot is
  kHold = 4,         // keep the configuration (the reference's velocities dropped)
  kAllowRejoin = 5,  // let a restarted drone arm beside a robot in flight
};
const char* ToString(OperatorAction a);

struct OperatorActionMessage {
  TimeNs t_ns = 0;
  std::uint32_t seq = 0;
  int drone = -1;  // -1: every drone
  OperatorAction action = OperatorAction::kHold;
};

}  // namespace fpr::control
