#include "random_robot.h"

#include <cmath>
#include <numbers>

#include "fpr/common/pose.h"

namespace fpr::test {

namespace {
double Uniform(std::mt19937& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

Eigen::Quaterniond RandomQuaternion(std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
  return q.normalized();
}
}  // namespace

Eigen::Matrix3d RandomInertia(std::mt19937& rng, double lo, double hi) {
  // Principal moments from a mass distribution's second moments s_k > 0:
  // I_x = s_y + s_z etc. satisfy the triangle inequality strictly, by construction.
  const double sx = Uniform(rng, 0.5 * lo, 0.5 * hi);
  const double sy = Uniform(rng, 0.5 * lo, 0.5 * hi);
  const double sz = Uniform(rng, 0.5 * lo, 0.5 * hi);
  const double a = sy + sz, b = sx + sz, c = sx + sy;
  const Eigen::Matrix3d R = RandomQuaternion(rng).toRotationMatrix();
  Eigen::Matrix3d I = R * Eigen::Vector3d(a, b, c).asDiagonal() * R.transpose();
  return 0.5 * (I + I.transpose());
}

model::RobotDescription RandomRobot(int n, std::mt19937& rng) {
  model::RobotDescription d;
  d.name = "random-" + std::to_string(n);
  d.source = "RandomRobot";
  const double radius = Uniform(rng, 0.08, 0.3);
  const double phase = Uniform(rng, 0.0, 2.0 * std::numbers::pi);
  for (int i = 0; i < n; ++i) {
    const double angle = phase + 2.0 * std::numbers::pi * (i + Uniform(rng, -0.15, 0.15)) / n;
    const Eigen::Vector3d r(std::cos(angle), std::sin(angle), 0.0);
    model::JointDescription j;
    j.p_PA = radius * Uniform(rng, 0.8, 1.2) * r + Eigen::Vector3d(0, 0, Uniform(rng, -0.03, 0.03));
    // Tangent axis, then tilted about r by up to 30 degrees.
    const Eigen::Vector3d tangent = Eigen::Vector3d::UnitZ().cross(r);
    const double tilt = Uniform(rng, -0.52, 0.52);
    j.axis_P = (Eigen::AngleAxisd(tilt, r) * tangent).normalized();
    d.joints.push_back(j);
  }
  d.leg_length = Uniform(rng, 0.5, 1.5);
  d.leg_mass = Uniform(rng, 0.03, 0.2);
  d.leg_com_distance = d.leg_length * Uniform(rng, 0.2, 0.8);
  d.leg_inertia_L = RandomInertia(rng, 1e-3, 5e-2);
  d.platform_mass = Uniform(rng, 0.1, 1.0);
  d.platform_inertia_P = RandomInertia(rng, 1e-4, 5e-3);
  for (int i = 0; i < n; ++i) d.quadrotor_mass.push_back(Uniform(rng, 0.8, 1.6));
  d.thrust_min = 0.5;
  d.thrust_max = 30.0;
  d.leg_angle_min = 35.0 * std::numbers::pi / 180.0;
  d.leg_angle_max = 65.0 * std::numbers::pi / 180.0;
  d.nominal_leg_angles.assign(static_cast<std::size_t>(n), 50.0 * std::numbers::pi / 180.0);
  d.singularity_margin = 1e-3;
  return d;
}

Eigen::VectorXd RandomConfiguration(const model::RobotModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.nq());
  q.head<3>() = Eigen::Vector3d(Uniform(rng, -2, 2), Uniform(rng, -2, 2), Uniform(rng, -2, 2));
  const Eigen::Quaterniond quat = RandomQuaternion(rng);
  q.segment<4>(3) << quat.w(), quat.x(), quat.y(), quat.z();
  for (int i = 0; i < model.num_legs(); ++i) q(7 + i) = Uniform(rng, 0.3, 1.3);
  return q;
}

Eigen::VectorXd RandomVelocity(const model::RobotModel& model, std::mt19937& rng, double scale) {
  Eigen::VectorXd nu(model.nv());
  for (Eigen::Index k = 0; k < nu.size(); ++k) nu(k) = Uniform(rng, -scale, scale);
  return nu;
}

std::string SourcePath(const std::string& relative) { return std::string(FPR_SOURCE_DIR) + "/" + relative; }

}  // namespace fpr::test
