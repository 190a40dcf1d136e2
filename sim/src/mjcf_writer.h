// Helpers for writing MJCF text (shared by the generators in this folder).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cstdio>
#include <string>

#include "fpr/model/robot_description.h"

namespace fpr::sim::internal {

inline std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

inline std::string Vec(const Eigen::Vector3d& v) { return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()); }

// An <inertial> element from a mass, a centre of mass and a full inertia about it.
// Written as principal moments plus the principal axes' orientation (diaginertia
// and quat) so that the generated file shows the moments a user can check
// against CAD; MuJoCo's fullinertia would be equivalent.
inline std::string Inertial(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& I) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (I + I.transpose()));
  Eigen::Matrix3d V = eig.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);  // a proper rotation
  const Eigen::Quaterniond q(V);
  const Eigen::Vector3d d = eig.eigenvalues();
  return "<inertial pos=\"" + Vec(com) + "\" mass=\"" + Num(mass) + "\" diaginertia=\"" + Vec(d) + "\" quat=\"" +
         Num(q.w()) + " " + Num(q.x()) + " " + Num(q.y()) + " " + Num(q.z()) + "\"/>";
}

// The leg frame L in P at theta = 0: x along the leg's zero direction, y the axis.
inline Eigen::Quaterniond LegFrameAtZero(const model::JointDescription& j) {
  Eigen::Matrix3d R0;
  R0.col(0) = model::LegZeroDirection(j);
  R0.col(1) = j.axis_P.normalized();
  R0.col(2) = R0.col(0).cross(R0.col(1));
  return Eigen::Quaterniond(R0);
}

inline std::string Quat(const Eigen::Quaterniond& q) {
  return Num(q.w()) + " " + Num(q.x()) + " " + Num(q.y()) + " " + Num(q.z());
}

}  // namespace fpr::sim::internal
