// fpr-sim's run in library code: the log's columns and rows read back, the
// metrics on hand-made samples whose figures are known (RMSE after
// metrics_from_s only, crash by tilt, contact force along the platform
// normal, the load estimate's window), and the driver's disturbances on the
// platform.
#include "fpr/sim/scenario_run.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/command.h"
#include "../support/random_robot.h"
#include "fpr/io/csv.h"

namespace fpr::sim {
namespace {

struct Fixture {
  Scenario sc;
  std::unique_ptr<Simulation> sim;
  Eigen::VectorXd q_d;
  Fixture() {
    sc.robot = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
    sc.sim.controller = ControllerConfigFor(sc.robot);
    sc.metrics_from_s = 1.0;
    sim = std::make_unique<Simulation>(sc.robot, sc.sim);
    q_d = sim->model().NominalConfiguration(
        PoseFromPositionQuaternion(Eigen::Vector3d(0, 0, 1.5), Eigen::Quaterniond::Identity()));
  }
  // A sample at t: the truth q_d shifted by dp, the platform tilted by tilt
  // about x, the legs off by dleg.
  SimulationSample Sample(double t, const Eigen::Vector3d& dp, double tilt = 0, double dleg = 0) const {
    SimulationSample s;
    s.t = t;
    s.q_d = q_d;
    s.q = q_d;
    s.q.head<3>() += dp;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()));
    s.q(3) = q.w();
    s.q(4) = q.x();
    s.q(5) = q.y();
    s.q(6) = q.z();
    s.q.tail(3).array() += dleg;
    s.nu = s.nu_d = Eigen::VectorXd::Zero(sim->model().nv());
    s.tau_e_hat = Eigen::VectorXd::Zero(sim->model().nv());
    s.thrust_n = Eigen::VectorXd::Constant(3, 10.0);
    s.quads.resize(3);
    return s;
  }
};

TEST(RunMetrics, TrackingErrorsCountFromMetricsFromOnly) {
  Fixture f;
  RunMetrics m(f.sc, 3, false);
  // Before metrics_from_s: 1 m off (settling, not scored); after: 3 cm and
  // 4 cm off alternately, legs 2 degrees off, 10 degrees of roll.
  for (int k = 0; k < 50; ++k) m.Add(f.Sample(0.02 * k, Eigen::Vector3d(1, 0, 0)), f.q_d.head<3>());
  for (int k = 0; k < 100; ++k) {
    const SimulationSample s =
        f.Sample(1.0 + 0.02 * k, Eigen::Vector3d(0, k % 2 ? 0.03 : 0.04, 0), 10 * kDeg, 2 * kDeg);
    m.Add(s, f.q_d.head<3>());
  }
  EXPECT_NEAR(m.position_rmse_m(), std::sqrt((0.03 * 0.03 + 0.04 * 0.04) / 2), 1e-12);
  EXPECT_NEAR(m.roll_rmse_deg(), 10, 1e-9);
  EXPECT_NEAR(m.pitch_rmse_deg(), 0, 1e-9);
  EXPECT_NEAR(m.leg_rmse_deg(), 2, 1e-9);
  EXPECT_FALSE(m.crashed());
  const nlohmann::json j = m.Json(*f.sim);
  EXPECT_EQ(j["pos_err_rmse_m"].get<double>(), m.position_rmse_m());
  EXPECT_NEAR(j["max_tilt_deg"].get<double>(), 10, 1e-9);
  EXPECT_EQ(j["drones"].size(), 3u);
  EXPECT_FALSE(j.contains("messages"));  // centralized: no network
}

TEST(RunMetrics, ATiltOverSixtyDegreesIsACrashAtItsTime) {
  Fixture f;
  RunMetrics m(f.sc, 3, false);
  m.Add(f.Sample(2.0, Eigen::Vector3d::Zero(), 59 * kDeg), f.q_d.head<3>());
  EXPECT_FALSE(m.crashed());
  m.Add(f.Sample(2.02, Eigen::Vector3d::Zero(), 61 * kDeg), f.q_d.head<3>());
  m.Add(f.Sample(2.04, Eigen::Vector3d::Zero(), 0), f.q_d.head<3>());
  EXPECT_TRUE(m.crashed());
  const nlohmann::json j = m.Json(*f.sim);
  EXPECT_EQ(j["crash_time_s"].get<double>(), 2.02);
  EXPECT_NEAR(j["max_tilt_deg"].get<double>(), 61, 1e-9);
  RunMetrics d(f.sc, 3, false);
  d.Diverged("NaN in the state", 3.5);
  EXPECT_TRUE(d.crashed());
  EXPECT_EQ(d.Json(*f.sim)["diverged"], "NaN in the state");
}

