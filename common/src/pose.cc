#include "fpr/common/pose.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fpr {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

Pose PoseFromPositionQuaternion(const Eigen::Vector3d& p_AB, const Eigen::Quaterniond& q_AB) {
  const double norm = q_AB.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) {
    throw std::invalid_argument("PoseFromPositionQuaternion: quaternion must be finite and non-zero");
  }
  Pose X_AB = Pose::Identity();
  X_AB.linear() = Eigen::Quaterniond(q_AB.coeffs() / norm).toRotationMatrix();
  X_AB.translation() = p_AB;
  return X_AB;
}

PositionQuaternion ToPositionQuaternion(const Pose& X_AB) {
  PositionQuaternion out;
  out.p = X_AB.translation();
  out.q = Eigen::Quaterniond(X_AB.linear()).normalized();
  if (out.q.w() < 0.0) out.q.coeffs() = -out.q.coeffs();
  return out;
}

Pose Inverse(const Pose& X_AB) {
  Pose X_BA = Pose::Identity();
  X_BA.linear() = X_AB.linear().transpose();
  X_BA.translation() = -(X_BA.linear() * X_AB.translation());
  return X_BA;
}

Eigen::Quaterniond QuaternionExp(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  const double half = 0.5 * angle;
  double w;
  double k;  // sin(angle / 2) / angle
  if (angle < 1e-4) {
    // Taylor series; the next terms are below 1e-17 for angle < 1e-4.
    const double a2 = angle * angle;
    w = 1.0 - a2 / 8.0;
    k = 0.5 - a2 / 48.0;
  } else {
    w = std::cos(half);
    k = std::sin(half) / angle;
  }
  return Eigen::Quaterniond(w, k * rotation_vector.x(), k * rotation_vector.y(), k * rotation_vector.z());
}

Eigen::Vector3d QuaternionLog(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest rotation
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();  // sin(angle / 2)
  if (s < 1e-8) {
    // angle = 2 asin(s) ~ 2 s; the vector part already carries the direction.
    return (2.0 / q.w()) * v;
  }
  const double angle = 2.0 * std::atan2(s, q.w());
  return (angle / s) * v;
}

Eigen::Matrix3d SO3RightJacobian(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d K = Skew(phi);
  if (a < 1e-5) return Eigen::Matrix3d::Identity() - 0.5 * K + (1.0 / 6.0) * K * K;
  return Eigen::Matrix3d::Identity() - (1 - std::cos(a)) / (a * a) * K + (a - std::sin(a)) / (a * a * a) * K * K;
}

Eigen::Matrix3d SO3LeftJacobianInverse(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d K = Skew(phi);
  if (a < 1e-5) return Eigen::Matrix3d::Identity() - 0.5 * K + (1.0 / 12.0) * K * K;
  return Eigen::Matrix3d::Identity() - 0.5 * K + (1 / (a * a) - (1 + std::cos(a)) / (2 * a * std::sin(a))) * K * K;
}

Eigen::Matrix3d RotationFromRollPitchYaw(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d RollPitchYawFromRotation(const Eigen::Matrix3d& R) {
  // pitch = -asin(R(3,1)) of eq. (24), computed as atan2(-R(3,1), cos(pitch)) with
  // cos(pitch) from the other two entries of the last row: asin loses half the
  // digits near +-pi/2, atan2 does not.
  const double cp = std::hypot(R(2, 1), R(2, 2));
  const double pitch = std::atan2(-R(2, 0), cp);
  if (cp < 1e-9) {
    // Gimbal lock: R = Rz(yaw) Ry(+-pi/2) Rx(roll) depends on yaw -+ roll only.
    const double yaw = std::atan2(-R(0, 1), R(1, 1));
    return {0.0, pitch, yaw};
  }
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

Eigen::Matrix3d FlatFrameRotation(const Eigen::Matrix3d& R_WA) {
  const double yaw = RollPitchYawFromRotation(R_WA).z();
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

Eigen::Matrix3d TiltInFlatFrame(const Eigen::Matrix3d& R_WA) { return FlatFrameRotation(R_WA).transpose() * R_WA; }

double RotationAngleBetween(const Eigen::Quaterniond& q_a, const Eigen::Quaterniond& q_b) {
  return QuaternionLog(q_a.conjugate() * q_b).norm();
}

}  // namespace fpr
