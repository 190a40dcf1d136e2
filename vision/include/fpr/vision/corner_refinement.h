// Sub-pixel corners of a marker's black square from its four edges.
//
// Why our own: OpenCV 4.6's refinements measured 0.44-0.71 px RMS against the
// true projection on rendered 40-120 px markers, and its AprilTag-style one a
// systematic +0.43 px offset (measured: docs/vision.md); corner error becomes pose
// error, filter bias and hand-eye bias downstream. Here each side of the black
// square is measured where it is sharpest, along its whole length, and the
// corners are intersections of straight lines fitted in undistorted
// coordinates (a straight edge of the marker is a straight line there, a
// curve in the distorted image):
//   1. along each side, at evenly spaced stations (away from the corners), the
//      grey-level profile across the edge is sampled by bilinear interpolation;
//      the edge is where it crosses halfway between the dark (inside) and bright
//      (outside) levels. For an area-sampled step, and for any symmetric blur
//      of it, that crossing is the edge itself, so no bias;
//   2. the edge points are undistorted and a line fitted to each side by total
//      least squares;
//   3. adjacent lines intersect at the corners, which are distorted back to
//      pixels; the whole is repeated from the refined corners.
// Pixel convention: docs/frames.md (pixel centres at integers).
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>

#include "fpr/vision/camera_model.h"

namespace fpr::vision {

// Corners in the order top-left, top-right, bottom-right, bottom-left as printed.
using MarkerCorners = std::array<Eigen::Vector2d, 4>;
// All four at (0, 0): Eigen leaves default-constructed vectors uninitialized.
inline MarkerCorners ZeroCorners() {
  MarkerCorners c;
  for (auto& p : c) p.setZero();
  return c;
}

struct CornerRefinementOptions {
  int stations_per_side = 24;    // edge measurements per side
  double search_fraction = 0.4;  // half search length across the edge, as a fraction of one module
  double max_search_px = 3.0;    // and at most this many pixels
  int iterations = 2;
};

struct CornerRefinementResult {
  bool ok = false;           // false: too few edge points on some side (corners left unchanged)
  MarkerCorners corners;     // refined (or the input when !ok)
  double edge_rms_px = 0.0;  // RMS distance of the edge points to their fitted lines, in px
  int edge_points = 0;       // points used over all four sides
};

// `modules` is the number of modules across the black square (8 for tag36h11,
// markerSize + 2 for an ArUco dictionary); it sets how far across an edge the
// search may look without reaching the data cells inside.
CornerRefinementResult RefineMarkerCorners(const cv::Mat& gray, const CameraModel& camera, const MarkerCorners& initial,
                                           int modules, const CornerRefinementOptions& options = {});

}  // namespace fpr::vision
