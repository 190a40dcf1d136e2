// Pose of a square marker from its four corners: X_CM, the marker frame M in
// the camera frame C (paper eq. 13), in the marker frame of docs/frames.md whatever the
// detector backend.
//
// A planar square seen by a pinhole camera has two poses that explain the
// corners almost equally well when the marker is small or seen face-on (the
// planar ambiguity). Both come from IPPE (OpenCV's SOLVEPNP_IPPE_SQUARE, run on
// corners we undistort ourselves to convergence), each refined by Gauss-Newton
// on the pixel reprojection error through the full camera model (OpenCV's
// solvePnPRefineLM stops around 1e-5 px and works in normalized coordinates);
// a given prior is refined as a third start. The choice is by reprojection
// error and, when a prior pose is given (the previous pose or the filter's
// prediction), by agreement with it. Both are returned, with an "ambiguous" flag
// when their errors are close, so that a caller never takes a coin toss for a
// measurement.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>

#include "fpr/common/pose.h"
#include "fpr/vision/camera_model.h"
#include "fpr/vision/corner_refinement.h"

namespace fpr::vision {

struct PoseSolution {
  Pose X_CM = Pose::Identity();
  double reprojection_rms_px = 0.0;  // over the 4 corners, through the full camera model
};

struct MarkerPoseOptions {
  double corner_sigma_px = 0.1;  // corner noise floor for the covariance
  double ambiguity_ratio = 2.0;  // ambiguous when rms(other) / rms(best) is below this
  // With a prior: the solution nearer to it in rotation wins while its
  // reprojection RMS is within 3 corner_sigma_px, or within this factor of the other's.
  double prior_error_ratio_limit = 5.0;
  // Above this reprojection RMS the four corners are not the image of a square
  // (an occluded or misplaced corner): the result is flagged `poor_fit`.
  // Correct corners fit to 0.01-0.1 px (docs/vision.md); the occlusion test
  // measured 1.3-2.7 px on the corners that would have given wrong poses.
  double max_reprojection_rms_px = 0.5;
};

struct MarkerPoseResult {
  bool ok = false;               // false: corners degenerate or behind the camera
  Pose X_CM = Pose::Identity();  // the chosen solution
  // Covariance of the error delta = [w (3), v (3)] with R_CM = R_hat exp([w]x)
  // (w in M) and p_CM = p_hat + v (v in C): sigma^2 (J^T J)^-1 with J the
  // Jacobian of the pixel corners, sigma^2 = max(corner_sigma^2, 2 rms^2)
  // (the per-coordinate residual variance, 8 residuals less 6 parameters).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  // [0] chosen, [1] the other local minimum (a copy of [0] when there is only one).
  std::array<PoseSolution, 2> solutions;
  double error_ratio = 0.0;  // rms(other) / rms(best); infinite with a single minimum
  bool ambiguous = false;
  bool chosen_by_prior = false;
  bool poor_fit = false;  // reprojection RMS above max_reprojection_rms_px: do not fuse
  // Safe to fuse: a pose, neither ambiguous nor poorly fitting.
  bool Trusted() const { return ok && !ambiguous && !poor_fit; }
};

// `corners` in pixels (top-left, top-right, bottom-right, bottom-left as
// printed); `size` the black square's side in metres.
MarkerPoseResult EstimateMarkerPose(const CameraModel& camera, const MarkerCorners& corners, double size,
                                    const MarkerPoseOptions& options = {}, const std::optional<Pose>& prior = {});

}  // namespace fpr::vision
