// The keys of metrics.json that more than one tool writes (fpr-replay,
// fpr-sim; docs/estimation.md and docs/simulator.md list them).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "fpr/common/pose.h"

namespace fpr::io {

// A per-axis RMSE of a relative pose (the paper's Table 2: x, y, z in m;
// roll, pitch, yaw in rad, written in degrees) and its sample count:
// x/y/z_rmse_m, roll/pitch/yaw_rmse_deg, samples.
inline nlohmann::json PoseRmseJson(const Eigen::Matrix<double, 6, 1>& rmse, int samples) {
  return {{"x_rmse_m", rmse(0)},
          {"y_rmse_m", rmse(1)},
          {"z_rmse_m", rmse(2)},
          {"roll_rmse_deg", rmse(3) / kDeg},
          {"pitch_rmse_deg", rmse(4) / kDeg},
          {"yaw_rmse_deg", rmse(5) / kDeg},
          {"samples", samples}};
}

}  // namespace fpr::io
