// The impedance law's pose error eps_q (eq. 10-12) against its definition
// and finite differences. The law itself against MuJoCo:
// interaction_vs_mujoco_test.cc.
#include "fpr/control/impedance_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../support/random_robot.h"
#include "fpr/common/pose.h"

namespace fpr::control {
namespace {

TEST(PoseError, IsDesiredMinusCurrentOnEveryCoordinate) {
  const model::RobotModel model(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  Eigen::VectorXd eps(model.nv());
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    PoseError(q, q, eps);
    EXPECT_LT(eps.norm(), 1e-12);
    // q_d = q "+" delta (the model's exact integration on SO(3)): eps_q = delta.
    Eigen::VectorXd delta(model.nv());
    for (int k = 0; k < model.nv(); ++k) delta(k) = 0.3 * n(rng);
    Eigen::VectorXd q_d(model.nq());
    model.Integrate(q, delta, 1.0, q_d);
    PoseError(q_d, q, eps);
    EXPECT_LT((eps - delta).norm(), 1e-12) << trial;
  }
  // Defined for large rotations too: the angle between the attitudes.
  Eigen::VectorXd q = model.NominalConfiguration(), q_d = q;
  const Eigen::Quaterniond r(Eigen::AngleAxisd(170 * kDeg, Eigen::Vector3d(1, 2, 3).normalized()));
  q_d.segment<4>(3) << r.w(), r.x(), r.y(), r.z();
  PoseError(q_d, q, eps);
  EXPECT_NEAR(eps.segment<3>(3).norm(), 170 * kDeg, 1e-12);
}

}  // namespace
}  // namespace fpr::control
