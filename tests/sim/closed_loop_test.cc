// The simulator's closed loop: MuJoCo's robot with rigid quadrotors on ball
// joints and lagging rotors, PX4-like autopilots in their own yawed frames,
// the centralized interaction controller on ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../support/random_robot.h"
#include "fpr/control/impedance_controller.h"
#include "fpr/sim/simulation.h"

namespace fpr::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(ClosedLoop, HoverHoldsPositionAndConfiguration) {
  const model::RobotDescription robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  SimulationConfig config;
  config.controller = ControllerConfigFor(robot);
  Simulation sim(robot, config);
  Eigen::VectorXd q_d = sim.model().NominalConfiguration(
      PoseFromPositionQuaternion(Eigen::Vector3d(0, 0, 1.5), Eigen::Quaterniond::Identity()));
  Eigen::VectorXd q0 = q_d;
  q0.head<3>() += Eigen::Vector3d(0.05, 0, 0.03);
  q0(8) = 46 * kDeg;
  sim.Reset(q0);
  double pos = 0, roll = 0, pitch = 0, leg = 0;
  int n = 0;
  Eigen::VectorXd eps(sim.model().nv());
  sim.Run(
      10.0, [&](double, control::ControlReference& r) { r.q_d = q_d; },
      [&](const SimulationSample& s) {
        if (s.t < 5) return;
        control::PoseError(q_d, s.q, eps);
        const Eigen::Vector3d rpy = RollPitchYawFromRotation(model::PlatformQuaternion(s.q).toRotationMatrix());
        pos += eps.head<3>().squaredNorm();
        roll += rpy.x() * rpy.x();
        pitch += rpy.y() * rpy.y();
        leg += eps.tail(3).squaredNorm() / 3;
        ++n;
      });
  pos = std::sqrt(pos / n);
  roll = std::sqrt(roll / n) / kDeg;
  pitch = std::sqrt(pitch / n) / kDeg;
  leg = std::sqrt(leg / n) / kDeg;
  std::printf("hover, 5-10 s: position %.3g m, roll %.3g, pitch %.3g, legs %.3g deg RMS; saturations %ld\n", pos, roll,
              pitch, leg, sim.autopilot_saturations() + sim.controller().saturation_count());
  EXPECT_LT(pos, 0.02);
  EXPECT_LT(roll, 1.0);
  EXPECT_LT(pitch, 1.0);
  EXPECT_LT(leg, 1.0);
}

}  // namespace
}  // namespace fpr::sim
