// Judging an estimator against a known truth: the normalized estimation
// error squared (NEES), chi-square bounds for averages of it (and of the
// filter's NIS), and the time shift at which an estimate best matches the
// truth (its lag). For tests, fpr-replay and the simulator's metrics; nothing
// here runs in flight.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <functional>
#include <vector>

#include "fpr/common/pose.h"
#include "fpr/common/time.h"
#include "fpr/estimation/relative_pose_measurement.h"

namespace fpr::estimation {

// e^T P^-1 e for an error e with the covariance P (by LDLT; infinity when P
// is not positive definite).
double NormalizedErrorSquared(const Eigen::Matrix<double, 6, 1>& e, const Matrix6d& P);

// Two-sided bounds at `confidence` for the mean of `samples` independent
// chi-square variables with `dof` degrees of freedom each (the mean of N
// NEES or NIS values of a consistent filter lies in them with that
// probability). Wilson-Hilferty's approximation of the chi-square quantile:
// against the tables, the 2.5 % quantile 2.5 % high at dof * samples = 6,
// both within 0.1 % from dof * samples = 60 (tests/estimation).
struct ChiSquareBounds {
  double lower = 0, upper = 0;
};
ChiSquareBounds MeanChiSquareBounds(int dof, int samples, double confidence = 0.95);

// The lag of an estimated trajectory: the shift tau (s, within
// [-max_shift_s, max_shift_s], resolved to resolution_s) minimizing the mean
// squared difference between est[k] (at t[k]) and truth(t[k] - tau). A
// positive tau: the estimate shows what the truth was tau earlier.
double BestTimeShift(const std::vector<TimeNs>& t, const std::vector<Eigen::Vector3d>& est,
                     const std::function<Eigen::Vector3d(TimeNs)>& truth, double max_shift_s = 0.2,
                     double resolution_s = 0.001);

// An X_PB estimate's per-axis errors as the paper's Table 2 reports them:
// position (m) and roll, pitch, yaw (rad, as in eq. 24) differences,
// estimate - truth, the angles wrapped to (-pi, pi].
Eigen::Matrix<double, 6, 1> AxisErrors(const Pose& estimate, const Pose& truth);

// Their root mean square over the samples added.
struct PoseRmse {
  Eigen::Matrix<double, 6, 1> sq = Eigen::Matrix<double, 6, 1>::Zero();
  int n = 0;
  void Add(const Eigen::Matrix<double, 6, 1>& e) {
    sq += e.cwiseAbs2();
    ++n;
  }
  // Zero before any sample.
  Eigen::Matrix<double, 6, 1> Value() const { return (sq / std::max(1, n)).cwiseSqrt(); }
};

}  // namespace fpr::estimation
