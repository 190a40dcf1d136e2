// Per-axis errors of an X_PB estimate and their RMSE, as the paper's Table 2
// reports them (x, y, z; roll, pitch, yaw as in eq. 24), for the tools that
// score estimates against a truth (fpr-replay, fpr-sim).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "fpr/common/pose.h"

namespace fpr::apps {

// Position (m) and roll/pitch/yaw (rad) differences, estimate - truth.
inline Eigen::Matrix<double, 6, 1> AxisErrors(const Pose& estimate, const Pose& truth) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = estimate.translation() - truth.translation();
  const Eigen::Vector3d a = RollPitchYawFromRotation(estimate.linear()), b = RollPitchYawFromRotation(truth.linear());
  for (int k = 0; k < 3; ++k) e(3 + k) = std::remainder(a(k) - b(k), 2 * std::numbers::pi);
  return e;
}

struct PoseRmse {
  Eigen::Matrix<double, 6, 1> sq = Eigen::Matrix<double, 6, 1>::Zero();
  int n = 0;
  void Add(const Eigen::Matrix<double, 6, 1>& e) {
    sq += e.cwiseAbs2();
    ++n;
  }
  Eigen::Matrix<double, 6, 1> Value() const { return (sq / std::max(1, n)).cwiseSqrt(); }
  // metrics.json's keys: x/y/z_rmse_m, roll/pitch/yaw_rmse_deg, samples.
  nlohmann::json Json() const {
    const Eigen::Matrix<double, 6, 1> v = Value();
    const double deg = 180.0 / std::numbers::pi;
    return {{"x_rmse_m", v(0)},
            {"y_rmse_m", v(1)},
            {"z_rmse_m", v(2)},
            {"roll_rmse_deg", v(3) * deg},
            {"pitch_rmse_deg", v(4) * deg},
            {"yaw_rmse_deg", v(5) * deg},
            {"samples", n}};
  }
};

}  // namespace fpr::apps
