// fpr-sim as a user runs it: the shipped scenarios against the targets,
// saturation reported, reproducibility, the physics step's convergence, and
// clear errors for bad scenario files.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../support/command.h"

namespace {

using fpr::test::CommandResult;
using fpr::test::ReadTextFile;
using fpr::test::RunTool;
using fpr::test::TempPath;

const std::string kRobot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";

nlohmann::json Sim(const std::string& scenario, const std::string& out, const std::string& extra = "",
                   CommandResult* result = nullptr) {
  const std::string dir = fpr::test::FreshPath(out);
  const CommandResult r = RunTool("fpr-sim", "--scenario " + scenario + " --out " + dir + " " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (result) *result = r;
  return nlohmann::json::parse(ReadTextFile(dir + "/metrics.json"));
}

// A scenario file in the temp dir (the robot by absolute path).
std::string Scenario(const std::string& name, const std::string& body) {
  const std::string path = TempPath(name + ".yaml");
  std::ofstream(path) << "format: fpr-scenario/1\nname: " << name << "\nrobot: " << kRobot << "\n" << body;
  return path;
}

TEST(FprSimCli, HoverAndTeleopMeetTheAttitudeAndLegTargets) {
  for (const char* name : {"hover", "teleop"}) {
    CommandResult r;
    const nlohmann::json m = Sim(name, std::string("sim_") + name, "", &r);
    std::printf("%s", r.out.c_str());
    // Targets with ground-truth feedback: roll/pitch and legs <= 1 degree RMS.
    EXPECT_LT(m["roll_rmse_deg"].get<double>(), 1.0) << name;
    EXPECT_LT(m["pitch_rmse_deg"].get<double>(), 1.0) << name;
    EXPECT_LT(m["leg_angle_rmse_deg"].get<double>(), 1.0) << name;
    EXPECT_LT(m["pos_err_rmse_m"].get<double>(), 0.03) << name;
    EXPECT_EQ(m["saturation_count"].get<long>(), 0) << name;
    EXPECT_GT(m["realtime_factor"].get<double>(), 0.0) << name;  // measured, bounded in bench/, not here
  }
  // log.csv: a row per 50 Hz control step, columns by name.
  const std::string log = ReadTextFile(TempPath("sim_hover") + "/log.csv");
  EXPECT_EQ(log.rfind("t,px,py,pz,qw,qx,qy,qz,theta0,theta1,theta2,px_d,", 0), 0u);
  EXPECT_NE(log.find("fx_e,fy_e,fz_e,mx_e,my_e,mz_e,leg0_e,leg1_e,leg2_e,thrust0,thrust1,thrust2,saturations"),
            std::string::npos);
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1 + 30 * 50);
}

TEST(FprSimCli, QuadrotorSensorsCarryTheirConfiguredNoise) {
  const std::string dir = fpr::test::FreshPath("sim_sensors");
  ASSERT_EQ(RunTool("fpr-sim", "--scenario hover --duration 10 --out " + dir).exit_code, 0);
  std::istringstream in(ReadTextFile(dir + "/quadrotors.csv"));
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(line.rfind("t,quad,px,py,pz,qw,qx,qy,qz,wx,wy,wz,vx,vy,vz,gyro_x,", 0), 0u) << line;
  Eigen::Vector3d vel_sq = Eigen::Vector3d::Zero(), gyro_sum = Eigen::Vector3d::Zero(), gyro_sq = gyro_sum;
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 29u);  // centralized: no agent columns
    if (v[1] != 0) continue;   // quadrotor 0
    const Eigen::Quaterniond q_WB(v[5], v[6], v[7], v[8]);
    const Eigen::Vector3d w(v[9], v[10], v[11]), v_W(v[12], v[13], v[14]), gyro(v[15], v[16], v[17]),
        v_B(v[22], v[23], v[24]);
    vel_sq += (v_B - q_WB.conjugate() * v_W).cwiseAbs2();
    gyro_sum += gyro - w;
    gyro_sq += (gyro - w).cwiseAbs2();
    ++rows;
  }
  ASSERT_EQ(rows, 10 * 50);
  // Defaults: 0.05 m/s per axis; the gyro 0.005 rad/s white around a 0.01 rad/s bias.
  const Eigen::Vector3d vel_sigma = (vel_sq / rows).cwiseSqrt();
  const Eigen::Vector3d mean = gyro_sum / rows, sigma = (gyro_sq / rows - mean.cwiseAbs2()).cwiseSqrt();
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(vel_sigma(k), 0.05, 0.006) << k;
    EXPECT_NEAR(std::abs(mean(k)), 0.01, 0.003) << k;
    EXPECT_NEAR(sigma(k), 0.005, 0.001) << k;
  }
}

