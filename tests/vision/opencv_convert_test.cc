// The OpenCV boundary against OpenCV itself: rotation vectors through
// cv::Rodrigues, K and distortion round trips, and a planar target's pose
// from pixels that cv::projectPoints made.
#include "fpr/vision/opencv_convert.h"

#include <gtest/gtest.h>

#include "../support/marker_scenes.h"

#include <opencv2/calib3d.hpp>

namespace fpr::vision {
namespace {

CameraModel Camera() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.fx = 505;
  c.fy = 507;
  c.cx = 318.5;
  c.cy = 241.2;
  c.distortion = {0.12, -0.21, 0.001, -0.002, 0.05};
  return c;
}

TEST(OpencvConvert, PosesAndRotationVectorsMatchRodrigues) {
  const Eigen::Vector3d w(0.3, -1.1, 0.7);
  const Pose X = PoseFromPositionQuaternion(Eigen::Vector3d(1, -2, 3), QuaternionExp(w));
  const cv::Mat rvec = (cv::Mat_<double>(3, 1) << w.x(), w.y(), w.z());
  const Pose from_rvec = PoseFromCv(rvec, ToCv(Eigen::Vector3d(X.translation())));
  const Pose from_R = PoseFromCv(ToCv(Eigen::Matrix3d(X.linear())), ToCv(Eigen::Vector3d(X.translation())));
  EXPECT_LT((from_rvec.matrix() - X.matrix()).norm(), 1e-12);
  EXPECT_LT((from_R.matrix() - X.matrix()).norm(), 1e-15);
}

TEST(OpencvConvert, IntrinsicsRoundTrip) {
  const CameraModel c = Camera();
  CameraModel back;
  SetIntrinsicsFromCv(cv::Mat(CvCameraMatrix(c)), cv::Mat(CvDistortion(c)), back);
  test::ExpectSameIntrinsics(back, c);
}

TEST(OpencvConvert, PlanarTargetPoseFromProjectedPoints) {
  const CameraModel c = Camera();
  std::vector<Eigen::Vector3d> points;
  std::vector<cv::Point3d> obj;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 4; ++j) {
      points.emplace_back(0.03 * i, 0.03 * j, 0);
      obj.emplace_back(0.03 * i, 0.03 * j, 0);
    }
  }
  const Pose X_CT =
      PoseFromPositionQuaternion(Eigen::Vector3d(-0.05, 0.02, 0.6), QuaternionExp(Eigen::Vector3d(2.8, 0.3, -0.2)));
  cv::Mat rvec;
  cv::Rodrigues(ToCv(Eigen::Matrix3d(X_CT.linear())), rvec);
  std::vector<cv::Point2d> img;
  cv::projectPoints(obj, rvec, ToCv(Eigen::Vector3d(X_CT.translation())), CvCameraMatrix(c), CvDistortion(c), img);
  std::vector<Eigen::Vector2d> pixels;
  for (const cv::Point2d& p : img) pixels.emplace_back(p.x, p.y);
  const std::optional<TargetPose> got = SolvePlanarTargetPose(c, points, pixels);
  ASSERT_TRUE(got);
  EXPECT_LT(got->rms_px, 1e-6);
  EXPECT_LT((got->X_CT.translation() - X_CT.translation()).norm(), 1e-6);
  pixels.pop_back();
  EXPECT_FALSE(SolvePlanarTargetPose(c, points, pixels));  // sizes differ
}

TEST(OpencvConvert, PlumbBobIsTheCamerasDistortion) {
  const CameraModel c = Camera();
  const Eigen::Vector3d p_C(0.2, -0.15, 0.5);
  std::vector<cv::Point2d> img;
  cv::projectPoints(std::vector<cv::Point3d>{{p_C.x(), p_C.y(), p_C.z()}}, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                    CvCameraMatrix(c), CvDistortion(c), img);
  const Eigen::Vector2d xd = PlumbBobDistort(c.distortion, p_C.x() / p_C.z(), p_C.y() / p_C.z());
  EXPECT_NEAR(c.fx * xd.x() + c.cx, img[0].x, 1e-9);
  EXPECT_NEAR(c.fy * xd.y() + c.cy, img[0].y, 1e-9);
}

}  // namespace
}  // namespace fpr::vision
