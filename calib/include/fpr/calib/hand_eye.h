// Hand-eye calibration of one quadrotor's two fixed transforms of eq. 14:
// the camera in the body X_BC and the marker in the platform X_PM, from views
// in which the camera sees the marker while motion capture gives X_WB and
// X_WP. Per view X_CM = X_CB X_BP X_PM with X_BP = X_WB^-1 X_WP: the AX = ZB
// problem (X = X_PM, Z = X_BC).
//
// The start is OpenCV's closed form (calibrateRobotWorldHandEye, Shah's
// method) on the views' marker poses; the result refines both transforms
// jointly with Ceres on the marker corners' reprojection error through the
// full camera model (Huber loss, quaternions on their manifold), the 8
// residuals of a view weighed by the corner noise. Closed forms fit poses,
// which weighs a far, foreshortened marker's poorly known depth and tilt as
// much as a near one's; the corners carry their own accuracy.
//
// The motion-capture poses are not taken as exact: each view's X_WB and X_WP
// get corrections, estimated with the mocap noise as their prior (errors in
// the variables), eliminated by the Schur complement; the covariance of the
// result then carries both noises.
//
// Degenerate data (too little rotation, rotations about one axis, views
// all near 0 or 180 degrees apart) is refused before solving, with the
// motions to add (AnalyzeHandEyeMotions): on such data both solutions are
// determined by noise, and a covariance from a near-singular problem is not
// a trustworthy warning.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "fpr/common/error.h"
#include "fpr/common/pose.h"
#include "fpr/vision/camera_model.h"
#include "fpr/vision/corner_refinement.h"

namespace fpr::calib {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

using Vector6d = Eigen::Matrix<double, 6, 1>;

struct HandEyeView {
  Pose X_WB = Pose::Identity();  // motion capture at the image's stamp
  Pose X_WP = Pose::Identity();
  vision::MarkerCorners corners = vision::ZeroCorners();  // the marker's corners in the image, px (M's order)
  // The motion capture's velocities at the stamp, [v (m/s), w (rad/s)] in W,
  // for the camera-to-mocap time offset (HandEyeOptions::estimate_time_offset).
  Vector6d V_WB = Vector6d::Zero(), V_WP = Vector6d::Zero();
};

// Any target rigid on the platform: the flight marker, or a calibration
// board fixed to the platform in its place (T = its frame, points as
// BoardPoints gives them). A board's many points pin X_BC down far better
// than a marker's four corners; X_PM then follows with X_BC held.
struct TargetView {
  Pose X_WB = Pose::Identity();
  Pose X_WP = Pose::Identity();
  std::vector<Eigen::Vector3d> points_T;
  std::vector<Eigen::Vector2d> pixels;
  Vector6d V_WB = Vector6d::Zero(), V_WP = Vector6d::Zero();
};

struct HandEyeOptions {
  double corner_sigma_px = 0.1;  // the corners' noise, for the weights and the covariance's floor
  double huber_px = 1.0;         // robust loss threshold on a corner's residual, px
  // The motion capture's noise per pose (both X_WB and X_WP): each view's
  // two poses are estimated with it as their prior (errors in the variables).
  double mocap_position_sigma_m = 0.0005;
  double mocap_rotation_sigma_rad = 0.05 * 3.14159265358979323846 / 180;
  int max_iterations = 100;
  // Degenerate-motion thresholds (AnalyzeHandEyeMotions): the rms rotation
  // of X_BP about its principal axes must reach these (degrees), the
  // largest and the second: with one axis only, the rotation about it of
  // both transforms cannot be told apart.
  double min_rotation_spread_deg = 5.0;
  double min_second_axis_spread_deg = 2.0;
  // A pair of views is informative when its relative rotation lies within
  // [min_pair_deg, 180 - min_pair_deg]; at least this fraction must be.
  double min_pair_deg = 2.0;
  double min_informative_pair_fraction = 0.2;
  bool allow_degenerate = false;  // solve anyway (tests of the closed form's failure)
  // Camera-to-mocap time offset dt: the image at stamp t shows the poses the
  // motion capture has at t + dt, taken to first order from the views'
  // velocities. Estimated with a zero-mean prior of this sigma.
  bool estimate_time_offset = false;
  double time_offset_prior_s = 0.1;
  // Called after each iteration of the refinement (progress display).
  std::function<void(int iteration, double cost)> on_iteration;
};

// What the views' relative motions X_BP say about the data's sufficiency.
struct MotionDiagnostics {
  int views = 0;
  // rms rotation of X_BP about its mean, about each principal axis (largest first), degrees,
  // and the axes (columns, in B).
  Eigen::Vector3d spread_deg = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes_B = Eigen::Matrix3d::Identity();
  double max_pair_deg = 0;                  // the largest relative rotation between two views
  double informative_pair_fraction = 0;     // pairs within [min_pair_deg, 180 - min_pair_deg]
  double near_half_turn_pair_fraction = 0;  // pairs beyond 180 - min_pair_deg
  std::vector<std::string> problems;        // why the data cannot calibrate, with the motions to add
  std::vector<std::string> warnings;        // weak but usable
  bool Degenerate() const { return !problems.empty(); }
};

MotionDiagnostics AnalyzeHandEyeMotions(std::span<const Pose> X_BP, const HandEyeOptions& options = {});

// Thrown by CalibrateHandEye on degenerate data (data that cannot support
// the result: more varied motions would); what() joins the problems.
class DegenerateMotionError : public InsufficientData {
 public:
  explicit DegenerateMotionError(MotionDiagnostics diagnostics);
  const MotionDiagnostics& diagnostics() const { return diagnostics_; }

