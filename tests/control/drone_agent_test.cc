// The agent's own modes: camera loss (hold, then the latched
// failsafe), the failsafe flag reaching the peers through zeta, the operator
// command timeout. The flights themselves are in fpr_sim_experiments_test.
#include "fpr/control/drone_agent.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "fpr/control/centralized_controller.h"
#include "fpr/estimation/reconstruction.h"
#include "fpr/model/robot_description.h"
#include "fpr/model/robot_model.h"

namespace fpr::control {
namespace {

constexpr TimeNs kStep = 20'000'000;  // 50 Hz

struct Fixture {
  model::RobotModel model{model::LoadRobotDescription(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml")};
  ControlReference flat;
  DroneMeasurement m;
  Fixture() {
    ControlReference world;
    world.q_d = model.NominalConfiguration();
    world.nu_d = world.nudot_d = world.tau_e_d = Eigen::VectorXd::Zero(model.nv());
    flat = world;
    FlatReferenceFromWorld(world, flat);
    // Drone 0 where the nominal configuration puts it, level.
    model::ModelWorkspace ws(model);
    model.ComputeIgm(model.NominalConfiguration(), ws);
    m.X_PB.translation() = ws.p_WB.segment<3>(0);
  }
  // Peers 1 and 2 fresh at t.
  void Peers(DroneAgent& a, TimeNs t, bool failsafe = false, double thrust_n = 5) {
    for (int j : {1, 2}) {
      InformationVector z;
      z.drone = j;
      z.t_ns = t;
      z.theta = model.description().nominal_leg_angles[static_cast<std::size_t>(j)];
      z.thrust_n = thrust_n;
      z.failsafe = failsafe;
      a.Receive(z);
    }
  }
};

TEST(DroneAgent, CameraLossHoldsThenLatchesTheFailsafe) {
  Fixture f;
  DroneAgentConfig config;  // camera_hold_s = 1
  DroneAgent a(f.model, 0, config);
  TimeNs t = 0;
  for (int k = 0; k < 10; ++k, t += kStep) {
    f.Peers(a, t);
    ASSERT_EQ(a.Step(t, f.m, f.flat), ControlStatus::kOk);
  }
  EXPECT_FALSE(a.mode().holding);
  // The marker lost: held for camera_hold_s, the failsafe after.
  f.m.relative_pose_tracking = false;
  int held_without_failsafe = 0;
  for (int k = 0; k < 60; ++k, t += kStep) {
    f.Peers(a, t);
    a.Step(t, f.m, f.flat);
    EXPECT_TRUE(a.mode().holding);
    if (!a.mode().failsafe) ++held_without_failsafe;
  }
  EXPECT_EQ(held_without_failsafe, 51);  // 1 s at 50 Hz, and the step that reaches it
  EXPECT_TRUE(a.mode().failsafe);
  EXPECT_TRUE(a.zeta().failsafe);  // asked of the peers
  // The marker back: no longer holding, the failsafe stays (a landing).
  f.m.relative_pose_tracking = true;
  f.Peers(a, t);
  a.Step(t, f.m, f.flat);
  EXPECT_FALSE(a.mode().holding);
  EXPECT_TRUE(a.mode().failsafe);
  EXPECT_EQ(a.holding_steps(), 60);
}

TEST(DroneAgent, APeersFailsafeFlagIsFollowedOnlyWhenFresh) {
  Fixture f;
  DroneAgent a(f.model, 0, DroneAgentConfig{});
  f.Peers(a, 0, /*failsafe=*/true);
  // Stale by the time of the step (older than peer_timeout_s): ignored.
  a.Step(5 * kStep + kStep, f.m, f.flat);
  EXPECT_FALSE(a.mode().failsafe);
  EXPECT_EQ(a.mode().stale_peers, 2);
  f.Peers(a, 7 * kStep, true);
  a.Step(7 * kStep, f.m, f.flat);
  EXPECT_TRUE(a.mode().failsafe);
  EXPECT_FALSE(a.zeta().failsafe);  // not its own: it does not ask again
}

TEST(DroneAgent, AStaleOperatorCommandIsHeldWithZeroVelocity) {
  Fixture f;
  DroneAgentConfig config;  // operator_timeout_s = 0.5
  DroneAgent a(f.model, 0, config);
  a.Step(0, f.m);  // none yet: the nominal configuration, held
  EXPECT_TRUE(a.mode().operator_stale);
  OperatorCommand c;
  c.t_ns = kStep;
  c.reference = f.flat;
  c.reference.nu_d(0) = 0.3;  // 0.3 m/s along x_H
  a.ReceiveOperator(c);
  f.Peers(a, 2 * kStep);
  a.Step(2 * kStep, f.m);
  EXPECT_FALSE(a.mode().operator_stale);
  const Eigen::Vector3d f_moving = a.thrust_forces().segment<3>(0);
  // 0.6 s later with nothing new: held, the velocity command dropped.
  const TimeNs late = kStep + 600'000'000;
  f.Peers(a, late);
  a.Step(late, f.m);
  EXPECT_TRUE(a.mode().operator_stale);
  EXPECT_EQ(a.operator_stale_steps(), 2);
  EXPECT_GT((a.thrust_forces().segment<3>(0) - f_moving).norm(), 1e-3);  // the law no longer pushes along x
  // A late or malformed command is ignored.
  OperatorCommand old = c;
  old.t_ns = 0;
  a.ReceiveOperator(old);
  OperatorCommand wrong;
  wrong.t_ns = late + kStep;
  wrong.reference.q_d = Eigen::VectorXd::Zero(3);
  a.ReceiveOperator(wrong);
  a.Step(late + kStep, f.m);
  EXPECT_TRUE(a.mode().operator_stale);
}

// Touchdown is held force for land_time_s of flight time, not a count of
// steps: at 50 and 200 Hz the agent lands at the same time. In the failsafe
// with peers reporting 1 N of thrust, the observer sees the ground carrying
// the robot (its upward force estimate rises past land_force_n).
TEST(DroneAgent, TouchdownIsHeldForceOverTimeAtAnyControlRate) {
  Fixture f;
  const auto land_time = [&](TimeNs step) {
    DroneAgentConfig config;
    DroneAgent a(f.model, 0, config);
    double crossed = -1;
    for (TimeNs t = 0; t < 3'000'000'000; t += step) {
      for (int j : {1, 2}) {
        InformationVector z;
        z.drone = j;
        z.t_ns = t;
        z.theta = f.model.description().nominal_leg_angles[static_cast<std::size_t>(j)];
        z.thrust_n = 1;
        z.failsafe = true;
        a.Receive(z);
      }
      a.Step(t, f.m, f.flat);
      EXPECT_TRUE(a.mode().failsafe);
      if (crossed < 0 && a.wrench_estimate()(2) > config.land_force_n) crossed = SecondsFromNs(t);
      if (a.mode().landed) {
        std::printf("control period %.0f ms: force above %.1f N from %.3f s, landed at %.3f s\n",
                    1e3 * SecondsFromNs(step), config.land_force_n, crossed, SecondsFromNs(t));
        EXPECT_GE(SecondsFromNs(t) - crossed, config.land_time_s - 1e-9);
        return SecondsFromNs(t);
      }
    }
    ADD_FAILURE() << "never landed at a period of " << step << " ns";
    return -1.0;
  };
  const double at_50 = land_time(kStep), at_200 = land_time(kStep / 4);
  EXPECT_NEAR(at_50, at_200, 0.03);  // within a 50 Hz step and the observer's discretization
}

// The operator's landing is the failsafe's descent and touchdown without the
// failsafe: every drone is told to land, none asks its peers to. With peers
// at 1 N (the ground carries the robot) it lands as the failsafe would.
TEST(DroneAgent, TheOperatorsLandingDescendsAndTouchesDownWithoutTheFailsafeFlag) {
  Fixture f;
  DroneAgent landing(f.model, 0, DroneAgentConfig{});
  DroneAgent flying(f.model, 0, DroneAgentConfig{});
  landing.Land();
  bool landed = false;
  for (TimeNs t = 0; t < 3'000'000'000 && !landed; t += kStep) {
    for (DroneAgent* a : {&landing, &flying}) {
      f.Peers(*a, t, false, /*thrust_n=*/1);
      a->Step(t, f.m, f.flat);
    }
    EXPECT_TRUE(landing.mode().landing);
    EXPECT_FALSE(landing.mode().failsafe);
    EXPECT_FALSE(landing.zeta().failsafe);
    EXPECT_FALSE(flying.mode().landed) << "without Land, the same inputs do not land it";
    landed = landing.mode().landed;
  }
  EXPECT_TRUE(landed);
  EXPECT_NEAR(landing.zeta().thrust_n, DroneAgentConfig{}.limits.min_thrust_n, 1e-9) << "landed: minimum thrust";
}

// The decentralized law is the centralized one computed on board (paper
// section 4): with fresh peers and exact inputs, each agent's f_i and its
// autopilot command equal the centralized controller's on the same state, at
// tilted, moving and yawed states (platform yaw far from 0, every autopilot
// with its own yaw offset, nu != 0, a desired horizontal velocity with a yaw
// rate and a desired wrench), over several steps so that the observer (eq. 9)
// runs on the thrusts exchanged in zeta. The platform's yaw is held between
// the steps: the agents neglect the rotation of H (FlatReferenceFromWorld),
// the centralized controller in W has no such term to neglect.
// Issue 30's leg rates (velocity_from_geometry): the robot at rest, each
// drone's body velocity off by its own constant 5 cm/s (the autopilot's slow
// drift without motion capture), its relative motion (the filter's v_PB_P)
// zero. Eq. 6 turns the errors into leg rates that stay; the complementary
// filter takes them out within a few time constants, and the platform's
// rotation rate falls with them.
TEST(DroneAgent, TheVelocityFromGeometryTakesTheDriftOutOfTheLegRates) {
  Fixture f;
  const int n = f.model.num_legs();
  model::ModelWorkspace ws(f.model);
  f.model.ComputeIgm(f.model.NominalConfiguration(), ws);
  const Eigen::Vector3d error[3] = {{0.05, 0, 0}, {0, -0.05, 0}, {0, 0, 0.05}};
  const auto fly = [&](bool from_geometry, double seconds) {
    DroneAgentConfig config = AgentConfigFor(f.model.description());
    config.velocity_from_geometry = from_geometry;
    std::vector<DroneAgent> agents;
    agents.reserve(3);
    for (int i = 0; i < n; ++i) agents.emplace_back(f.model, i, config);
    std::vector<DroneMeasurement> m(3);
    for (int i = 0; i < n; ++i) {
      m[static_cast<std::size_t>(i)].X_PB.translation() = ws.p_WB.segment<3>(3 * i);
      m[static_cast<std::size_t>(i)].v_WB_B = error[i];
    }
    const int steps = static_cast<int>(seconds * 50);
    for (int k = 1; k <= steps; ++k) {
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(agents[static_cast<std::size_t>(i)].Step(k * kStep, m[static_cast<std::size_t>(i)]),
                  ControlStatus::kOk);
      }
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j)
          agents[static_cast<std::size_t>(j)].Receive(agents[static_cast<std::size_t>(i)].zeta());
      }
    }
    return Eigen::VectorXd(agents[0].nu_H());
  };
  const Eigen::VectorXd fkm = fly(false, 6.0), early = fly(true, 0.2), late = fly(true, 6.0);
  std::printf("leg rates (rad/s): eq. 6 %.4f, from geometry after 0.2 s %.4f, after 6 s %.5f; w_WP %.4f -> %.5f\n",
              fkm.tail(n).norm(), early.tail(n).norm(), late.tail(n).norm(), fkm.segment<3>(3).norm(),
              late.segment<3>(3).norm());
  EXPECT_GT(fkm.tail(n).norm(), 0.03) << "5 cm/s per drone reaches eq. 6's leg rates";
  EXPECT_GT(early.tail(n).norm(), 0.5 * fkm.tail(n).norm()) << "a slow filter: the first steps are eq. 6's";
  EXPECT_LT(late.tail(n).norm(), 0.01 * fkm.tail(n).norm()) << "after 6 time constants the drift is out";
  EXPECT_LT(late.segment<3>(3).norm(), fkm.segment<3>(3).norm());
}

TEST(DroneAgent, EqualsTheCentralizedLawOnExactInputs) {
  const model::RobotModel model(
      model::LoadRobotDescription(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml"));
  const int n = model.num_legs();
  CentralizedControllerConfig cc;
  cc.impedance = VelocityLevel(ImpedanceGains{});  // what the drones run: no position or yaw stiffness
  cc.limits.max_tilt_rad = 1.5;                    // no saturation: the laws must agree on f itself
  cc.thrust_curve_factor = 0.3;
  CentralizedController central(model, cc);
  const DroneAgentConfig ac = DroneAgentConfig::FromController(cc);
  std::vector<DroneAgent> agents;
  agents.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) agents.emplace_back(model, i, ac);

  constexpr double kYawP = 2.3;                   // rad, the platform's yaw in W
  const double yaw_offset[3] = {0.7, -1.9, 2.6};  // O_i against W
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0, 1);
  model::ModelWorkspace ws(model);
  std::vector<QuadrotorMeasurement> quads(static_cast<std::size_t>(n));
  std::vector<InformationVector> zetas(static_cast<std::size_t>(n));
  double worst_f = 0, worst_q = 0, worst_thrust = 0, worst_observer = 0;
  for (int k = 0; k < 8; ++k) {
    const TimeNs t = (k + 1) * kStep;
    // The state: tilted platform at yaw kYawP, legs apart, everything moving.
    const Eigen::Vector3d rpy_P(0.12 + 0.01 * k, -0.08 + 0.005 * k, kYawP);
    Eigen::VectorXd q = model.NominalConfiguration(PoseFromPositionQuaternion(
        Eigen::Vector3d(0.4, -0.2 + 0.01 * k, 1.5), Eigen::Quaterniond(RotationFromRollPitchYaw(rpy_P))));
    q.tail(n) << 0.80 + 0.01 * k, 0.95, 0.88 - 0.005 * k;
    Eigen::VectorXd nu(model.nv());
    for (int j = 0; j < model.nv(); ++j) nu(j) = 0.3 * gauss(rng);
    // The reference in W: its yaw the platform's (zero yaw stiffness: only
    // its rate counts), a horizontal velocity, a yaw rate, a wrench.
    ControlReference world;
    world.q_d = model.NominalConfiguration(PoseFromPositionQuaternion(
        Eigen::Vector3d(0.5, 0, 1.6), Eigen::Quaterniond(RotationFromRollPitchYaw(Eigen::Vector3d(0.05, 0.1, kYawP)))));
    world.q_d.tail(n) << 0.85, 0.9, 0.87;
    world.nu_d = Eigen::VectorXd::Zero(model.nv());
    world.nu_d.head<3>() << 0.4, -0.25, 0.05;
    world.nu_d(5) = 0.3;  // yaw rate, in P
    world.nudot_d = Eigen::VectorXd::Zero(model.nv());
    world.nudot_d.head<3>() << 0.2, 0.1, 0;
    world.tau_e_d = Eigen::VectorXd::Zero(model.nv());
    world.tau_e_d.head<3>() << 1.5, -2.0, 0.5;
    ControlReference flat = world;
    FlatReferenceFromWorld(world, flat);

    model.ComputeKinematics(q, ws);
    const Pose X_WP = PoseFromPositionQuaternion(q.head<3>(), model::PlatformQuaternion(q));
    const Eigen::VectorXd v_W = ws.J * nu;
    const Eigen::Matrix3d R_HW = Eigen::AngleAxisd(-kYawP, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    std::vector<DroneMeasurement> m(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      // Each quadrotor tilted its own way, facing roughly the platform.
      const Eigen::Matrix3d R_WB =
          RotationFromRollPitchYaw(Eigen::Vector3d(0.1 * (i + 1), -0.07 * i + 0.02 * k, 1.0 + 2.0 * i));
      Pose X_WB = Pose::Identity();
      X_WB.linear() = R_WB;
      X_WB.translation() = ws.p_WB.segment<3>(3 * i);
      const Eigen::Matrix3d R_OW = Eigen::AngleAxisd(yaw_offset[s], Eigen::Vector3d::UnitZ()).toRotationMatrix();
      m[s].X_PB = Compose(Inverse(X_WP), X_WB);
      m[s].rpy_O = RollPitchYawFromRotation(R_OW * R_WB);
      m[s].v_WB_B = R_WB.transpose() * v_W.segment<3>(3 * i);
      quads[s].q_WB = Eigen::Quaterniond(R_WB);
      quads[s].yaw_O = m[s].rpy_O.z();
      // What drone i shares (eq. 28): its leg angle, velocity and attitude in
      // H now, the thrust it commanded at the last step.
      zetas[s].drone = i;
      zetas[s].t_ns = t;
      zetas[s].theta = q(7 + i);
      zetas[s].v_WB_H = R_HW * v_W.segment<3>(3 * i);
      zetas[s].q_HB = Eigen::Quaterniond(R_HW * R_WB);
      zetas[s].thrust_n = k == 0 ? 0.0 : agents[s].zeta().thrust_n;
    }
    ASSERT_EQ(central.Step(t, q, nu, quads, world), ControlStatus::kOk);
    for (int i = 0; i < n; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      for (int j = 0; j < n; ++j) {
        if (j != i) agents[s].Receive(zetas[static_cast<std::size_t>(j)]);
      }
      ASSERT_EQ(agents[s].Step(t, m[s], flat), ControlStatus::kOk);
      EXPECT_EQ(agents[s].mode().stale_peers, 0);
      // Its own f_i, in H, is the centralized f_i (in W) turned by R_HW.
      const Eigen::Vector3d f_central_H = R_HW * central.thrust_forces().segment<3>(3 * i);
      worst_f = std::max(worst_f, (agents[s].thrust_forces().segment<3>(3 * i) - f_central_H).norm());
      // Its autopilot command: the attitude in O_i and the normalized thrust.
      worst_q = std::max(worst_q, RotationAngleBetween(agents[s].command().q_OB, central.commands()[s].q_OB));
      worst_thrust = std::max(worst_thrust, std::abs(agents[s].command().thrust - central.commands()[s].thrust));
      // The observer: the estimate in H against the centralized one turned likewise.
      Eigen::VectorXd est_H = central.wrench_estimate();
      est_H.head<3>() = R_HW * est_H.head<3>();
      worst_observer = std::max(worst_observer, (agents[s].wrench_estimate() - est_H).cwiseAbs().maxCoeff());
      // Its own reconstruction, shared in zeta: the exact values.
      EXPECT_NEAR(agents[s].zeta().theta, q(7 + i), 1e-12);
      EXPECT_LT((agents[s].zeta().v_WB_H - zetas[s].v_WB_H).norm(), 1e-12);
    }
    if (k >= 2) {
      EXPECT_GT(central.wrench_estimate().norm(), 1e-3);  // the observer is not trivially zero
    }
  }
  std::printf("agent vs centralized over 8 steps: f %.2g N, attitude %.2g rad, thrust %.2g, observer %.2g\n", worst_f,
              worst_q, worst_thrust, worst_observer);
  EXPECT_LT(worst_f, 1e-9);
  EXPECT_LT(worst_q, 1e-9);
  EXPECT_LT(worst_thrust, 1e-9);
  EXPECT_LT(worst_observer, 1e-9);
}

// No silent degradation: a desired leg angle beyond the robot file's limits
// is clamped (the law then acts as if the limit had been asked, at rest) and
// the step flagged; an FKM below the singularity margin is flagged and counted.
TEST(DroneAgent, LegLimitsHoldAtRunTimeAndASingularFkmIsFlagged) {
  Fixture f;
  const model::RobotDescription& robot = f.model.description();
  DroneAgent a(f.model, 0, DroneAgentConfig{}), b(f.model, 0, DroneAgentConfig{});
  ControlReference beyond = f.flat, at_limit = f.flat;
  beyond.q_d(7) = robot.leg_angle_max + 0.3;
  beyond.nu_d(6) = 0.2;  // and still opening
  at_limit.q_d(7) = robot.leg_angle_max;
  f.Peers(a, 0);
  f.Peers(b, 0);
  ASSERT_EQ(a.Step(0, f.m, beyond), ControlStatus::kOk);
  ASSERT_EQ(b.Step(0, f.m, at_limit), ControlStatus::kOk);
  EXPECT_TRUE(a.mode().legs_limited);
  EXPECT_FALSE(b.mode().legs_limited);
  EXPECT_EQ(a.leg_limited_steps(), 1);
  EXPECT_LT((a.thrust_forces() - b.thrust_forces()).norm(), 1e-12);
  EXPECT_FALSE(a.mode().singular);
  EXPECT_EQ(a.singular_steps(), 0);
  // A robot whose margin every configuration is below: each step flagged.
  model::RobotDescription strict = robot;
  strict.singularity_margin = 100;
  const model::RobotModel strict_model(strict);
  DroneAgent c(strict_model, 0, DroneAgentConfig{});
  for (int k = 0; k < 3; ++k) {
    f.Peers(c, k * kStep);
    c.Step(k * kStep, f.m, f.flat);
    EXPECT_TRUE(c.mode().singular);
  }
  EXPECT_EQ(c.singular_steps(), 3);
}

}  // namespace
}  // namespace fpr::control
