// Camera intrinsics from board views: OpenCV's calibrateCamera (pinhole +
// plumb_bob), wrapped with what it lacks for a user: views rejected with a
// reason each (not found, too few points, blurred, outlier residuals), the
// per-view and global reprojection RMS, the parameters' standard deviations,
// the image coverage and the tilt diversity, with advice on the poses to add.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "fpr/common/error.h"
#include "fpr/common/pose.h"
#include "fpr/vision/board.h"
#include "fpr/vision/camera_model.h"

namespace fpr::calib {

// The targets live in vision (detection needs no solver); calibration uses them by these names.
using vision::BoardDetector;
using vision::BoardObservation;
using vision::BoardPoints;
using vision::BoardSpec;
using vision::BoardType;
using vision::ParseBoardSpec;

struct IntrinsicsOptions {
  int min_points = 12;          // a view with fewer detected points is rejected
  double blur_ratio = 0.3;      // rejected when its sharpness is below this fraction of the views' median
  double outlier_factor = 3.0;  // rejected when its RMS exceeds this many times the median RMS ...
  double outlier_min_px = 0.5;  // ... and this
  int min_views = 4;            // fewer usable views: std::invalid_argument
  bool fix_k3 = true;           // plumb_bob with k3 = 0 (narrow lenses; k3 over-fits them)
  bool fix_k2 = false;          // k2 = 0 too: one radial term (ViSP's model, few views)
  bool fix_tangential = false;
  // Coverage: the image is split into cells; a cell is covered when a used point falls in it.
  int coverage_cols = 8, coverage_rows = 6;
  double min_coverage = 0.6;  // fraction of cells, below it a warning
  double min_tilt_deg = 20;   // the largest board tilt about each image axis, below it a warning
};

struct ViewReport {
  std::string name;
  bool used = false;
  std::string reason;  // why rejected
  int points = 0;
  double rms_px = 0;  // reprojection RMS of this view (also for views rejected as outliers)
  double sharpness = 0;
  Eigen::Vector2d tilt_deg = Eigen::Vector2d::Zero();  // board normal's tilt about the image x and y axes
  Pose X_CG = Pose::Identity();                        // the board in the camera
};

struct IntrinsicsResult {
  vision::CameraModel camera;
  double rms_px = 0;  // over every point of the used views
  // Standard deviations of fx, fy, cx, cy, k1, k2, p1, p2, k3 (px and unitless; 0 when held fixed).
  std::array<double, 9> std_dev{};
  std::vector<ViewReport> views;  // one per input view, in order
  int used_views = 0;
  int distinct_views = 0;  // of the used views, those of distinct board poses (1 degree, 1 % of the distance)
  double coverage = 0;     // fraction of coverage cells with a point
  cv::Mat coverage_map;    // CV_32S, coverage_rows x coverage_cols, points per cell
  Eigen::Vector2d max_tilt_deg = Eigen::Vector2d::Zero();  // about the image x and y axes
  std::vector<std::string> warnings;                       // weak data, with the poses to add
};

// `views[k]` was detected in an image of `width` x `height` named
// `names[k]` (names may be empty). Throws InsufficientData when fewer than
// min_views views are usable, naming each rejected view's reason, and
// std::invalid_argument for a non-positive image size.
IntrinsicsResult CalibrateIntrinsics(const BoardSpec& board, int width, int height,
                                     std::span<const BoardObservation> views, std::span<const std::string> names,
                                     const IntrinsicsOptions& options = {});

// A view's reprojection RMS (px) with given intrinsics: the board's pose by
// PnP (vision::SolvePlanarTargetPose), then its points projected back. For
// checking an old calibration on new views. Throws std::invalid_argument
// with fewer than 4 points or no pose.
double BoardViewResidualRms(const vision::CameraModel& camera, const BoardSpec& board, const BoardObservation& view);

}  // namespace fpr::calib
