#include "fpr/sim/mjcf.h"

#include <Eigen/Eigenvalues>
#include <cstdio>
#include <sstream>

namespace fpr::sim {

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string Vec(const Eigen::Vector3d& v) { return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()); }

// An <inertial> element from a mass, a centre of mass and a full inertia about it.
// Written as principal moments plus the principal axes' orientation (diaginertia
// and quat) so that the generated file shows the moments a user can check
// against CAD; MuJoCo's fullinertia would be equivalent.
std::string Inertial(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& I) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (I + I.transpose()));
  Eigen::Matrix3d V = eig.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);  // a proper rotation
  const Eigen::Quaterniond q(V);
  const Eigen::Vector3d d = eig.eigenvalues();
  return "<inertial pos=\"" + Vec(com) + "\" mass=\"" + Num(mass) + "\" diaginertia=\"" + Vec(d) + "\" quat=\"" +
         Num(q.w()) + " " + Num(q.x()) + " " + Num(q.y()) + " " + Num(q.z()) + "\"/>";
}

}  // namespace

std::string BuildPointMassMjcf(const model::RobotDescription& robot, const MjcfOptions& options) {
  std::ostringstream x;
  x << "<mujoco model=\"" << robot.name << "\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option timestep=\"" << Num(options.timestep) << "\" gravity=\"0 0 "
    << Num(options.gravity ? -model::kGravity : 0.0) << "\" integrator=\"RK4\">\n"
    << "    <flag contact=\"disable\"/>\n"
    << "  </option>\n"
    << "  <worldbody>\n"
    << "    <body name=\"platform\">\n"
    << "      <freejoint name=\"platform\"/>\n"
    << "      " << Inertial(robot.platform_mass, Eigen::Vector3d::Zero(), robot.platform_inertia_P) << "\n";
  for (int i = 0; i < robot.num_legs(); ++i) {
    const model::JointDescription& j = robot.joints[static_cast<std::size_t>(i)];
    // Leg frame at theta = 0: x along the leg's zero direction, y the axis.
    Eigen::Matrix3d R0;
    R0.col(0) = model::LegZeroDirection(j);
    R0.col(1) = j.axis_P.normalized();
    R0.col(2) = R0.col(0).cross(R0.col(1));
    const Eigen::Quaterniond q0(R0);
    x << "      <body name=\"leg" << i << "\" pos=\"" << Vec(j.p_PA) << "\" quat=\"" << Num(q0.w()) << " "
      << Num(q0.x()) << " " << Num(q0.y()) << " " << Num(q0.z()) << "\">\n"
      << "        <joint name=\"theta" << i << "\" type=\"hinge\" axis=\"0 1 0\"/>\n"
      << "        " << Inertial(robot.leg_mass, Eigen::Vector3d(robot.leg_com_distance, 0, 0), robot.leg_inertia_L)
      << "\n"
      << "        <body name=\"quadrotor" << i << "\" pos=\"" << Num(robot.leg_length) << " 0 0\">\n"
      << "          <inertial pos=\"0 0 0\" mass=\"" << Num(robot.quadrotor_mass[static_cast<std::size_t>(i)])
      << "\" diaginertia=\"0 0 0\"/>\n"
      << "        </body>\n"
      << "      </body>\n";
  }
  x << "    </body>\n"
    << "  </worldbody>\n"
    << "</mujoco>\n";
  return x.str();
}

}  // namespace fpr::sim
