// The OpenCV boundary (calib3d's R, t, rvec, tvec, K and distortion
// vectors): the one place the toolkit converts them, so that OpenCV's
// "cam2gripper" / "target2cam" names meet X_AB only at the call sites that
// say which is which, and K and the plumb_bob order are written once.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <span>

#include "fpr/common/pose.h"
#include "fpr/vision/camera_model.h"

namespace fpr::vision {

cv::Mat ToCv(const Eigen::Matrix3d& R);
cv::Mat ToCv(const Eigen::Vector3d& p);
// From a 3x3 rotation, or a rotation vector (3x1, Rodrigues), and a translation.
Pose PoseFromCv(const cv::Mat& rotation, const cv::Mat& t);

// K and (k1, k2, p1, p2, k3) as OpenCV takes them.
cv::Matx33d CvCameraMatrix(const CameraModel& camera);
cv::Matx<double, 1, 5> CvDistortion(const CameraModel& camera);
// calibrateCamera's K (3x3) and distortion (at least 5 coefficients) into
// `camera`'s intrinsics.
void SetIntrinsicsFromCv(const cv::Mat& K, const cv::Mat& distortion, CameraModel& camera);

// The pose X_CT of a planar target whose points (in T) are seen at `pixels`
// (IPPE, refined by Levenberg-Marquardt), and the RMS of its reprojection.
struct TargetPose {
  Pose X_CT = Pose::Identity();
  double rms_px = 0;
};
// Empty with fewer than 4 points, mismatched sizes, or no solution.
std::optional<TargetPose> SolvePlanarTargetPose(const CameraModel& camera, std::span<const Eigen::Vector3d> points_T,
                                                std::span<const Eigen::Vector2d> pixels);

}  // namespace fpr::vision