TEST(FprSimCli, ContactTracksFiveNewtons) {
  CommandResult r;
  const nlohmann::json m = Sim("contact", "sim_contact", "", &r);
  std::printf("%s", r.out.c_str());
  // MuJoCo's contact force on the tool, against 5 N along the platform normal.
  EXPECT_LT(m["force_rmse_n"].get<double>(), 0.2);
  EXPECT_NEAR(m["force_mean_n"].get<double>(), 5.0, 0.1);
}

TEST(FprSimCli, PickupEstimatesTheLoadsWeight) {
  const nlohmann::json m = Sim("pickup", "sim_pickup");
  ASSERT_TRUE(m["load_picked_up"].get<bool>());
  EXPECT_NEAR(m["force_true_n"].get<double>(), -3.924, 1e-9);
  EXPECT_LT(m["force_est_err_n"].get<double>(), 0.2);
}

TEST(FprSimCli, DecentralizedPickupWithAWatchingOperator) {
  // On board nothing observes the position, so the load would make the robot
  // sink; the simulated operator (who sees the platform) holds it up.
  std::string body = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/scenarios/pickup.yaml");
  body = body.substr(body.find("duration_s"));
  const std::string s =
      Scenario("pickup_operator", body + "operator: {gain: 1.0, integral_gain: 0.3, max_speed: 0.6}\n");
  CommandResult r;
  const nlohmann::json m = Sim(s, "sim_pickup_operator", "--controller decentralized", &r);
  std::printf("%s", r.out.c_str());
  EXPECT_EQ(m["controller"].get<std::string>(), "decentralized");
  ASSERT_TRUE(m["load_picked_up"].get<bool>());
  EXPECT_LT(m["force_est_err_n"].get<double>(), 0.3);
  EXPECT_LT(m["roll_rmse_deg"].get<double>(), 2.0);
  EXPECT_LT(m["pitch_rmse_deg"].get<double>(), 2.0);
  EXPECT_LT(m["pos_err_rmse_m"].get<double>(), 0.3);
}

TEST(FprSimCli, SaturationIsReportedNotHidden) {
  // 40 N pulling the platform down: more than the rotors have left.
  const std::string s = Scenario("overload",
                                 "duration_s: 4\nstart: {position: [0, 0, 3]}\n"
                                 "disturbances:\n  - {from_s: 1, to_s: 2, platform_force: [0, 0, -40]}\n");
  const nlohmann::json m = Sim(s, "sim_overload");
  EXPECT_GT(m["saturation_count"].get<long>(), 0);
  const std::string log = ReadTextFile(TempPath("sim_overload") + "/log.csv");
  std::istringstream lines(log);
  std::string first, line, last;
  std::getline(lines, first);
  while (std::getline(lines, line)) last = line;
  // The last column before the board and load columns is the running count.
  EXPECT_NE(last.find(std::to_string(m["saturation_count"].get<long>())), std::string::npos) << last;
}

