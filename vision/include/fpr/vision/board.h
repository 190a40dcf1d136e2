// Calibration targets (boards): their geometry, their printed pattern (for
// the synthetic camera and for printing) and their detection. In vision, not
// calib: detecting a board needs no solver, and the synthetic camera (sim)
// draws boards without linking calibration's Ceres.
//
//   chessboard:COLSxROWS:SQUARE                 inner corners, square side (m)
//   charuco:COLSxROWS:SQUARE:MARKER[:DICT]      squares, square and marker sides (m),
//                                               OpenCV dictionary (DICT_4X4_50)
//   aprilgrid:COLSxROWS:TAG[:SPACING[:FAMILY]]  tags, tag side (m), gap / tag side
//                                               (Kalibr's tagSpacing, 0.3), AprilTag family (tag36h11)
//   circles:COLSxROWS:SPACING                   symmetric grid of dark circles, centre spacing (m)
//
// Board frame G: chessboard, ChArUco and circles follow OpenCV (origin at the
// first point's square corner, x right and y down as printed, z into the
// print); the AprilTag grid follows Kalibr (tag 0 at the bottom left, ids
// row by row upwards, origin at tag 0's bottom-left corner, x right, y up, z
// out of the print), so that grids printed by Kalibr's tools are read as
// they are. Points are indexed by id: a chessboard's or ChArUco's inner
// corner (row-major), a circle, or 4 * tag + corner (corners in M's order,
// fpr/vision/marker.h).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fpr/common/pose.h"
#include "fpr/vision/camera_model.h"
#include "fpr/vision/marker.h"

namespace fpr::vision {

enum class BoardType { kChessboard, kCharuco, kAprilGrid, kCircles };

struct BoardSpec {
  BoardType type = BoardType::kChessboard;
  int cols = 9, rows = 6;  // inner corners, squares, tags or circles
  double square = 0.025;   // square side, tag side or circle spacing, m
  double marker = 0.0;     // ChArUco: marker side, m
  double spacing = 0.3;    // AprilTag grid: gap between tags over tag side
  std::string dictionary;  // ChArUco: OpenCV dictionary name; AprilTag grid: family
  std::string text;        // as given
  int PointCount() const;
};

// Parses the text forms above. Throws ConfigError naming the text and the
// field at fault.
BoardSpec ParseBoardSpec(const std::string& text);

// Every point of the board in G, by id (size PointCount()).
std::vector<Eigen::Vector3d> BoardPoints(const BoardSpec& spec);

// The printed pattern as a module bitmap the synthetic camera renders
// (synth::MarkerRenderer), and where it lies: M is the bitmap's centre with x
// right, y up, z out of the print (the renderer's frame). ChArUco's bitmap is
// OpenCV's own drawing of the board (1 pixel per module), so its layout is
// OpenCV's by construction. Circles are not rendered (throws ConfigError).
struct BoardPattern {
  MarkerBitmap bitmap;  // black_modules == modules
  double module_m = 0.0;
  Pose X_GM = Pose::Identity();
  double Side() const { return module_m * bitmap.modules; }
};
BoardPattern MakeBoardPattern(const BoardSpec& spec);

// One image's detection: the points found (id, pixel) and what was measured
// of the image. `found` is false with `reason` set when nothing usable was
// detected.
struct BoardObservation {
  bool found = false;
  std::string reason;
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> pixels;
  double sharpness = 0.0;  // variance of the Laplacian over the board's region (grey levels^2)
};

class BoardDetector {
 public:
  // The image size fixes nothing but the AprilTag refinement's camera (a
  // pinhole guess: its corner refinement fits edges locally).
  BoardDetector(BoardSpec spec, int width, int height);
  // With a camera (a first calibration), the AprilTag grid's corner
  // refinement fits the tags' edges as the straight lines they are after
  // undistortion; without, lens curvature over a tag biases them (a second
  // pass of detection and calibration removes most of that bias).
  BoardDetector(BoardSpec spec, const CameraModel& camera);
  ~BoardDetector();
  BoardDetector(const BoardDetector&) = delete;
  BoardDetector& operator=(const BoardDetector&) = delete;

  // Throws std::invalid_argument for an empty or non-8-bit image.
  BoardObservation Detect(const cv::Mat& gray) const;
  const BoardSpec& spec() const { return spec_; }

 private:
  struct Impl;
  BoardSpec spec_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fpr::vision
