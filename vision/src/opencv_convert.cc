#include "fpr/vision/opencv_convert.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <vector>

namespace fpr::vision {

cv::Mat ToCv(const Eigen::Matrix3d& R) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = R(r, c);
  }
  return m;
}

cv::Mat ToCv(const Eigen::Vector3d& p) { return (cv::Mat_<double>(3, 1) << p.x(), p.y(), p.z()); }

Pose PoseFromCv(const cv::Mat& rotation, const cv::Mat& t) {
  cv::Mat R = rotation;
  if (rotation.total() == 3) cv::Rodrigues(rotation, R);
  Pose X = Pose::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = R.at<double>(r, c);
    X.translation()(r) = t.at<double>(r);
  }
  return X;
}

cv::Matx33d CvCameraMatrix(const CameraModel& c) { return {c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0}; }

cv::Matx<double, 1, 5> CvDistortion(const CameraModel& c) {
  const auto& d = c.distortion;
  return {d[0], d[1], d[2], d[3], d[4]};
}

void SetIntrinsicsFromCv(const cv::Mat& K, const cv::Mat& distortion, CameraModel& camera) {
  camera.fx = K.at<double>(0, 0);
  camera.fy = K.at<double>(1, 1);
  camera.cx = K.at<double>(0, 2);
  camera.cy = K.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) camera.distortion[static_cast<std::size_t>(i)] = distortion.at<double>(i);
}

std::optional<TargetPose> SolvePlanarTargetPose(const CameraModel& camera, std::span<const Eigen::Vector3d> points_T,
                                                std::span<const Eigen::Vector2d> pixels) {
  if (points_T.size() < 4 || points_T.size() != pixels.size()) return std::nullopt;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (std::size_t j = 0; j < points_T.size(); ++j) {
    obj.emplace_back(points_T[j].x(), points_T[j].y(), points_T[j].z());
    img.emplace_back(pixels[j].x(), pixels[j].y());
  }
  const cv::Matx33d K = CvCameraMatrix(camera);
  const cv::Matx<double, 1, 5> dist = CvDistortion(camera);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(obj, img, K, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE)) return std::nullopt;
  cv::solvePnPRefineLM(obj, img, K, dist, rvec, tvec);
  std::vector<cv::Point2d> back;
  cv::projectPoints(obj, rvec, tvec, K, dist, back);
  double sq = 0;
  for (std::size_t j = 0; j < back.size(); ++j) sq += (back[j] - img[j]).dot(back[j] - img[j]);
  return TargetPose{PoseFromCv(rvec, tvec), std::sqrt(sq / static_cast<double>(back.size()))};
}

}  // namespace fpr::vision
