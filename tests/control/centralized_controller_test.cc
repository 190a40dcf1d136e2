// The centralized baseline on its own: at rest on its reference it holds the
// robot up with exactly the static thrusts (model/statics.h, a least-squares
// solve by SVD, itself checked against MuJoCo), each autopilot gets the
// attitude and normalized thrust that give that force in W whatever its own
// yaw offset, and a displaced platform is pushed back. The agent's equality
// with it is tests/control/drone_agent_test.cc.
#include "fpr/control/centralized_controller.h"

#include <gtest/gtest.h>

#include "fpr/model/robot_description.h"
#include "fpr/model/statics.h"

namespace fpr::control {
namespace {

constexpr TimeNs kStep = 20'000'000;  // 50 Hz

struct Rig {
  model::RobotModel model{model::LoadRobotDescription(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml")};
  int n = model.num_legs();
  // The platform tilted and yawed, its legs apart: no symmetry to hide a sign.
  Eigen::VectorXd q = [this] {
    Eigen::VectorXd x = model.NominalConfiguration(
        PoseFromPositionQuaternion(Eigen::Vector3d(0.3, -0.1, 1.5),
                                   Eigen::Quaterniond(RotationFromRollPitchYaw(Eigen::Vector3d(0.1, -0.06, 2.0)))));
    x.tail(n) << 0.82, 0.95, 0.88;
    return x;
  }();
  ControlReference AtRest() const {
    ControlReference r;
    r.q_d = q;
    r.nu_d = r.nudot_d = r.tau_e_d = Eigen::VectorXd::Zero(model.nv());
    return r;
  }
  // Quadrotors upright-ish, each with its own yaw and its autopilot's own
  // yaw offset (O_i against W).
  std::vector<QuadrotorMeasurement> Quads() const {
    std::vector<QuadrotorMeasurement> m(static_cast<std::size_t>(n));
    const double offset[3] = {0.7, -1.9, 2.6};
    for (int i = 0; i < n; ++i) {
      const Eigen::Matrix3d R_WB = RotationFromRollPitchYaw(Eigen::Vector3d(0.05 * i, -0.04, 1.0 + 2.0 * i));
      m[static_cast<std::size_t>(i)].q_WB = Eigen::Quaterniond(R_WB);
      m[static_cast<std::size_t>(i)].yaw_O = std::remainder(RollPitchYawFromRotation(R_WB).z() + offset[i], 2 * M_PI);
    }
    return m;
  }
};

TEST(CentralizedController, AtRestOnItsReferenceItGivesTheStaticThrusts) {
  const Rig rig;
  CentralizedControllerConfig config;
  config.thrust_curve_factor = 0.3;
  CentralizedController c(rig.model, config);
  const std::vector<QuadrotorMeasurement> quads = rig.Quads();
  ASSERT_EQ(c.Step(kStep, rig.q, Eigen::VectorXd::Zero(rig.model.nv()), quads, rig.AtRest()), ControlStatus::kOk);
  const model::StaticThrusts statics = model::ComputeStaticThrusts(rig.model, rig.q);
  ASSERT_LT(statics.residual, 1e-9);
  EXPECT_LT((c.thrust_forces() - statics.f).norm(), 1e-9) << c.thrust_forces().transpose() << "\n"
                                                          << statics.f.transpose();
  ThrustCurve curve;
  curve.max_thrust_n = config.limits.max_thrust_n;
  curve.model_factor = config.thrust_curve_factor;
  for (int i = 0; i < rig.n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Eigen::Vector3d f = statics.f.segment<3>(3 * i);
    // The autopilot's attitude, taken from O_i back to W by its offset, has
    // its thrust axis along f, and the normalized thrust is |f| on the curve.
    const double yaw_W = RollPitchYawFromRotation(quads[k].q_WB.toRotationMatrix()).z();
    const Eigen::Matrix3d R_WO = Eigen::AngleAxisd(yaw_W - quads[k].yaw_O, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d z_W = R_WO * (c.commands()[k].q_OB * Eigen::Vector3d::UnitZ());
    EXPECT_LT((z_W - f.normalized()).norm(), 1e-9) << "drone " << i;
    EXPECT_NEAR(curve.Newtons(c.commands()[k].thrust), f.norm(), 1e-9) << "drone " << i;
    EXPECT_FALSE(c.attitude_thrusts()[k].saturated()) << "drone " << i;
  }
  EXPECT_EQ(c.saturation_count(), 0);
  EXPECT_LT(c.wrench_estimate().norm(), 1e-12);  // the observer starts at zero
}

TEST(CentralizedController, ADisplacedPlatformIsPushedBack) {
  const Rig rig;
  CentralizedController c(rig.model, CentralizedControllerConfig{});
  ControlReference ref = rig.AtRest();
  ref.q_d.head<3>() += Eigen::Vector3d(0.1, -0.05, 0.08);  // the target 10 cm +x, 5 cm -y, 8 cm up
  ASSERT_EQ(c.Step(kStep, rig.q, Eigen::VectorXd::Zero(rig.model.nv()), rig.Quads(), ref), ControlStatus::kOk);
  const model::StaticThrusts statics = model::ComputeStaticThrusts(rig.model, rig.q);
  Eigen::Vector3d extra = Eigen::Vector3d::Zero();  // the total force beyond holding the robot up
  for (int i = 0; i < rig.n; ++i) extra += (c.thrust_forces() - statics.f).segment<3>(3 * i);
  EXPECT_GT(extra.x(), 0.5);
  EXPECT_LT(extra.y(), -0.25);
  EXPECT_GT(extra.z(), 0.4);
}

TEST(CentralizedController, ThrustsBeyondTheLimitsAreFlaggedAndCounted) {
  const Rig rig;
  CentralizedControllerConfig config;
  config.limits.max_thrust_n = 5.0;  // below what hover needs
  CentralizedController c(rig.model, config);
  ASSERT_EQ(c.Step(kStep, rig.q, Eigen::VectorXd::Zero(rig.model.nv()), rig.Quads(), rig.AtRest()), ControlStatus::kOk);
  for (int i = 0; i < rig.n; ++i) {
    EXPECT_TRUE(c.attitude_thrusts()[static_cast<std::size_t>(i)].thrust_limited) << "drone " << i;
    EXPECT_LE(c.attitude_thrusts()[static_cast<std::size_t>(i)].thrust_n, 5.0 + 1e-12);
  }
  EXPECT_EQ(c.saturation_count(), rig.n);
}

}  // namespace
}  // namespace fpr::control
