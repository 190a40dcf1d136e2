#include "fpr/sim/mjcf.h"

#include "mjcf_writer.h"

#include <sstream>

namespace fpr::sim {

using internal::Inertial;
using internal::Num;
using internal::Vec;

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
    const Eigen::Quaterniond q0 = internal::LegFrameAtZero(j);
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
