// Rigid-body poses and rotations in monogram notation (docs/frames.md).
//
// X_AB is the pose of frame B in frame A: it maps B coordinates to A coordinates,
// so products cancel adjacent letters (X_AC = X_AB * X_BC). R_AB is its rotation
// and p_AB the position of B's origin measured from A's origin, expressed in A.
// Quaternions are Hamilton (Eigen's convention); files write them qw, qx, qy, qz.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>

namespace fpr {

// One degree in radians, the one conversion of the code base: files and
// reports speak degrees (x_deg * kDeg), the code radians (x_rad / kDeg).
inline constexpr double kDeg = std::numbers::pi / 180;

// A rigid transform. Eigen's Isometry keeps the bottom row implicit and has a
// rigid inverse, which is all a pose needs.
using Pose = Eigen::Isometry3d;

// [v]x such that Skew(v) * w == v.cross(w).
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

// X_AB from p_AB and q_AB. q_AB is normalized here; it must not be zero.
Pose PoseFromPositionQuaternion(const Eigen::Vector3d& p_AB, const Eigen::Quaterniond& q_AB);

// The position and unit quaternion of X_AB, with qw >= 0 so that the
// representation is unique (q and -q are the same rotation).
struct PositionQuaternion {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};
PositionQuaternion ToPositionQuaternion(const Pose& X_AB);

// X_AC = X_AB * X_BC, written out for call sites that read better as a function.
inline Pose Compose(const Pose& X_AB, const Pose& X_BC) { return X_AB * X_BC; }

// X_BA from X_AB by the rigid inverse of the paper's eq. (15):
// R_BA = R_AB^T, p_BA = -R_AB^T p_AB.
Pose Inverse(const Pose& X_AB);

// Exponential map on SO(3): the unit quaternion rotating by |rotation_vector|
// radians about rotation_vector's direction. Exact for all angles; uses the
// Taylor series near zero so that the result stays smooth and differentiable.
Eigen::Quaterniond QuaternionExp(const Eigen::Vector3d& rotation_vector);

// Logarithm on SO(3): the rotation vector of q with angle in [0, pi] (the
// shortest rotation; q and -q give the same result). Inverse of QuaternionExp.
Eigen::Vector3d QuaternionLog(const Eigen::Quaterniond& q);

// The Jacobians of the exponential map on SO(3) (Sola, Deray and Atchuthan,
// "A micro Lie theory", eq. 143-146), named J_out_in as manif does:
//   exp(phi + d) = exp(phi) exp(J_r(phi) d)          (right Jacobian)
//   log(exp(d) exp(phi)) = phi + J_l^-1(phi) d        (left Jacobian, inverse)
// to first order in d. J_l(phi) = J_r(-phi). Exact for every angle below pi,
// with the series near zero.
Eigen::Matrix3d SO3RightJacobian(const Eigen::Vector3d& phi);
Eigen::Matrix3d SO3LeftJacobianInverse(const Eigen::Vector3d& phi);

// R = Rz(yaw) * Ry(pitch) * Rx(roll), the convention of the paper's eq. (24).
// rpy = [roll, pitch, yaw] in radians.
Eigen::Matrix3d RotationFromRollPitchYaw(const Eigen::Vector3d& rpy);

// Inverse of RotationFromRollPitchYaw, by eq. (24):
// roll = atan2(R(3,2), R(3,3)), pitch = -asin(R(3,1)), yaw = atan2(R(2,1), R(1,1))
// (1-based as in the paper). pitch is in [-pi/2, pi/2]. At pitch = +-pi/2 roll and
// yaw are not separable; roll is then set to 0 and the whole rotation about z goes
// into yaw.
Eigen::Vector3d RollPitchYawFromRotation(const Eigen::Matrix3d& R);

// The flat frame F of a body A (paper section 3.3): same origin, z up along
// -gravity, x along A's x projected on the horizontal plane. Given R_WA (W z-up),
// returns R_WF = Rz(yaw of A). When A's x axis is vertical the heading comes from
// RollPitchYawFromRotation's convention at pitch = +-pi/2.
Eigen::Matrix3d FlatFrameRotation(const Eigen::Matrix3d& R_WA);

// R_FA, the attitude of A in its own flat frame: Ry(pitch) * Rx(roll) of eq. (23).
Eigen::Matrix3d TiltInFlatFrame(const Eigen::Matrix3d& R_WA);

// Angle in radians of the rotation between two orientations, in [0, pi].
double RotationAngleBetween(const Eigen::Quaterniond& q_a, const Eigen::Quaterniond& q_b);

}  // namespace fpr
