// The hover thrusts of fpr::model::ComputeStaticThrusts, applied as forces at
// the quadrotors in MuJoCo, must hold the robot still: zero acceleration.
#include <gtest/gtest.h>

#include <random>

#include "../support/random_robot.h"
#include "fpr/model/statics.h"
#include "fpr/sim/mjcf.h"
#include "fpr/sim/mujoco_model.h"

namespace fpr::sim {
namespace {

void ExpectStaticInMujoco(const model::RobotDescription& robot, const Eigen::VectorXd& q) {
  const model::RobotModel model(robot);
  const model::StaticThrusts hover = model::ComputeStaticThrusts(model, q);
  EXPECT_LT(hover.residual, 1e-9);

  MujocoModel mj(BuildPointMassMjcf(robot));
  mjModel* m = mj.model();
  mjData* d = mj.data();
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = q(i);
  for (int i = 0; i < m->nv; ++i) d->qvel[i] = 0.0;
  for (int i = 0; i < model.num_legs(); ++i) {
    const int body = mj_name2id(m, mjOBJ_BODY, ("quadrotor" + std::to_string(i)).c_str());
    ASSERT_GE(body, 0);
    for (int k = 0; k < 3; ++k) d->xfrc_applied[6 * body + k] = hover.f(3 * i + k);
  }
  mj_forward(m, d);
  const Eigen::VectorXd qacc = Eigen::Map<const Eigen::VectorXd>(d->qacc, m->nv);
  EXPECT_LT(qacc.cwiseAbs().maxCoeff(), 1e-9) << qacc.transpose();

  // Without the thrusts it falls at g.
  for (int i = 0; i < 6 * m->nbody; ++i) d->xfrc_applied[i] = 0.0;
  mj_forward(m, d);
  EXPECT_NEAR(d->qacc[2], -model::kGravity, 1e-9);

  // Vertical thrust carries the whole weight.
  double vertical = 0.0;
  for (int i = 0; i < model.num_legs(); ++i) vertical += hover.f(3 * i + 2);
  EXPECT_NEAR(vertical, robot.TotalMass() * model::kGravity, 1e-9);
}

TEST(StaticThrusts, HoldThePrototypeStillInMujoco) {
  const model::RobotDescription robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  const model::RobotModel model(robot);
  ExpectStaticInMujoco(robot, model.NominalConfiguration());
  // Symmetric robot at a symmetric configuration: equal thrusts.
  const model::StaticThrusts hover = model::ComputeStaticThrusts(model, model.NominalConfiguration());
  EXPECT_NEAR(hover.magnitude(0), hover.magnitude(1), 1e-9);
  EXPECT_NEAR(hover.magnitude(0), hover.magnitude(2), 1e-9);
}

TEST(StaticThrusts, HoldRandomRobotsStillInMujoco) {
  std::mt19937 rng(5);
  for (int n : {3, 4, 5}) {
    const model::RobotDescription robot = test::RandomRobot(n, rng);
    const model::RobotModel model(robot);
    Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    // Keep the platform near level so that hovering is physically sensible.
    q.segment<4>(3) << 1.0, 0.05, -0.03, 0.2;
    q.segment<4>(3).normalize();
    ExpectStaticInMujoco(robot, q);
  }
}

}  // namespace
}  // namespace fpr::sim
