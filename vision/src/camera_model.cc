#include "fpr/vision/camera_model.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "fpr/common/config.h"
#include "fpr/vision/opencv_convert.h"

namespace fpr::vision {

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d K;
  K << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return K;
}

bool CameraModel::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

void CameraModel::Validate(const std::string& source) const {
  auto fail = [&](const std::string& what) { throw ConfigError(source + ": " + what); };
  if (width <= 0 || height <= 0) {
    fail("image size " + std::to_string(width) + "x" + std::to_string(height) + " must be positive");
  }
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy)) {
    fail("focal lengths fx, fy must be finite and > 0");
  }
  if (!(cx >= -0.5 && cx <= width - 0.5) || !(cy >= -0.5 && cy <= height - 0.5)) {
    fail("principal point (" + std::to_string(cx) + ", " + std::to_string(cy) + ") lies outside the " +
         std::to_string(width) + "x" + std::to_string(height) + " image");
  }
  for (double d : distortion) {
    if (!std::isfinite(d)) fail("distortion coefficients must be finite");
  }
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& xy) const {
  return PlumbBobDistort(distortion, xy.x(), xy.y());
}

std::optional<Eigen::Vector2d> CameraModel::Project(const Eigen::Vector3d& p_C) const {
  if (!(p_C.z() > 1e-9)) return std::nullopt;
  const Eigen::Vector2d xd = Distort(p_C.head<2>() / p_C.z());
  return Eigen::Vector2d(fx * xd.x() + cx, fy * xd.y() + cy);
}

void CameraModel::UndistortToNormalized(std::span<const Eigen::Vector2d> pixels, std::span<Eigen::Vector2d> out) const {
  if (pixels.size() != out.size()) throw std::invalid_argument("UndistortToNormalized: size mismatch");
  if (pixels.empty()) return;
  if (!HasDistortion()) {
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      out[i] = {(pixels[i].x() - cx) / fx, (pixels[i].y() - cy) / fy};
    }
    return;
  }
  std::vector<cv::Point2d> src(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) src[i] = {pixels[i].x(), pixels[i].y()};
  std::vector<cv::Point2d> dst;
  // Iterate until the reprojection moves less than 1e-10 (OpenCV's EPS criterion).
  cv::undistortPoints(src, dst, CvCameraMatrix(*this), CvDistortion(*this), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-10));
  for (std::size_t i = 0; i < pixels.size(); ++i) out[i] = {dst[i].x, dst[i].y};
}

Eigen::Vector2d CameraModel::UndistortToNormalized(const Eigen::Vector2d& pixel) const {
  Eigen::Vector2d out;
  UndistortToNormalized(std::span<const Eigen::Vector2d>(&pixel, 1), std::span<Eigen::Vector2d>(&out, 1));
  return out;
}

bool CameraModel::Contains(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() >= -0.5 && pixel.y() < height - 0.5;
}

}  // namespace fpr::vision
