// Our M(q) and C(q, nu) nu + g(q) (eq. 7) against MuJoCo's mj_fullM and
// qfrc_bias on an MJCF generated from the same RobotDescription: two
// independent implementations of the same physics (MuJoCo uses its composite
// rigid body algorithm and recursive Newton-Euler; we use body Jacobians).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "../support/random_robot.h"
#include "fpr/model/robot_model.h"
#include "fpr/sim/mjcf.h"
#include "fpr/sim/mujoco_model.h"

namespace fpr::sim {
namespace {

struct Comparison {
  double worst_M = 0.0;     // max |M - M_mj| / max |M_mj|
  double worst_bias = 0.0;  // max |c + g - bias_mj| / max |bias_mj|
  double worst_J = 0.0;     // quadrotor positions / velocities
  int states = 0;
};

Comparison Compare(const model::RobotDescription& robot, int states, std::mt19937& rng) {
  const model::RobotModel model(robot);
  model::ModelWorkspace ws(model);
  MujocoModel mj(BuildPointMassMjcf(robot));
  mjModel* m = mj.model();
  mjData* d = mj.data();
  EXPECT_EQ(m->nq, model.nq());
  EXPECT_EQ(m->nv, model.nv());
  std::vector<mjtNum> fullM(static_cast<std::size_t>(m->nv * m->nv));
  Comparison out;
  for (int k = 0; k < states; ++k) {
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    const Eigen::VectorXd nu = test::RandomVelocity(model, rng, 2.0);
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = q(i);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = nu(i);
    mj_forward(m, d);
    mj_fullM(m, fullM.data(), d->qM);
    const Eigen::MatrixXd M_mj =
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(fullM.data(), m->nv,
                                                                                                 m->nv);
    const Eigen::VectorXd bias_mj = Eigen::Map<const Eigen::VectorXd>(d->qfrc_bias, m->nv);

    model.ComputeKinematics(q, ws);
    model.ComputeDynamics(q, nu, ws);
    const Eigen::VectorXd bias = ws.C * nu + ws.g;
    out.worst_M = std::max(out.worst_M, (ws.M - M_mj).cwiseAbs().maxCoeff() / M_mj.cwiseAbs().maxCoeff());
    out.worst_bias = std::max(out.worst_bias, (bias - bias_mj).cwiseAbs().maxCoeff() / bias_mj.cwiseAbs().maxCoeff());

    // The quadrotor bodies' positions: the kinematic trees agree too.
    for (int i = 0; i < model.num_legs(); ++i) {
      const int body = mj_name2id(m, mjOBJ_BODY, ("quadrotor" + std::to_string(i)).c_str());
      const Eigen::Vector3d p_mj(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
      out.worst_J = std::max(out.worst_J, (p_mj - ws.p_WB.segment<3>(3 * i)).norm());
    }
    ++out.states;
  }
  return out;
}

TEST(DynamicsVsMujoco, PrototypeHundredStates) {
  std::mt19937 rng(1);
  const Comparison c = Compare(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")), 100, rng);
  EXPECT_EQ(c.states, 100);
  EXPECT_LT(c.worst_M, 1e-8);
  EXPECT_LT(c.worst_bias, 1e-8);
  EXPECT_LT(c.worst_J, 1e-12);
  RecordProperty("worst_M_relative_error", std::to_string(c.worst_M));
  RecordProperty("worst_bias_relative_error", std::to_string(c.worst_bias));
  std::printf("ls2n-fpr: worst relative error M %.3g, C nu + g %.3g\n", c.worst_M, c.worst_bias);
}

TEST(DynamicsVsMujoco, FourLegHundredStates) {
  std::mt19937 rng(2);
  const Comparison c = Compare(model::LoadRobotDescription(test::SourcePath("data/robots/square-4leg.yaml")), 100, rng);
  EXPECT_LT(c.worst_M, 1e-8);
  EXPECT_LT(c.worst_bias, 1e-8);
  EXPECT_LT(c.worst_J, 1e-12);
  std::printf("square-4leg: worst relative error M %.3g, C nu + g %.3g\n", c.worst_M, c.worst_bias);
}

TEST(DynamicsVsMujoco, RandomRobotsWithFullInertiasAndTiltedAxes) {
  std::mt19937 rng(3);
  for (int n : {3, 4, 5, 6}) {
    for (int r = 0; r < 5; ++r) {
      const Comparison c = Compare(test::RandomRobot(n, rng), 20, rng);
      EXPECT_LT(c.worst_M, 1e-8) << "n=" << n << " robot " << r;
      EXPECT_LT(c.worst_bias, 1e-8) << "n=" << n << " robot " << r;
      EXPECT_LT(c.worst_J, 1e-12) << "n=" << n << " robot " << r;
    }
  }
}

TEST(MujocoModel, CompileErrorsAreReportedNotFatal) {
  EXPECT_THROW(MujocoModel("<mujoco><worldbody><body><joint type=\"nonsense\"/></body></worldbody></mujoco>"),
               MujocoError);
  EXPECT_THROW(MujocoModel("not xml at all"), MujocoError);
}

TEST(MujocoModel, RuntimeErrorsThrowInsteadOfWaitingForEnter) {
  MujocoModel mj(BuildPointMassMjcf(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"))));
  // Asking for more stack than mjData has raises mju_error inside MuJoCo.
  EXPECT_THROW(mj_stackAlloc(mj.data(), static_cast<int>(mj.data()->nstack + 1)), MujocoError);
}

}  // namespace
}  // namespace fpr::sim
