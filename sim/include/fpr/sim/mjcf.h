// MJCF (MuJoCo's XML) generated from a RobotDescription, so that MuJoCo simulates
// exactly the robot our model describes, with its own independent algorithms
// (its composite rigid body and recursive Newton-Euler implementations).
#pragma once

#include <string>

#include "fpr/model/robot_description.h"

namespace fpr::sim {

struct MjcfOptions {
  double timestep = 0.001;  // s
  bool gravity = true;      // 9.81 m/s^2 along -z of W
};

// The robot as a kinematic tree: a free platform body (origin at P, its centre
// of mass), one body per leg hinged at A_i about the revolute axis, and the
// quadrotor of each leg as a point mass fixed at the leg tip B_i. Generalized
// coordinates match fpr::model: qpos = [p_WP, q_WP (w x y z), theta_1..n] and
// qvel = [v_WP_W, w_WP_P, thetadot_1..n] (MuJoCo's free joint takes linear
// velocity in the world frame and angular velocity in the body frame).
std::string BuildPointMassMjcf(const model::RobotDescription& robot, const MjcfOptions& options = {});

}  // namespace fpr::sim
