#include "fpr/vision/camera_model.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "fpr/common/config.h"
#include "fpr/io/camera_io.h"

namespace fpr::vision {
namespace {

CameraModel Nominal() {
  return io::LoadCameraInfoYaml(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
}

TEST(CameraModel, ProjectionMatchesOpenCvProjectPoints) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  CameraModel cam = Nominal();
  cam.distortion = {0.12, -0.25, 0.001, -0.002, 0.05};  // all five terms active
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 200; ++i) points.emplace_back(0.6 * u(rng), 0.45 * u(rng), 1.0 + 0.5 * u(rng));
  std::vector<cv::Point2d> reference;
  const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const std::vector<double> D(cam.distortion.begin(), cam.distortion.end());
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, reference);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto px = cam.Project({points[i].x, points[i].y, points[i].z});
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR(px->x(), reference[i].x, 1e-9);
    EXPECT_NEAR(px->y(), reference[i].y, 1e-9);
  }
  EXPECT_FALSE(cam.Project({0.1, 0.1, -1.0}).has_value());
  EXPECT_FALSE(cam.Project({0.1, 0.1, 0.0}).has_value());
}

TEST(CameraModel, UndistortionInvertsProjectionOverTheWholeImage) {
  const CameraModel cam = Nominal();
  double worst = 0.0;
  for (double u = -0.5; u <= 639.5; u += 63.9) {
    for (double v = -0.5; v <= 479.5; v += 47.9) {
      const Eigen::Vector2d xy = cam.UndistortToNormalized(Eigen::Vector2d(u, v));
      const auto back = cam.Project(Eigen::Vector3d(xy.x(), xy.y(), 1.0));
      ASSERT_TRUE(back.has_value());
      worst = std::max(worst, (*back - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst, 1e-6) << "px, including the image corners";
}

TEST(CameraModel, PixelCentresAreAtIntegerCoordinates) {
  // The optical axis lands on (cx, cy); with cx = (W - 1) / 2 that is the exact
  // centre of a 640-pixel row, between pixels 319 and 320, as in OpenCV.
  const CameraModel cam = Nominal();
  const auto c = cam.Project({0, 0, 1});
  EXPECT_DOUBLE_EQ(c->x(), 319.5);
  EXPECT_DOUBLE_EQ(c->y(), 239.5);
  EXPECT_TRUE(cam.Contains({-0.5, -0.5}));
  EXPECT_TRUE(cam.Contains({639.49, 479.49}));
  EXPECT_FALSE(cam.Contains({639.5, 0}));
  EXPECT_FALSE(cam.Contains({-0.51, 0}));
  // OpenCV agrees: a ray through the centre of pixel (0, 0) projects to (0, 0).
  CameraModel pinhole = cam;
  pinhole.distortion = {0, 0, 0, 0, 0};
  const Eigen::Vector2d xy = pinhole.UndistortToNormalized(Eigen::Vector2d(0.0, 0.0));
  std::vector<cv::Point2d> out;
  cv::projectPoints(std::vector<cv::Point3d>{{xy.x(), xy.y(), 1.0}}, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                    cv::Matx33d(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1), cv::noArray(), out);
  EXPECT_NEAR(out[0].x, 0.0, 1e-12);
  EXPECT_NEAR(out[0].y, 0.0, 1e-12);
}

TEST(CameraModel, ValidationNamesTheProblem) {
  CameraModel cam = Nominal();
  cam.fx = -1;
  EXPECT_THROW(cam.Validate("x.yaml"), ConfigError);
  cam = Nominal();
  cam.cx = 900;
  try {
    cam.Validate("x.yaml");
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("principal point"), std::string::npos);
  }
  cam = Nominal();
  cam.width = 0;
  EXPECT_THROW(cam.Validate("x.yaml"), ConfigError);
}

}  // namespace
}  // namespace fpr::vision