TEST(RunMetrics, ContactForceIsAlongThePlatformNormalInItsWindow) {
  Fixture f;
  f.sc.contact_from_s = 2;
  f.sc.contact_to_s = 4;
  f.sc.contact_force_n = 5;
  RunMetrics m(f.sc, 3, false);
  // The board pushes back on the robot against z_P: the robot applies 6 N
  // along its (tilted) normal in the window, 100 N outside it (not counted).
  const double tilt = 20 * kDeg;
  const Eigen::Vector3d z_P(0, -std::sin(tilt), std::cos(tilt));
  for (int k = 0; k < 300; ++k) {
    SimulationSample s = f.Sample(1.0 + 0.02 * k, Eigen::Vector3d::Zero(), tilt);
    const bool in = s.t >= 2 && s.t <= 4;
    s.board_force_W = -(in ? 6.0 : 100.0) * z_P;
    m.Add(s, f.q_d.head<3>());
  }
  const nlohmann::json j = m.Json(*f.sim);
  EXPECT_NEAR(j["force_mean_n"].get<double>(), 6, 1e-9);
  EXPECT_NEAR(j["force_rmse_n"].get<double>(), 1, 1e-9);
  EXPECT_EQ(j["force_desired_n"].get<double>(), 5);
}

TEST(RunMetrics, TheLoadEstimateIsTheMeanOverFiveSecondsAfterSettling) {
  Fixture f;
  f.sc.sim.world.load = LoadSpec{};
  f.sc.sim.world.load->mass = 0.2;
  f.sc.load_settle_s = 2;
  RunMetrics m(f.sc, 3, false);
  // Picked up at t = 3: the estimate is -1 N before t = 5, then alternates
  // -1.9 / -2.1 N until t = 10, then -9 N (outside the window).
  for (int k = 0; k < 600; ++k) {
    SimulationSample s = f.Sample(0.02 * k, Eigen::Vector3d::Zero());
    s.load_attached = s.t >= 3 - 1e-9;
    s.tau_e_hat(2) = s.t < 5 - 1e-9 ? -1.0 : s.t < 10 - 1e-9 ? (k % 2 ? -1.9 : -2.1) : -9.0;
    m.Add(s, f.q_d.head<3>());
  }
  const nlohmann::json j = m.Json(*f.sim);
  EXPECT_NEAR(j["pickup_time_s"].get<double>(), 3, 1e-9);
  EXPECT_NEAR(j["force_est_n"].get<double>(), -2, 1e-9);
  EXPECT_NEAR(j["force_est_std_n"].get<double>(), 0.1, 1e-6);
  EXPECT_NEAR(j["force_est_window_s"].get<double>(), 5, 0.03);
  EXPECT_NEAR(j["force_true_n"].get<double>(), -0.2 * 9.81, 0.01);
}

TEST(RunLog, ColumnsAndRowsReadBack) {
  Fixture f;
  const std::string dir = test::TempPath("run_log");
  {
    RunLog log(dir, 3, true);
    SimulationSample s = f.Sample(0.5, Eigen::Vector3d(0.1, 0.2, 0.3));
    s.thrust_n(1) = 7.25;
    s.saturations = 4;
    s.quads[2].tracking = false;
    s.quads[2].X_PB_estimate.translation() = Eigen::Vector3d(0.4, -0.5, 0.6);
    s.quads[1].mode.stale_peers = 2;
    log.Add(s);
  }
  const io::CsvTable log = io::CsvTable::Load(dir + "/log.csv");
  ASSERT_EQ(log.Rows(), 1u);
  EXPECT_EQ(RunLog::LogColumns(3).size(), 1 + 7 + 3 + 7 + 3 + 6 + 3 + 3 + 1 + 4);
  EXPECT_EQ(log.Double(0, log.Column("px")), f.q_d(0) + 0.1);
  EXPECT_EQ(log.Double(0, log.Column("pz_d")), f.q_d(2));
  EXPECT_EQ(log.Double(0, log.Column("theta2_d")), f.q_d(9));
  EXPECT_EQ(log.Double(0, log.Column("thrust1")), 7.25);
  EXPECT_EQ(log.Int64(0, log.Column("saturations")), 4);
  const io::CsvTable quads = io::CsvTable::Load(dir + "/quadrotors.csv");
  ASSERT_EQ(quads.Rows(), 3u);
  EXPECT_EQ(quads.Int64(2, quads.Column("quad")), 2);
  EXPECT_EQ(quads.Int64(2, quads.Column("tracking")), 0);
  EXPECT_EQ(quads.Double(2, quads.Column("pb_est_py")), -0.5);
  EXPECT_EQ(quads.Int64(1, quads.Column("stale_peers")), 2);
  EXPECT_FALSE(RunLog::QuadrotorColumns(false).size() == RunLog::QuadrotorColumns(true).size());
}

TEST(ScenarioDriver, DisturbancesActOnThePlatformInTheirWindow) {
  Fixture f;
  f.sc.disturbances.push_back(Disturbance{1.0, 2.0, Eigen::Vector3d(0, 0, -3), Eigen::Vector3d::Zero()});
  f.sim->Reset(f.q_d);
  ScenarioDriver driver(f.sc, *f.sim, f.q_d, 1);
  control::ControlReference r;
  r.q_d = f.q_d;
  r.nu_d = r.nudot_d = r.tau_e_d = Eigen::VectorXd::Zero(f.sim->model().nv());
  driver(0.5, r);
  EXPECT_LT((r.q_d - f.q_d).norm(), 1e-9);  // no input: the start held
  EXPECT_EQ(f.sim->world().platform_force_W().z(), 0.0);
  driver(1.5, r);
  EXPECT_EQ(f.sim->world().platform_force_W().z(), -3.0);
  driver(2.5, r);
  EXPECT_EQ(f.sim->world().platform_force_W().z(), 0.0);
}

}  // namespace
}  // namespace fpr::sim
