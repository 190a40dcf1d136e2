// Poses across the OpenCV boundary (calib3d's R, t and rvec, tvec): the one
// place calibration converts them, so that OpenCV's "cam2gripper" /
// "target2cam" names meet this toolkit's X_AB only at the call sites that
// say which is which.
#pragma once

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "fpr/common/pose.h"

namespace fpr::calib {

inline cv::Mat ToCv(const Eigen::Matrix3d& R) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = R(r, c);
  }
  return m;
}

inline cv::Mat ToCv(const Eigen::Vector3d& p) { return (cv::Mat_<double>(3, 1) << p.x(), p.y(), p.z()); }

// From a 3x3 rotation, or a rotation vector (3x1, Rodrigues), and a translation.
inline Pose PoseFromCv(const cv::Mat& rotation, const cv::Mat& t) {
  cv::Mat R = rotation;
  if (rotation.total() == 3) cv::Rodrigues(rotation, R);
  Pose X = Pose::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = R.at<double>(r, c);
    X.translation()(r) = t.at<double>(r);
  }
  return X;
}

}  // namespace fpr::calib
