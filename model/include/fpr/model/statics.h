// Static equilibrium of the robot: the thrusts that hold a configuration still.
// Allocates; meant for tools and set-up (fpr-model, controller initialization),
// not for the control loop.
#pragma once

#include <Eigen/Core>

#include "fpr/model/robot_model.h"

namespace fpr::model {

struct StaticThrusts {
  Eigen::VectorXd f;          // 3n stacked thrust forces in W, N
  Eigen::VectorXd magnitude;  // n, |f_i|, N
  Eigen::VectorXd tilt;       // n, angle of f_i from the vertical, rad
  double residual = 0.0;      // |J^T f - g|, N (0 up to rounding when feasible)
};

// Solves eq. (7)-(8) with nu = 0, nudot = 0 and no external wrench: J^T f = g(q).
// For n = 3, J is square and the solution unique; for n > 3 it is the
// minimum-norm solution (the thrusts then have n - 3 free internal-force directions).
StaticThrusts ComputeStaticThrusts(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q);

}  // namespace fpr::model
