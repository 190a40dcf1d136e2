#include "marker_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "fpr/io/camera_io.h"

namespace fpr::test {

vision::CameraModel ShippedCamera() {
  return io::LoadCameraInfoYaml(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
}

Pose RandomMarkerPose(std::mt19937& rng, double distance, double tilt_deg) {
  std::uniform_real_distribution<double> u(-1, 1);
  const double pi = std::numbers::pi;
  const Eigen::Vector3d axis(std::cos(pi * u(rng)), std::sin(pi * u(rng)), 0);
  Pose X = Pose::Identity();
  X.linear() =
      (Eigen::AngleAxisd(pi, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(pi * u(rng), Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(tilt_deg * pi / 180, axis.normalized()))
          .toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.15 * distance * u(rng), 0.1 * distance * u(rng), distance);
  return X;
}

void ExpectSameIntrinsics(const vision::CameraModel& got, const vision::CameraModel& want) {
  EXPECT_EQ(got.fx, want.fx);
  EXPECT_EQ(got.fy, want.fy);
  EXPECT_EQ(got.cx, want.cx);
  EXPECT_EQ(got.cy, want.cy);
  EXPECT_EQ(got.distortion, want.distortion);
}

}  // namespace fpr::test
