// Synthetic calibration data with a known truth, from the synthetic camera:
// board views for the intrinsics, and hand-eye datasets (docs/formats.md:
// a sequence dataset with mocap.csv) for X_BC and X_PM. What
// `fpr-calibrate synth` writes and the calibration tests use.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fpr/common/pose.h"
#include "fpr/io/extrinsics.h"
#include "fpr/model/robot_description.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/board.h"
#include "fpr/vision/camera_model.h"
#include "fpr/vision/marker.h"

namespace fpr::synth {

struct BoardViewsOptions {
  int views = 20;
  // A good calibration's views: the board tilted up to 45 degrees and
  // filling most of the image (calib_intrinsics_test measures what this
  // buys in the principal point).
  double max_tilt_deg = 45;                // about each of the board's in-plane axes
  double max_roll_deg = 20;                // about the optical axis
  double min_fill = 0.6, max_fill = 0.95;  // the board's width over the image's
  double margin_px = 8;                    // every point at least this far inside the image
  std::uint64_t seed = 1;
  RenderOptions render = [] {
    RenderOptions r;
    r.noise_sigma = 2.0;
    r.background = 110;
    return r;
  }();
};

struct BoardView {
  cv::Mat image;                          // empty from SampleBoardViews
  Pose X_CG = Pose::Identity();           // the board in the camera (the truth)
  std::vector<Eigen::Vector2d> truth_px;  // every board point's exact projection, by id
};

// Poses spread over the image (the board's centre at a random pixel), tilted
// and rolled, each with the whole board in view; images rendered when
// `render` (circle grids: throws ConfigError, they are not rendered).
std::vector<BoardView> MakeBoardViews(const vision::CameraModel& camera, const vision::BoardSpec& board,
                                      const BoardViewsOptions& options, bool render = true);

struct HandEyeSynthOptions {
  vision::MarkerSpec marker{"aruco:ARUCO_MIP_36h12", 0, 0.109, ""};
  // A calibration board on the platform in the marker's place (its points'
  // centre on M's origin, its frame's axes M's), when not empty: the
  // dataset's images show it instead, and the truth's X_PM is the board's
  // frame in P. Same seed, same X_BC and views as the marker's dataset.
  std::string board;
  int leg = 0;
  int views = 100;
  double turn_deg = 35;                                 // the drone turned about B by up to this, per axis ...
  Eigen::Vector3d turn_axes = Eigen::Vector3d::Ones();  // ... times these (0: no turn about that axis)
  double leg_min_deg = 38, leg_max_deg = 62;
  double platform_tilt_deg = 10;
  // The truth: the simulator's nominal mount (FlightExtrinsics) off by these
  // (a real mount differs from its drawing).
  double mount_error_m = 0.01, mount_error_deg = 3;
  double mocap_position_sigma_m = 0.0005;
  double mocap_rotation_sigma_deg = 0.05;
  double margin_px = 20;  // the marker's corners at least this far inside the image
  std::uint64_t seed = 1;
  RenderOptions render = [] {
    RenderOptions r;
    r.noise_sigma = 2.0;
    return r;
  }();
};

struct HandEyeSynthView {
  Pose X_WB_true = Pose::Identity(), X_WP_true = Pose::Identity();
  Pose X_WB = Pose::Identity(), X_WP = Pose::Identity();  // with the motion capture's noise
  Pose X_CM = Pose::Identity();                           // the truth
};

struct HandEyeSynthData {
  io::Extrinsics truth;
  std::vector<HandEyeSynthView> views;
};

// Views a lab can take: the leg over its range, the drone turned about its
// joint while the marker stays in view, the platform moved and tilted.
// Throws std::runtime_error when too few poses keep the marker in view.
HandEyeSynthData MakeHandEyeViews(const model::RobotDescription& robot, const vision::CameraModel& camera,
                                  const HandEyeSynthOptions& options);

// Where HandEyeSynthOptions::board puts a board: X_MG, its points' centre on
// M's origin, facing as M does.
Pose BoardInMarkerPlace(const vision::BoardSpec& board);

// Renders the views into a hand-eye dataset in `dir` (meta.yaml, camera.yaml,
// images, mocap.csv with the noisy poses at the image stamps, one view a
// second) and writes the truth to DIR/truth/extrinsics.yaml, outside what the
// calibration reads. Returns the data.
// `robot_file`, when given, is copied in as robot.yaml (and meta.yaml names the leg).
HandEyeSynthData WriteHandEyeDataset(const std::string& dir, const model::RobotDescription& robot,
                                     const vision::CameraModel& camera, const HandEyeSynthOptions& options,
                                     const std::string& robot_file = "");

}  // namespace fpr::synth
