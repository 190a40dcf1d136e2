// Pinhole camera with plumb_bob (Brown-Conrady) distortion, the model of ROS
// camera_info and OpenCV. Frame C: optical centre, x right, y down, z along the
// optical axis (docs/frames.md).
//
// Pixel convention (OpenCV, ROS, ViSP alike): pixel (u, v) = (0, 0) is the
// CENTRE of the top-left pixel; the top-left corner of the image is (-0.5, -0.5)
// and an image of width W spans u in [-0.5, W - 0.5]. docs/frames.md states it
// and tests/vision/camera_model_test.cc checks it against OpenCV.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <span>
#include <string>

namespace fpr::vision {

// Plumb_bob (Brown-Conrady) on normalized coordinates (x/z, y/z) with the
// coefficients k = (k1, k2, p1, p2, k3), OpenCV's order. A template so that
// Ceres' automatic differentiation runs the same arithmetic as the camera.
template <typename T>
Eigen::Matrix<T, 2, 1> PlumbBobDistort(const std::array<double, 5>& k, const T& x, const T& y) {
  const T r2 = x * x + y * y;
  const T radial = T(1.0) + r2 * (T(k[0]) + r2 * (T(k[1]) + r2 * T(k[4])));
  return {x * radial + T(2.0 * k[2]) * x * y + T(k[3]) * (r2 + T(2.0) * x * x),
          y * radial + T(k[2]) * (r2 + T(2.0) * y * y) + T(2.0 * k[3]) * x * y};
}

struct CameraModel {
  std::string name = "camera";
  int width = 0;              // px
  int height = 0;             // px
  double fx = 0.0, fy = 0.0;  // focal lengths, px
  double cx = 0.0, cy = 0.0;  // principal point, px (pixel-centre convention above)
  // plumb_bob: k1, k2, p1, p2, k3 (OpenCV's order).
  std::array<double, 5> distortion = {0.0, 0.0, 0.0, 0.0, 0.0};

  Eigen::Matrix3d K() const;
  bool HasDistortion() const;

  // Throws ConfigError naming `source` and the bad field: sizes > 0, focal
  // lengths > 0, principal point inside the image, finite coefficients.
  void Validate(const std::string& source) const;

  // Plumb_bob applied to normalized coordinates (x/z, y/z).
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy) const;

  // Pixel of a point given in C. Empty when the point is not in front of the
  // camera (z <= 1e-9). Our own code rather than cv::projectPoints because the
  // renderer calls it per pixel, where OpenCV's Mat-based call costs more than
  // the arithmetic; checked against cv::projectPoints in the tests.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_C) const;

  // Inverse of Distort + K: pixels -> undistorted normalized coordinates, by
  // OpenCV's iterative cv::undistortPoints run to convergence (its default of
  // 5 iterations leaves errors of 0.01 px and more at the image corners of a
  // wide lens). `out` must have the size of `pixels`.
  void UndistortToNormalized(std::span<const Eigen::Vector2d> pixels, std::span<Eigen::Vector2d> out) const;
  Eigen::Vector2d UndistortToNormalized(const Eigen::Vector2d& pixel) const;

  // True when (u, v) lies on the image: u in [-0.5, width - 0.5), same for v.
  bool Contains(const Eigen::Vector2d& pixel) const;
};

}  // namespace fpr::vision