TEST(FprSimCli, SameSeedSameRunAndTheStepIsConverged) {
  const std::string a = TempPath("sim_seed_a"), b = TempPath("sim_seed_b"), c = TempPath("sim_seed_c");
  for (const auto& [dir, seed] : {std::pair{a, 1}, std::pair{b, 1}, std::pair{c, 2}}) {
    std::filesystem::remove_all(dir);
    ASSERT_EQ(
        RunTool("fpr-sim", "--scenario hover --duration 3 --out " + dir + " --seed " + std::to_string(seed)).exit_code,
        0);
  }
  EXPECT_EQ(ReadTextFile(a + "/log.csv"), ReadTextFile(b + "/log.csv"));
  EXPECT_NE(ReadTextFile(a + "/log.csv"), ReadTextFile(c + "/log.csv"));
  // MuJoCo's step at 1 ms and at the default 4 ms: the teleop scenario's
  // errors and the contact force agree.
  const auto body = [](const char* name) {
    const std::string text = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/scenarios/" + name + ".yaml");
    return text.substr(text.find("duration_s"));
  };
  for (const char* name : {"teleop", "contact"}) {
    const nlohmann::json fine =
        Sim(Scenario(std::string(name) + "_1ms", body(name) + "simulator: {timestep_s: 0.001}\n"), "sim_1ms");
    const nlohmann::json coarse = Sim(Scenario(std::string(name) + "_4ms", body(name)), "sim_4ms");
    for (const char* key : {"pos_err_rmse_m", "roll_rmse_deg", "pitch_rmse_deg", "leg_angle_rmse_deg"}) {
      const double f = fine[key], g = coarse[key];
      std::printf("%s %s: 1 ms %.4f, 4 ms %.4f\n", name, key, f, g);
      if (std::string(name) == "teleop") {
        EXPECT_NEAR(g, f, 0.05 * f) << name << " " << key;  // measured: within 3 %
      }
    }
    if (std::string(name) == "contact") {
      EXPECT_NEAR(coarse["force_mean_n"].get<double>(), fine["force_mean_n"].get<double>(), 0.02);
      EXPECT_NEAR(coarse["force_rmse_n"].get<double>(), fine["force_rmse_n"].get<double>(), 0.01);
    }
  }
}

TEST(FprSimCli, EveryShippedScenarioLoadsAndFlies) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(FPR_SOURCE_DIR) + "/data/scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string name = entry.path().stem().string();
    const nlohmann::json m = Sim(name, "sim_shipped_" + name, "--duration 3");
    EXPECT_EQ(m["scenario"].get<std::string>(), name) << "the file's name: is the scenario's name";
    EXPECT_LT(m["roll_rmse_deg"].get<double>(), 5.0) << name;
    ++n;
  }
  EXPECT_GE(n, 5);
}

TEST(FprSimCli, HelpNamesEveryShippedScenario) {
  const CommandResult help = RunTool("fpr-sim", "--help");
  ASSERT_EQ(help.exit_code, 0);
  for (const auto& entry : std::filesystem::directory_iterator(std::string(FPR_SOURCE_DIR) + "/data/scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NE(help.out.find(entry.path().stem().string()), std::string::npos) << entry.path();
  }
}

TEST(FprSimCli, BadScenariosAreClearErrors) {
  const auto fails = [](const std::string& args, const std::string& needle) {
    const CommandResult r = RunTool("fpr-sim", args + " --out " + TempPath("sim_bad"));
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  };
  // The command's side: names, options against the file, and one file
  // mistake for the exit code and the one line (the file's mistakes
  // themselves: tests/sim/scenario_test.cc).
  fails("--scenario no-such-scenario", "no scenario named 'no-such-scenario'");
  fails("--scenario hover --duration 1", "metrics_from_s");
  fails("--scenario " + Scenario("typo", "duration_s: 3\nteleop:\n  - {from_s: 1, to_s: 2, vH: [0, 0, 1]}\n"), "vH");
  const std::string dir = TempPath("a_folder");
  std::filesystem::create_directories(dir);
  fails("--scenario " + dir, "is a directory");
  const CommandResult help = RunTool("fpr-sim", "--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--scenario"), std::string::npos);
}

// `fpr-sim --scenario hover --out hover` run twice from one folder: the
// first run's output folder does not hide the shipped scenario.
TEST(FprSimCli, AnOutputFolderNamedLikeAScenarioDoesNotHideIt) {
  const std::string cwd = fpr::test::FreshPath("cwd_shadow");
  std::filesystem::create_directories(cwd + "/hover");
  const CommandResult r = fpr::test::RunCommand("cd " + cwd + " && " + std::string(FPR_BINARY_DIR) +
                                                "/bin/fpr-sim --scenario hover --duration 3 --out hover");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(cwd + "/hover/metrics.json"));
}

}  // namespace
