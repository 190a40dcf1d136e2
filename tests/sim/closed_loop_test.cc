// The simulator's closed loop: MuJoCo's robot with rigid quadrotors on ball
// joints and lagging rotors, PX4-like autopilots in their own yawed frames,
// the centralized interaction controller on ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../support/random_robot.h"
#include "fpr/common/config.h"
#include "fpr/control/impedance_controller.h"
#include "fpr/sim/simulation.h"
#include "fpr/io/camera_io.h"

namespace fpr::sim {
namespace {

// The thrust model (PX4's THR_MDL_FAC) is the robot file's for the autopilots,
// the centralized controller and the agents; a controller configured with
// another curve is refused, not flown.
TEST(ClosedLoop, TheThrustModelIsTheRobotFilesForAutopilotsAndControllers) {
  model::RobotDescription robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  EXPECT_EQ(robot.thrust_model_factor, 0.3);  // the shipped file's
  robot.thrust_model_factor = 0.45;
  EXPECT_EQ(ControllerConfigFor(robot).thrust_curve_factor, 0.45);
  EXPECT_EQ(AgentConfigFor(robot).thrust_curve_factor, 0.45);
  const Px4LikeVehicle v(VehicleParams{}, robot.thrust_min, robot.thrust_max, robot.thrust_model_factor);
  EXPECT_EQ(v.thrust_curve().model_factor, 0.45);
  SimulationConfig config;
  config.controller = ControllerConfigFor(robot);
  EXPECT_NO_THROW(Simulation(robot, config));
  config.controller.thrust_curve_factor = 0.3;
  EXPECT_THROW(Simulation(robot, config), ConfigError);
  config.controller = ControllerConfigFor(robot);
  config.mode = ControllerMode::kDecentralized;
  config.agent = AgentConfigFor(robot);
  EXPECT_NO_THROW(Simulation(robot, config));
  config.agent.thrust_curve_factor = 0;
  EXPECT_THROW(Simulation(robot, config), ConfigError);
}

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

// The decentralized controller: one agent per drone on its own noisy
// measurements (the paper's appendix noise on X_PB, the sensors' on attitude
// and velocity), sharing zeta over the bus.
TEST(ClosedLoop, DecentralizedAgentsHoverOnNoisyTruth) {
  const model::RobotDescription robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  SimulationConfig config;
  config.controller = ControllerConfigFor(robot);
  config.agent = AgentConfigFor(robot);
  config.mode = ControllerMode::kDecentralized;
  Simulation sim(robot, config);
  const Eigen::VectorXd q_d = sim.model().NominalConfiguration(
      PoseFromPositionQuaternion(Eigen::Vector3d(0, 0, 1.5), Eigen::Quaterniond::Identity()));
  sim.Reset(q_d);
  double roll = 0, pitch = 0, leg = 0, drift = 0;
  int n = 0;
  sim.Run(
      20.0, [&](double, control::ControlReference& r) { r.q_d = q_d; },
      [&](const SimulationSample& s) {
        if (s.t < 2) return;
        const Eigen::Vector3d rpy = RollPitchYawFromRotation(model::PlatformQuaternion(s.q).toRotationMatrix());
        roll += rpy.x() * rpy.x();
        pitch += rpy.y() * rpy.y();
        leg += (s.q.tail(3) - q_d.tail(3)).squaredNorm() / 3;
        drift = std::max(drift, (s.q.head<3>() - q_d.head<3>()).norm());
        ++n;
      });
  roll = std::sqrt(roll / n) / kDeg;
  pitch = std::sqrt(pitch / n) / kDeg;
  leg = std::sqrt(leg / n) / kDeg;
  std::printf(
      "decentralized hover, noisy truth, 2-20 s: roll %.2f, pitch %.2f, legs %.2f deg RMS; largest drift "
      "%.2f m; bus %ld delivered\n",
      roll, pitch, leg, drift, sim.bus().delivered());
  EXPECT_LT(roll, 3.0);
  EXPECT_LT(pitch, 3.0);
  EXPECT_LT(leg, 3.0);
  EXPECT_LT(drift, 1.0);  // position is not fed back on board: it may drift, slowly
}

// A hover of `seconds` from the nominal configuration at (0, 0, 1.5) m
// moved by `offset`, the reference staying there: the platform's q per
// control step.
std::vector<Eigen::VectorXd> HoverFrom(const model::RobotDescription& robot, SimulationConfig config,
                                       const Eigen::Vector3d& offset, double seconds) {
  config.controller = ControllerConfigFor(robot);
  config.agent = AgentConfigFor(robot);
  Simulation sim(robot, config);
  const Eigen::VectorXd q_d = sim.model().NominalConfiguration(
      PoseFromPositionQuaternion(Eigen::Vector3d(0, 0, 1.5), Eigen::Quaterniond::Identity()));
  Eigen::VectorXd q0 = q_d;
  q0.head<3>() += offset;
  sim.Reset(q0);
  std::vector<Eigen::VectorXd> qs;
  sim.Run(
      seconds, [&](double, control::ControlReference& r) { r.q_d = q_d; },
      [&](const SimulationSample& s) { qs.push_back(s.q); });
  if (config.estimation == EstimationMode::kVision) {
    long detected = 0;
    for (int i = 0; i < sim.model().num_legs(); ++i) detected += sim.camera_counters(i).detected;
    EXPECT_GT(detected, 3 * (20 * seconds - 5));  // 20 Hz each, less the first in flight
  }
  return qs;
}

// The largest difference between two runs, the second's position taken back by `shift`.
double LargestShiftedDifference(const std::vector<Eigen::VectorXd>& at, const std::vector<Eigen::VectorXd>& away,
                                const Eigen::Vector3d& shift) {
  EXPECT_EQ(at.size(), away.size());
  double worst = 0;
  for (std::size_t k = 0; k < std::min(at.size(), away.size()); ++k) {
    Eigen::VectorXd d = away[k] - at[k];
    d.head<3>() -= shift;
    worst = std::max(worst, d.cwiseAbs().maxCoeff());
  }
  return worst;
}

// No ground truth reaches the agents: moved 5 m away from the reference
// position, they fly exactly as at it (nothing on board observes the
// platform's position), while the centralized controller, on the true
// state, flies back.
TEST(ClosedLoop, TheAgentsUseNoGroundTruthPosition) {
  const model::RobotDescription robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  const Eigen::Vector3d shift(5, -3, 0);
  SimulationConfig config;
  config.mode = ControllerMode::kDecentralized;
  const double worst = LargestShiftedDifference(HoverFrom(robot, config, Eigen::Vector3d::Zero(), 5.0),
                                                HoverFrom(robot, config, shift, 5.0), shift);
  std::printf("decentralized, 5 m away: largest difference from the run at the reference %.2g\n", worst);
  EXPECT_LT(worst, 1e-6);
  // The centralized controller sees the true position and flies back towards the reference.
  config.mode = ControllerMode::kCentralized;
  const auto central = HoverFrom(robot, config, Eigen::Vector3d(0.5, -0.3, 0), 5.0);
  EXPECT_LT((central.back().head<3>() - Eigen::Vector3d(0, 0, 1.5)).norm(), 0.1);
}

// The same with vision in the loop: each agent's inputs are its rendered
// frames, gyro, attitude and body velocity, none of which depends on where
// the robot is in W; 5 m away the agents fly as at the reference.
TEST(ClosedLoop, TheVisionAgentsUseNoGroundTruthPosition) {
  const model::RobotDescription robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  const Eigen::Vector3d shift(5, -3, 0);
  SimulationConfig config;
  config.mode = ControllerMode::kDecentralized;
  config.estimation = EstimationMode::kVision;
  config.cameras.camera = io::LoadCameraInfoYaml(test::SourcePath("data/cameras/rpi-v2-640x480.yaml"));
  const double worst = LargestShiftedDifference(HoverFrom(robot, config, Eigen::Vector3d::Zero(), 3.0),
                                                HoverFrom(robot, config, shift, 3.0), shift);
  std::printf("vision agents, 5 m away: largest difference from the run at the reference %.2g\n", worst);
  EXPECT_LT(worst, 1e-6);  // measured 7e-15: the same images, the same detections
}

// Faults on the network between the agents: 20 % loss with 40 ms
// latency, and a 2 s blackout of every message; the robot keeps flying.
TEST(ClosedLoop, DecentralizedAgentsSurviveLossLatencyAndABlackout) {
  const model::RobotDescription robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  struct Case {
    const char* name;
    BusConfig bus;
  };
  BusConfig lossy;
  lossy.latency_s = 0.04;
  lossy.jitter_s = 0.01;
  lossy.loss = 0.2;
  BusConfig blackout;
  blackout.blackouts.push_back({5.0, 7.0, -1});
  for (const Case& c : {Case{"20 % loss, 40 ms latency", lossy}, Case{"2 s blackout", blackout}}) {
    SimulationConfig config;
    config.controller = ControllerConfigFor(robot);
    config.agent = AgentConfigFor(robot);
    config.mode = ControllerMode::kDecentralized;
    config.bus = c.bus;
    Simulation sim(robot, config);
    const Eigen::VectorXd q_d = sim.model().NominalConfiguration(
        PoseFromPositionQuaternion(Eigen::Vector3d(0, 0, 1.5), Eigen::Quaterniond::Identity()));
    sim.Reset(q_d);
    double worst_tilt = 0, lowest = 10, roll = 0;
    int n = 0;
    sim.Run(
        12.0, [&](double, control::ControlReference& r) { r.q_d = q_d; },
        [&](const SimulationSample& s) {
          const Eigen::Vector3d rpy = RollPitchYawFromRotation(model::PlatformQuaternion(s.q).toRotationMatrix());
          worst_tilt = std::max(worst_tilt, std::max(std::abs(rpy.x()), std::abs(rpy.y())) / kDeg);
          lowest = std::min(lowest, s.q(2));
          if (s.t >= 2) {
            roll += rpy.x() * rpy.x();
            ++n;
          }
        });
    long stale = 0;
    for (const onboard::DroneNode& node : sim.nodes()) stale += node.agent().stale_peer_steps();
    std::printf(
        "%s: worst tilt %.2f deg, roll %.2f deg RMS, lowest platform %.2f m; %ld lost, %ld peer-steps on "
        "desired values\n",
        c.name, worst_tilt, std::sqrt(roll / n) / kDeg, lowest, sim.bus().lost(), stale);
    EXPECT_LT(worst_tilt, 10.0) << c.name;
    EXPECT_GT(lowest, 1.0) << c.name;  // not fallen
    if (!c.bus.blackouts.empty()) {
      // 2 s, less the 0.1 s timeout, per drone and peer: the non-communicating mode ran.
      EXPECT_GT(stale, 2 * 3 * 90) << c.name;
    }
  }
}

// The observer in the whole simulator: the autopilots' attitude loops, the
// rotors' lag and the quadrotors' own inertia are between the law and the
// robot, and the observer uses the commanded thrust along the actual thrust
// axes (as the drones share them, section 4.2).
TEST(ClosedLoop, TheObserverRecoversAConstantExternalWrenchOnEachAxis) {
  const model::RobotDescription robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  SimulationConfig config;
  config.controller = ControllerConfigFor(robot);
  for (int axis = 0; axis < 9; ++axis) {
    Simulation sim(robot, config);
    const Eigen::VectorXd q_d = sim.model().NominalConfiguration(
        PoseFromPositionQuaternion(Eigen::Vector3d(0, 0, 1.5), Eigen::Quaterniond::Identity()));
    sim.Reset(q_d);
    Eigen::VectorXd tau_e = Eigen::VectorXd::Zero(9);
    tau_e(axis) = axis < 3 ? 2.0 : 0.2;  // N, N m
    // Settle 1 s, then the wrench from t = 1 s.
    sim.Run(
        1.0, [&](double, control::ControlReference& r) { r.q_d = q_d; }, nullptr);
    const double k = axis < 3   ? config.controller.observer.position
                     : axis < 6 ? config.controller.observer.orientation
                                : config.controller.observer.leg;
    double worst = 0, worst_other = 0, worst_shape = 0, worst_late = 0;
    sim.Run(
        7.0,
        [&](double, control::ControlReference& r) {
          r.q_d = q_d;
          Eigen::VectorXd q(sim.model().nq()), nu(sim.model().nv());
          sim.world().ReadState(q, nu);
          // The moment is given in P; the world takes it in W.
          const Eigen::Vector3d m_W = model::PlatformQuaternion(q) * Eigen::Vector3d(tau_e.segment<3>(3));
          sim.world().SetPlatformWrench(tau_e.head<3>(), m_W);
          sim.world().SetLegTorques(tau_e.tail(3));
        },
        [&](const SimulationSample& s) {
          // The step came on at t = 1 s: eq. 9 is a first-order filter of it.
          const double ideal = tau_e(axis) * (1 - std::exp(-k * (s.t - 1.0)));
          worst_shape = std::max(worst_shape, std::abs(s.tau_e_hat(axis) - ideal) / std::abs(tau_e(axis)));
          if (s.t < 4.0) return;  // from 3 s after the step
          const Eigen::VectorXd e = s.tau_e_hat - tau_e;
          worst = std::max(worst, std::abs(e(axis)) / std::abs(tau_e(axis)));
          if (s.t >= 7.0) worst_late = std::max(worst_late, std::abs(e(axis)) / std::abs(tau_e(axis)));
          Eigen::VectorXd others = e;
          others(axis) = 0;
          worst_other = std::max(worst_other, others.cwiseAbs().maxCoeff() / std::abs(tau_e(axis)));
        });
    std::printf(
        "axis %d (K_O %.0f): from 3 s after the step, error %.2f %% (ideal filter %.2f %%), other axes %.2f %%; "
        "from 6 s %.2f %%; off the ideal response %.2f %%\n",
        axis, k, 100 * worst, 100 * std::exp(-3 * k), 100 * worst_other, 100 * worst_late, 100 * worst_shape);
    // The bound: 5 % after 3 s. With the authors' K_O = 1 (moments,
    // legs) the ideal first-order filter of eq. 9 is itself at exp(-3) =
    // 4.98 % at 3 s, and the actuators' lag (the observer takes the commanded
    // thrust, as the drones share it) adds to that during the transient: there
    // the bound is the ideal filter's residual plus 1 % of the wrench (with
    // ideal actuators, control_interaction_vs_mujoco_test holds 5 %). Settled
    // (6 s after the step, the ideal filter at 0.25 %), 1 % on every axis.
    EXPECT_LT(worst, std::max(0.05, std::exp(-3 * k) + 0.01)) << "axis " << axis;
    EXPECT_LT(worst_late, 0.01) << "axis " << axis;
    EXPECT_LT(worst_other, 0.03) << "axis " << axis;
  }
}

}  // namespace
}  // namespace fpr::sim
