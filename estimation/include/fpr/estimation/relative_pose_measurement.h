// The relative-pose measurement of one quadrotor: the marker pose X_CM from
// its camera turned into X_PB, the pose of its body B in the platform frame P,
// by the calibrated fixed transforms (paper eq. 14-15, read as
// X_PB = X_PM X_MC X_CB), with the covariance carried through.
#pragma once

#include <Eigen/Core>

#include "fpr/common/pose.h"

namespace fpr::estimation {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Error convention of every X_PB covariance in this module: [dp (3), dtheta
// (3)] with p_PB = p_hat + dp (in P) and R_PB = R_hat exp([dtheta]x) (dtheta
// in B, a right perturbation).
struct RelativePose {
  Pose X_PB = Pose::Identity();
  Matrix6d covariance = Matrix6d::Identity();
};

// `covariance_CM` in EstimateMarkerPose's convention: [w (in M), v (in C)] with
// R_CM = R_hat exp([w]x), p_CM = p_hat + v. First-order propagation; tested
// against sampling.
RelativePose RelativePoseFromMarker(const Pose& X_CM, const Matrix6d& covariance_CM, const Pose& X_BC,
                                    const Pose& X_PM);

}  // namespace fpr::estimation
