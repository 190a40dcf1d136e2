// The paper's experiments as fpr-sim runs them, with vision in the loop:
// three agents, each on its own rendered camera, marker detection and filter,
// sharing only zeta (eq. 28). Bounds are the targets; one seed here,
// three in the closing note's study. Also: the fault scenarios and the
// --faults file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../support/command.h"

namespace {

using fpr::test::CommandResult;
using fpr::test::ReadTextFile;
using fpr::test::RunTool;
using fpr::test::TempPath;

nlohmann::json Sim(const std::string& args, const std::string& out, CommandResult* result = nullptr) {
  const std::string dir = fpr::test::FreshPath(out);
  const CommandResult r = RunTool("fpr-sim", args + " --out " + dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::printf("%s", r.out.c_str());
  if (result) *result = r;
  return nlohmann::json::parse(ReadTextFile(dir + "/metrics.json"));
}

// Per drone: the marker found in >= 99 % of frames and the filter within
// 1 cm / 1 degree per axis of the truth (Table 2's columns).
void ExpectVisionTargets(const nlohmann::json& m, const std::string& what) {
  ASSERT_EQ(m["estimation"].get<std::string>(), "vision") << what;
  ASSERT_EQ(m["drones"].size(), 3u) << what;
  for (const nlohmann::json& d : m["drones"]) {
    EXPECT_GE(d["detection_rate"].get<double>(), 0.99) << what << " drone " << d["drone"];
    const nlohmann::json& f = d["relative_pose_filtered"];
    EXPECT_GT(f["samples"].get<int>(), 100) << what;
    for (const char* k : {"x_rmse_m", "y_rmse_m", "z_rmse_m"}) EXPECT_LE(f[k].get<double>(), 0.01) << what << " " << k;
    for (const char* k : {"roll_rmse_deg", "pitch_rmse_deg", "yaw_rmse_deg"}) {
      EXPECT_LE(f[k].get<double>(), 1.0) << what << " " << k;
    }
    EXPECT_GT(d["relative_pose_raw"]["samples"].get<int>(), 100) << what;
  }
  EXPECT_FALSE(m["crashed"].get<bool>()) << what;
  EXPECT_LE(m["roll_rmse_deg"].get<double>(), 1.5) << what;
  EXPECT_LE(m["pitch_rmse_deg"].get<double>(), 1.5) << what;
}

TEST(FprSimExperiments, Experiment1PositionsAndPicksUpTheLoadOnVision) {
  const nlohmann::json m = Sim("--scenario experiment1", "sim_experiment1");
  ExpectVisionTargets(m, "experiment1");
  EXPECT_LE(m["leg_angle_rmse_deg"].get<double>(), 1.5);
  ASSERT_TRUE(m["load_picked_up"].get<bool>());
  EXPECT_LT(m["pickup_time_s"].get<double>(), 45.0);
  EXPECT_TRUE(m["success"].get<bool>());
  EXPECT_LE(m["final_error_m"].get<double>(), 0.05);
  EXPECT_LE(m["force_est_err_n"].get<double>(), 0.3);
}

TEST(FprSimExperiments, Experiment2HoldsTheContactForceOnVision) {
  const nlohmann::json m = Sim("--scenario experiment2", "sim_experiment2");
  ExpectVisionTargets(m, "experiment2");
  EXPECT_LE(m["leg_angle_rmse_deg"].get<double>(), 1.5);
  EXPECT_LE(m["force_rmse_n"].get<double>(), 0.3);
  EXPECT_NEAR(m["force_mean_n"].get<double>(), 5.0, 0.3);
  EXPECT_LE(m["target_xy_error_rmse_m"].get<double>(), 0.03);
}

TEST(FprSimExperiments, AppendixNoiseKeepsTheTeleoperatedRobotFlying) {
  const nlohmann::json m = Sim("--scenario appendix", "sim_appendix");
  EXPECT_EQ(m["estimation"].get<std::string>(), "noisy-truth");
  EXPECT_FALSE(m["crashed"].get<bool>());
  EXPECT_LT(m["roll_rmse_deg"].get<double>(), 2.0);
  EXPECT_LT(m["pitch_rmse_deg"].get<double>(), 2.0);
  EXPECT_LT(m["leg_angle_rmse_deg"].get<double>(), 2.0);
}

// Two seconds with no message at all: the agents run their peers on the
// desired values and hold the operator's last reference; no crash, roll and
// pitch within 10 degrees. The centralized baseline with its link cut by the
// same window is run and reported (its autopilots hold their last setpoints).
TEST(FprSimExperiments, CommBlackoutIsSurvivedByTheAgents) {
  const nlohmann::json m = Sim("--scenario comm-blackout", "sim_comm_blackout");
  EXPECT_FALSE(m["crashed"].get<bool>());
  EXPECT_LT(m["max_tilt_deg"].get<double>(), 10.0);
  EXPECT_GT(m["messages"]["lost"].get<long>(), 0);
  for (const nlohmann::json& d : m["drones"]) {
    // 2 s of two silent peers at 50 Hz, and the operator's command stale for 1.5 s of them.
    EXPECT_GE(d["stale_peer_steps"].get<long>(), 2 * 90);
    EXPECT_GE(d["operator_stale_steps"].get<long>(), 60);
    EXPECT_EQ(d["failsafe_steps"].get<long>(), 0);
  }
  const nlohmann::json c = Sim("--scenario comm-blackout --controller centralized", "sim_comm_blackout_central");
  EXPECT_EQ(c["controller"].get<std::string>(), "centralized");
  std::printf("centralized, link cut for 2 s: crashed %d, max tilt %.1f deg, position RMSE %.3f m\n",
              c["crashed"].get<bool>(), c["max_tilt_deg"].get<double>(), c["pos_err_rmse_m"].get<double>());
}

// Legs past 65 degrees: the marker leaves the views, the agents hold, then
// the failsafe brings the legs back to nominal, descends and lands.
TEST(FprSimExperiments, WideLegsLoseTheMarkerAndTheFailsafeLands) {
  const nlohmann::json m = Sim("--scenario wide-legs", "sim_wide_legs");
  EXPECT_FALSE(m["crashed"].get<bool>());
  for (const nlohmann::json& d : m["drones"]) {
    EXPECT_LT(d["detection_rate"].get<double>(), 0.99);
    EXPECT_GT(d["holding_steps"].get<long>(), 0);
    EXPECT_GT(d["failsafe_steps"].get<long>(), 0);
    EXPECT_TRUE(d["landed"].get<bool>());
  }
  EXPECT_LT(m["final_position"][2].get<double>(), 0.9);  // the quadrotors on the ground, the platform on its legs
}

TEST(FprSimExperiments, AFaultsFileAddsFrameDropsAndMessageLoss) {
  const std::string faults = TempPath("faults.yaml");
  std::ofstream(faults) << "format: fpr-faults/1\nframe_drop: 0.2\n"
                           "camera_blackouts: [{drone: 1, from_s: 3, to_s: 3.5}]\n"
                           "network: {latency_s: 0.04, loss: 0.2, silent: [{drone: 2, from_s: 4, to_s: 5}]}\n";
  const nlohmann::json m = Sim(
      "--scenario hover --duration 8 --controller decentralized --estimation vision --faults " + faults, "sim_faults");
  EXPECT_FALSE(m["crashed"].get<bool>());
  EXPECT_LT(m["max_tilt_deg"].get<double>(), 5.0);
  for (const nlohmann::json& d : m["drones"]) {
    const double dropped = d["frames_dropped"].get<double>() / d["frames"].get<double>();
    EXPECT_NEAR(dropped, 0.2, 0.07);
    EXPECT_EQ(d["failsafe_steps"].get<long>(), 0);  // 0.5 s is within the hold time
  }
  EXPECT_EQ(m["drones"][1]["frames_blacked_out"].get<long>(), 10);  // 0.5 s at 20 Hz
  EXPECT_GT(m["drones"][1]["holding_steps"].get<long>(), 0);
  EXPECT_GE(m["drones"][0]["stale_peer_steps"].get<long>(), 45);  // drone 2 silent for 1 s

  const auto fails = [](const std::string& body, const std::string& needle) {
    const std::string path = TempPath("bad_faults.yaml");
    std::ofstream(path) << body;
    const CommandResult r =
        RunTool("fpr-sim", "--scenario hover --duration 1 --faults " + path + " --out " + TempPath("sim_bad_faults"));
    EXPECT_EQ(r.exit_code, 2) << body;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  };
  fails("format: fpr-faults/1\nframe_drop: 1.5\n", "frame_drop");
  fails("format: fpr-faults/1\nnetwork: {silent: [{from_s: 1, to_s: 2}]}\n", "drone");
  fails("format: fpr-faults/1\ncamera_blackouts: [{drone: 7, from_s: 1, to_s: 2}]\n", "drone");
  fails("format: fpr-scenario/1\n", "fpr-faults/1");
  fails("format: fpr-faults/1\nframe_drops: 0.1\n", "frame_drops");
}

// Same seed, same run: the vision loop (renderer noise, frame drops, bus)
// is seeded end to end; another seed differs.
TEST(FprSimExperiments, VisionRunsAreDeterministic) {
  const std::string args =
      "--scenario hover --duration 3 --controller decentralized --estimation vision --quiet --seed ";
  Sim(args + "5", "sim_det_a");
  Sim(args + "5", "sim_det_b");
  Sim(args + "6", "sim_det_c");
  const std::string a = ReadTextFile(TempPath("sim_det_a") + "/quadrotors.csv");
  EXPECT_EQ(a, ReadTextFile(TempPath("sim_det_b") + "/quadrotors.csv"));
  EXPECT_EQ(ReadTextFile(TempPath("sim_det_a") + "/log.csv"), ReadTextFile(TempPath("sim_det_b") + "/log.csv"));
  EXPECT_NE(a, ReadTextFile(TempPath("sim_det_c") + "/quadrotors.csv"));
}

// A camera that cannot see the marker at the start: refused before the
// flight, naming the drone (a real drone would not take off without its
// relative pose).
TEST(FprSimExperiments, ADroneBlindAtTheStartIsAClearError) {
  const std::string camera = TempPath("narrow_camera.yaml");
  std::string yaml = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
  // 10x the focal length: a 6 degree field of view that misses the marker.
  const std::string k = "data: [530.0, 0.0, 319.5, 0.0, 530.0, 239.5, 0.0, 0.0, 1.0]";
  ASSERT_NE(yaml.find(k), std::string::npos);
  yaml.replace(yaml.find(k), k.size(), "data: [5300.0, 0.0, 319.5, 0.0, 5300.0, 239.5, 0.0, 0.0, 1.0]");
  std::ofstream(camera) << yaml;
  const CommandResult r = RunTool("fpr-sim",
                                  "--scenario hover --duration 3 --controller decentralized --estimation "
                                  "vision --camera " +
                                      camera + " --out " + TempPath("sim_blind"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("does not see the marker at the start"), std::string::npos) << r.err;
}

TEST(FprSimExperiments, VisionNeedsTheDecentralizedController) {
  const CommandResult r = RunTool(
      "fpr-sim", "--scenario hover --controller centralized --estimation vision --out " + TempPath("sim_bad_vision"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("decentralized"), std::string::npos) << r.err;
}

}  // namespace
