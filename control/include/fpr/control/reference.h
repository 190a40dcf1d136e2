// The reference the impedance law tracks (eq. 10-12): the desired
// configuration, velocity, acceleration and interaction wrench, in the frame
// of the law (W for the centralized controller, the platform's flat frame H
// for the drones). TeleopReference fills it from the operator's input.
#pragma once

#include <Eigen/Core>

namespace fpr::control {

struct ControlReference {
  Eigen::VectorXd q_d, nu_d, nudot_d;  // 7 + n, 6 + n, 6 + n
  Eigen::VectorXd tau_e_d;             // 6 + n, the wrench to apply to the environment
};

}  // namespace fpr::control
