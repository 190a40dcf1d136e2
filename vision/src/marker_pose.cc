#include "fpr/vision/marker_pose.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <vector>

#include "fpr/vision/marker.h"

namespace fpr::vision {

namespace {

Pose FromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  cv::cv2eigen(R, Re);
  Pose X = Pose::Identity();
  X.linear() = Re;
  X.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return X;
}

// Pixel residuals (8) of a pose; false if a corner is behind the camera.
bool Residuals(const CameraModel& cam, const std::array<Eigen::Vector3d, 4>& obj, const MarkerCorners& px,
               const Pose& X_CM, Eigen::Matrix<double, 8, 1>& r) {
  for (int k = 0; k < 4; ++k) {
    const auto p = cam.Project(X_CM * obj[static_cast<std::size_t>(k)]);
    if (!p) return false;
    r.segment<2>(2 * k) = *p - px[static_cast<std::size_t>(k)];
  }
  return true;
}

Pose Perturb(const Pose& X, const Eigen::Matrix<double, 6, 1>& delta) {
  Pose Y = X;
  Y.linear() = X.linear() * QuaternionExp(delta.head<3>()).toRotationMatrix();
  Y.translation() = X.translation() + delta.tail<3>();
  return Y;
}

// Gauss-Newton on the pixel residuals through the full camera model (what the
// corners were measured in), from `X`. Jacobian by central differences.
bool Jacobian(const CameraModel& cam, const std::array<Eigen::Vector3d, 4>& obj, const MarkerCorners& px, const Pose& X,
              Eigen::Matrix<double, 8, 6>& J) {
  for (int j = 0; j < 6; ++j) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    const double eps = j < 3 ? 1e-6 : 1e-7;
    d(j) = eps;
    Eigen::Matrix<double, 8, 1> rp, rm;
    if (!Residuals(cam, obj, px, Perturb(X, d), rp) || !Residuals(cam, obj, px, Perturb(X, -d), rm)) return false;
    J.col(j) = (rp - rm) / (2 * eps);
  }
  return true;
}

bool RefineGaussNewton(const CameraModel& cam, const std::array<Eigen::Vector3d, 4>& obj, const MarkerCorners& px,
                       Pose& X) {
  Eigen::Matrix<double, 8, 1> r;
  if (!Residuals(cam, obj, px, X, r)) return false;
  for (int it = 0; it < 10; ++it) {
    Eigen::Matrix<double, 8, 6> J;
    if (!Jacobian(cam, obj, px, X, J)) return false;
    const Eigen::Matrix<double, 6, 1> step = -(J.transpose() * J).ldlt().solve(J.transpose() * r);
    if (!step.allFinite()) return false;
    const Pose X_new = Perturb(X, step);
    Eigen::Matrix<double, 8, 1> r_new;
    if (!Residuals(cam, obj, px, X_new, r_new) || r_new.squaredNorm() > r.squaredNorm()) break;
    X = X_new;
    r = r_new;
    if (step.norm() < 1e-12) break;
  }
  return true;
}

// The corners must form a convex quadrilateral of some size, in either winding.
bool PlausibleQuadrilateral(const MarkerCorners& c) {
  int positive = 0, negative = 0;
  double area2 = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d& a = c[static_cast<std::size_t>(k)];
    const Eigen::Vector2d& b = c[static_cast<std::size_t>((k + 1) % 4)];
    const Eigen::Vector2d& d = c[static_cast<std::size_t>((k + 2) % 4)];
    const double cross = (b - a).x() * (d - b).y() - (b - a).y() * (d - b).x();
    (cross > 0 ? positive : negative) += 1;
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  return (positive == 4 || negative == 4) && std::abs(area2) > 8.0;  // area > 4 px^2
}

}  // namespace