 private:
  MotionDiagnostics diagnostics_;
};

struct HandEyeSolution {
  Pose X_BC = Pose::Identity();
  Pose X_PM = Pose::Identity();
  // Covariances of [dp (3), dtheta (3)]: p = p_hat + dp, R = exp([dtheta]x) R_hat
  // (a left perturbation: in B for X_BC, in P for X_PM). Zero for the closed form.
  Matrix6d covariance_BC = Matrix6d::Zero();
  Matrix6d covariance_PM = Matrix6d::Zero();
  double reprojection_rms_px = 0;  // over every corner of the views used
};

// The same for any target T fixed to the platform (a board): X_PT in place of
// X_PM, its covariance left-perturbed in P.
struct TargetHandEyeSolution {
  Pose X_BC = Pose::Identity();
  Pose X_PT = Pose::Identity();
  Matrix6d covariance_BC = Matrix6d::Zero();
  Matrix6d covariance_PT = Matrix6d::Zero();
  double reprojection_rms_px = 0;
};

template <class Solution>
struct BasicHandEyeResult {
  Solution closed_form;           // Shah's method on the views' target poses
  Solution refined;               // the joint reprojection refinement
  int views = 0;                  // with a trusted target pose
  std::vector<std::size_t> used;  // their indices in the input
  bool converged = false;
  MotionDiagnostics motions;
  double time_offset_s = 0, time_offset_sd_s = 0;  // when estimated
};
using HandEyeResult = BasicHandEyeResult<HandEyeSolution>;              // X_BC and X_PM
using TargetHandEyeResult = BasicHandEyeResult<TargetHandEyeSolution>;  // X_BC and X_PT

// Throws InsufficientData with fewer than 3 usable views,
// DegenerateMotionError (one) on degenerate motions (unless allowed).
HandEyeResult CalibrateHandEye(const vision::CameraModel& camera, double marker_size,
                               std::span<const HandEyeView> views, const HandEyeOptions& options = {});

// X_BC and X_PT from views of any target T on the platform; each view's
// closed-form start by PnP (OpenCV's IPPE for planar targets), views whose
// PnP fit is poor (> 2 px) left out. Throws as CalibrateHandEye.
TargetHandEyeResult CalibrateHandEyeTarget(const vision::CameraModel& camera, std::span<const TargetView> views,
                                           const HandEyeOptions& options = {});

// X_PM alone, with X_BC known (e.g. from a board on the platform): X_BC
// enters with its covariance as a prior, so that X_PM's covariance carries
// X_BC's uncertainty. The start is the mean of X_PB X_BC X_CM over the views.
// Rotation diversity is not required (X_BC is not solved for).
HandEyeResult CalibrateMarkerWithKnownCamera(const vision::CameraModel& camera, double marker_size,
                                             std::span<const HandEyeView> views, const Pose& X_BC,
                                             const Matrix6d& covariance_BC, const HandEyeOptions& options = {});

// What the result's uncertainty says, one line per transform: its 1-sigma
// position and rotation (largest direction), against a target; when above it,
// the data that would reach it (views scale the sigma as 1/sqrt(n); a weak
// rotation axis names the turns to add).
std::vector<std::string> HandEyeAdvice(const HandEyeResult& result, double target_position_m = 0.003,
                                       double target_rotation_deg = 0.2);
std::vector<std::string> HandEyeAdvice(const TargetHandEyeResult& result, double target_position_m = 0.003,
                                       double target_rotation_deg = 0.2);

// The reprojection of view v's corners by a solution (px), for checks.
vision::MarkerCorners ProjectMarkerCorners(const vision::CameraModel& camera, double marker_size,
                                           const HandEyeView& view, const Pose& X_BC, const Pose& X_PM);

}  // namespace fpr::calib
