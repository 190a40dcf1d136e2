// Once a ModelWorkspace exists, the model's functions must not touch the heap:
// they run in the 50 Hz control loop (STYLE.md 4). This test is compiled
// together with the model sources with EIGEN_RUNTIME_NO_MALLOC, so that any
// Eigen heap allocation inside them aborts while allocation is disallowed.
#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "this test must be compiled with EIGEN_RUNTIME_NO_MALLOC"
#endif

#include <gtest/gtest.h>

#include <random>

#include "../support/random_robot.h"
#include "fpr/model/robot_model.h"

namespace fpr::model {
namespace {

class NoMalloc {
 public:
  NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

TEST(NoAllocationDeathTest, TheGuardIsLive) {
  // Proves the check can fail: an Eigen allocation under the guard aborts.
  EXPECT_DEATH(
      {
        NoMalloc guard;
        Eigen::VectorXd v(32);
        v.setZero();
      },
      "");
}

// in_plane_is_singular: the robot's legs lie in the platform plane at theta = 0
// with axes tangent to the joint circle, which is singular (robot_model_test).
void RunWithoutAllocation(const RobotModel& model, std::mt19937& rng, bool in_plane_is_singular) {
  ModelWorkspace ws(model);
  const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
  const Eigen::VectorXd nu = test::RandomVelocity(model, rng);
  Eigen::VectorXd q_next(model.nq());
  Eigen::VectorXd nu_fkm(model.nv());
  Eigen::VectorXd tau(model.nv());
  Eigen::VectorXd v(3 * model.num_legs());
  Eigen::VectorXd f = Eigen::VectorXd::Ones(3 * model.num_legs());
  // Warm-up outside the guard, then the loop body under it.
  model.ComputeKinematics(q, ws);
  {
    NoMalloc guard;
    for (int k = 0; k < 3; ++k) {
      model.ComputeIgm(q, ws);
      model.ComputeKinematics(q, ws);
      v.noalias() = ws.J * nu;
      const FkmResult r = model.ComputeFkm(v, ws, nu_fkm);
      ASSERT_TRUE(r.ok());
      model.ComputeDynamics(q, nu, ws);
      RobotModel::ActuationWrench(ws.J, f, tau);
      model.Integrate(q, nu, 0.02, q_next);
      EXPECT_GT(RobotModel::KineticEnergy(nu, ws), 0.0);
    }
  }
  EXPECT_LT((nu_fkm - nu).norm(), 1e-8);
  // The singular branch (SVD, truncated pseudo-inverse) is allocation-free too.
  Eigen::VectorXd q_flat = q;
  q_flat.tail(model.num_legs()).setZero();
  model.ComputeKinematics(q_flat, ws);
  {
    NoMalloc guard;
    const FkmResult r = model.ComputeFkm(v, ws, nu_fkm);
    if (in_plane_is_singular) {
      EXPECT_FALSE(r.ok());
    }
  }
}

TEST(NoAllocation, ModelFunctionsDoNotAllocateForThreeAndFourLegs) {
  std::mt19937 rng(9);
  RunWithoutAllocation(RobotModel(LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"))), rng, true);
  RunWithoutAllocation(RobotModel(LoadRobotDescription(test::SourcePath("data/robots/square-4leg.yaml"))), rng, true);
  RunWithoutAllocation(RobotModel(test::RandomRobot(6, rng)), rng, false);
}

}  // namespace
}  // namespace fpr::model