MarkerPoseResult EstimateMarkerPose(const CameraModel& cam, const MarkerCorners& corners, double size,
                                    const MarkerPoseOptions& o, const std::optional<Pose>& prior) {
  MarkerPoseResult result;
  if (!(size > 0.0)) return result;
  for (const auto& c : corners) {
    if (!c.allFinite()) return result;
  }
  if (!PlausibleQuadrilateral(corners)) return result;
  const auto obj = MarkerCornersInM(size);  // IPPE_SQUARE's required order is M's
  std::vector<Eigen::Vector2d> normalized(4);
  cam.UndistortToNormalized(std::span<const Eigen::Vector2d>(corners.data(), 4), normalized);
  std::vector<cv::Point3d> object_points;
  std::vector<cv::Point2d> image_points;
  for (int k = 0; k < 4; ++k) {
    object_points.emplace_back(obj[static_cast<std::size_t>(k)].x(), obj[static_cast<std::size_t>(k)].y(), 0.0);
    image_points.emplace_back(normalized[static_cast<std::size_t>(k)].x(), normalized[static_cast<std::size_t>(k)].y());
  }
  const cv::Matx33d K_identity = cv::Matx33d::eye();  // the points are already undistorted and normalized
  std::vector<cv::Mat> rvecs, tvecs;
  int n = 0;
  try {
    n = cv::solvePnPGeneric(object_points, image_points, K_identity, cv::noArray(), rvecs, tvecs, false,
                            cv::SOLVEPNP_IPPE_SQUARE);
  } catch (const cv::Exception&) {
    return result;  // degenerate corners (e.g. collinear)
  }
  if (n < 1) return result;

  // Candidates: both IPPE solutions and, when given, the prior; each refined to
  // its local minimum of the pixel reprojection error. Candidates that converge
  // to the same pose are merged, so the two reported solutions are distinct
  // minima when there are two.
  std::vector<Pose> starts;
  for (int s = 0; s < n; ++s) {
    starts.push_back(FromRvecTvec(rvecs[static_cast<std::size_t>(s)], tvecs[static_cast<std::size_t>(s)]));
  }
  if (prior) starts.push_back(*prior);
  std::vector<PoseSolution> sols;
  for (Pose X : starts) {
    if (!RefineGaussNewton(cam, obj, corners, X)) continue;
    Eigen::Matrix<double, 8, 1> r;
    if (!Residuals(cam, obj, corners, X, r)) continue;
    bool duplicate = false;
    for (const PoseSolution& other : sols) {
      // Within 1 degree: the same minimum (the cost is flat near a face-on ambiguity).
      duplicate = duplicate || RotationAngleBetween(Eigen::Quaterniond(other.X_CM.linear()),
                                                    Eigen::Quaterniond(X.linear())) < 0.0175;
    }
    if (duplicate) continue;
    PoseSolution sol;
    sol.X_CM = X;
    sol.reprojection_rms_px = std::sqrt(r.squaredNorm() / 4.0);
    sols.push_back(sol);
  }
  std::sort(sols.begin(), sols.end(),
            [](const PoseSolution& a, const PoseSolution& b) { return a.reprojection_rms_px < b.reprojection_rms_px; });
  if (sols.size() > 2) sols.resize(2);
  if (sols.empty()) return result;
  const bool single = sols.size() == 1;  // one minimum: no ambiguity
  if (single) sols.push_back(sols[0]);
  const double floor = 1e-6;
  result.error_ratio = single ? std::numeric_limits<double>::infinity()
                              : (sols[1].reprojection_rms_px + floor) / (sols[0].reprojection_rms_px + floor);
  result.ambiguous = result.error_ratio < o.ambiguity_ratio;

  if (prior) {
    const Eigen::Quaterniond q_prior(prior->linear());
    const double d0 = RotationAngleBetween(q_prior, Eigen::Quaterniond(sols[0].X_CM.linear()));
    const double d1 = RotationAngleBetween(q_prior, Eigen::Quaterniond(sols[1].X_CM.linear()));
    // The prior's side wins while its fit is consistent with the corner noise
    // (within 3 sigma) or not much worse than the other's: under noise the wrong
    // solution of an ambiguous view often fits better than the true one.
    const bool consistent = sols[1].reprojection_rms_px <=
                            std::max(o.prior_error_ratio_limit * sols[0].reprojection_rms_px, 3.0 * o.corner_sigma_px);
    if (d1 < d0 && consistent) {
      std::swap(sols[0], sols[1]);
      result.chosen_by_prior = true;
    }
  }
  result.solutions = {sols[0], sols[1]};
  result.X_CM = sols[0].X_CM;
  result.poor_fit = sols[0].reprojection_rms_px > o.max_reprojection_rms_px;

  // Covariance by Gauss-Newton at the chosen pose.
  Eigen::Matrix<double, 8, 6> J;
  if (!Jacobian(cam, obj, corners, result.X_CM, J)) return result;
  const double rms = sols[0].reprojection_rms_px;
  // Per-coordinate residual variance: |r|^2 / (8 - 6), and |r|^2 = 4 rms^2.
  const double sigma2 = std::max(o.corner_sigma_px * o.corner_sigma_px, 2.0 * rms * rms);
  const Eigen::Matrix<double, 6, 6> JtJ = J.transpose() * J;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(JtJ);
  if (ldlt.info() != Eigen::Success) return result;
  result.covariance = sigma2 * ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
  result.ok = true;
  return result;
}

}  // namespace fpr::vision
