// The wrench observer (eq. 9) on its own: at rest under a known wrench it is
// the first-order filter of that wrench; a repeated or out-of-order stamp is
// rejected and counted, never a restart (the closed-loop checks against
// MuJoCo are in interaction_vs_mujoco_test).
#include "fpr/control/wrench_observer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/random_robot.h"
#include "fpr/model/robot_description.h"

namespace fpr::control {
namespace {

TEST(WrenchObserver, KeepsItsEstimateThroughRepeatedAndOutOfOrderStamps) {
  const model::RobotModel model(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
  model::ModelWorkspace ws(model);
  const Eigen::VectorXd q = model.NominalConfiguration(), nu = Eigen::VectorXd::Zero(model.nv());
  model.ComputeKinematics(q, ws);
  model.ComputeDynamics(q, nu, ws);
  // At rest: the actuation balances gravity less a 4 N load pulling down, so
  // dP/dt = 0 = -g + tau + tau_e with tau_e = (0, 0, -4, ...).
  Eigen::VectorXd tau_e = Eigen::VectorXd::Zero(model.nv());
  tau_e(2) = -4.0;
  const Eigen::VectorXd tau = ws.g - tau_e;
  WrenchObserver observer(model, ObserverGains{});
  const TimeNs step = 20'000'000;
  TimeNs t = 0;
  for (; t <= 3'000'000'000; t += step) observer.Update(t, nu, ws, tau);
  const TimeNs last = t - step;
  const Eigen::VectorXd before = observer.estimate();
  EXPECT_NEAR(before(2), -4.0 * (1 - std::exp(-2.0 * 3.0)), 0.02);  // K_O = 2 on the force
  // The same stamp again, then an older one: rejected, counted, kept.
  EXPECT_EQ(observer.Update(last, nu, ws, tau), before);
  EXPECT_EQ(observer.Update(last - 5 * step, nu, ws, tau), before);
  EXPECT_EQ(observer.rejected_samples(), 2);
  // The next good stamp continues the integral where it was.
  const Eigen::VectorXd& after = observer.Update(last + step, nu, ws, tau);
  EXPECT_LT((after - before).norm(), 0.01);
  EXPECT_LT(after(2), -3.9);
}

}  // namespace
}  // namespace fpr::control
