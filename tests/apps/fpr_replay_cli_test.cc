// fpr-replay on synthetic flights written by fpr-synth-sequence, as a user
// runs them: the paper-like preset's accuracy, wrong detections, a long
// dropout, a NaN gyro sample and a truncated imu.csv.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../support/command.h"

namespace {

using fpr::test::CommandResult;
using fpr::test::RunTool;
using fpr::test::TempPath;

const std::string kCamera = std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml";
const std::string kRobot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";

std::string Flight(const std::string& name, const std::string& preset, const std::string& extra) {
  const std::string dir = fpr::test::FreshPath(name);
  const CommandResult r = RunTool("fpr-synth-sequence", "--camera " + kCamera + " --robot " + kRobot + " --out " + dir +
                                                            " --flight " + preset + " " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir;
}

nlohmann::json Replay(const std::string& sequence, const std::string& filter, CommandResult* out = nullptr) {
  const std::string dir = sequence + "_replay_" + filter;
  const CommandResult r = RunTool("fpr-replay", "--sequence " + sequence + " --out " + dir + " --filter " + filter);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (out) *out = r;
  std::ifstream in(dir + "/metrics.json");
  std::stringstream s;
  s << in.rdbuf();
  return nlohmann::json::parse(s.str());
}

const char* const kAxes[] = {"x_rmse_m", "y_rmse_m", "z_rmse_m", "roll_rmse_deg", "pitch_rmse_deg", "yaw_rmse_deg"};

TEST(FprReplayCli, PaperLikeFlightMeetsTheTargetsWithBothForms) {
  const std::string seq = Flight("flight_paper_like", "paper-like", "--duration 12 --seed 3");
  CommandResult text;
  const nlohmann::json es = Replay(seq, "error_state", &text);
  const nlohmann::json paper = Replay(seq, "paper");
  // The terminal table, shaped like the paper's Table 2.
  EXPECT_NE(text.out.find("RMSE of X_PB (cf. the paper's Table 2)"), std::string::npos) << text.out;
  int better = 0;
  for (const char* axis : kAxes) {
    const double raw = es["raw"][axis], f = es["filtered"][axis], p = paper["filtered"][axis];
    std::printf("%-15s raw %.4f  paper %.4f  error-state %.4f\n", axis, raw, p, f);
    EXPECT_LT(f, raw) << axis;
    EXPECT_LT(p, raw) << axis;
    // Targets: 1 cm per position axis, 1 degree per rotation axis; the
    // error-state form no worse than the paper's on any axis, better on most.
    EXPECT_LT(f, std::string(axis).find("_m") != std::string::npos ? 0.01 : 1.0) << axis;
    EXPECT_LE(f, p) << axis;
    better += f < 0.9 * p;
  }
  EXPECT_GE(better, 4);
  EXPECT_GT(es["detection_rate"].get<double>(), 0.9);
  EXPECT_EQ(es["lost_seconds"].get<double>(), 0.0);
  EXPECT_LT(es["leg_angle_rmse_deg"].get<double>(), 0.5);
  // Eq. 23-24 against the platform's true attitude (mocap.csv): the onboard
  // roll/pitch carry 0.3 degrees of noise, the filtered R_PB adds its own.
  EXPECT_LT(es["platform_roll_rmse_deg"].get<double>(), 0.6);
  EXPECT_LT(es["platform_pitch_rmse_deg"].get<double>(), 0.6);
  // estimates.csv: a 50 Hz row per output with the named columns.
  std::ifstream csv(seq + "_replay_error_state/estimates.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t_ns,status,px,py,pz,qw,qx,qy,qz,raw_t_ns,", 0), 0u) << header;
  EXPECT_NE(header.find("leg_angle_deg,platform_roll_deg,platform_pitch_deg,vx,vy,vz"), std::string::npos);
}

TEST(FprReplayCli, TheShippedConfigFileHoldsTheDefaultsAndBadKeysAreNamed) {
  const std::string seq = Flight("flight_config", "paper-like", "--duration 3 --seed 2");
  const std::string shipped = std::string(FPR_SOURCE_DIR) + "/data/filters/relative-pose-filter.yaml";
  const auto run = [&](const std::string& args, const std::string& out) {
    return RunTool("fpr-replay", "--sequence " + seq + " --out " + seq + out + " " + args);
  };
  ASSERT_EQ(run("", "_default").exit_code, 0);
  const CommandResult with_file = run("--config " + shipped, "_file");
  ASSERT_EQ(with_file.exit_code, 0) << with_file.err;
  // Same estimates, byte for byte: the file documents the real defaults.
  EXPECT_EQ(fpr::test::ReadTextFile(seq + "_default/estimates.csv"),
            fpr::test::ReadTextFile(seq + "_file/estimates.csv"));
  // A setting does change them.
  const std::string changed = seq + "_changed.yaml";
  std::ofstream(changed) << "form: paper\n";
  ASSERT_EQ(run("--config " + changed, "_changed").exit_code, 0);
  EXPECT_NE(fpr::test::ReadTextFile(seq + "_default/estimates.csv"),
            fpr::test::ReadTextFile(seq + "_changed/estimates.csv"));
  // An unknown key and a bad value: the file and the key named, exit 2.
  const std::string bad = seq + "_bad.yaml";
  std::ofstream(bad) << "gate_chi: 3\n";
  CommandResult r = run("--config " + bad, "_bad");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("_bad.yaml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gate_chi"), std::string::npos) << r.err;
  std::ofstream(bad) << "lost_after_s: -1\n";
  r = run("--config " + bad, "_bad");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("lost_after_s"), std::string::npos) << r.err;
}

TEST(FprReplayCli, LegAngleAndPlatformAttitudeOnOtherLegs) {
  // Other legs, so other joint axes and other camera views of the marker.
  for (const char* leg : {"1", "2"}) {
    const std::string seq =
        Flight(std::string("flight_leg") + leg, "paper-like", std::string("--duration 6 --seed 5 --leg ") + leg);
    const nlohmann::json m = Replay(seq, "error_state");
    EXPECT_LT(m["leg_angle_rmse_deg"].get<double>(), 0.5) << leg;
    EXPECT_LT(m["platform_roll_rmse_deg"].get<double>(), 0.6) << leg;
    EXPECT_LT(m["platform_pitch_rmse_deg"].get<double>(), 0.6) << leg;
    EXPECT_LT(m["filtered"]["x_rmse_m"].get<double>(), 0.01) << leg;
  }
}

TEST(FprReplayCli, FivePercentWrongDetectionsAreRejected) {
  const std::string seq = Flight("flight_false", "paper-like", "--duration 10 --seed 5 --false-fraction 0.05");
  const nlohmann::json m = Replay(seq, "error_state");
  // About 10 false frames of 200; every detected one rejected, none fused:
  // the filtered errors stay at the clean flight's level.
  EXPECT_GE(m["rejected_outliers"].get<int>(), 5);
  EXPECT_LT(m["filtered"]["x_rmse_m"].get<double>(), 0.01);
  EXPECT_LT(m["filtered"]["roll_rmse_deg"].get<double>(), 1.0);
}

TEST(FprReplayCli, ALongDropoutIsDeclaredLostAndRecovered) {
  const std::string seq = Flight("flight_dropout", "dropouts", "--duration 12 --seed 2");
  const nlohmann::json m = Replay(seq, "error_state");
  // 1.5 s without the marker from 8 s: lost 0.5 s after the last frame.
  EXPECT_GT(m["lost_seconds"].get<double>(), 0.9);
  EXPECT_LT(m["lost_seconds"].get<double>(), 1.5);
  EXPECT_GE(m["reacquisitions"].get<int>(), 1);
  EXPECT_LT(m["filtered"]["x_rmse_m"].get<double>(), 0.01);
}

TEST(FprReplayCli, ANanGyroSampleIsCountedAndATruncatedImuFileIsAClearError) {
  const std::string seq = Flight("flight_bad_imu", "paper-like", "--duration 4 --seed 7");
  // One gyro value replaced by nan.
  std::ifstream in(seq + "/imu.csv");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  in.close();
  ASSERT_GT(lines.size(), 100u);
  lines[50] = lines[50].substr(0, lines[50].find(',') + 1) + "nan" +
              lines[50].substr(lines[50].find(',', lines[50].find(',') + 1));
  {
    std::ofstream out(seq + "/imu.csv");
    for (const std::string& l : lines) out << l << "\n";
  }
  const nlohmann::json m = Replay(seq, "error_state");
  EXPECT_EQ(m["rejected_invalid"].get<int>(), 1);
  EXPECT_LT(m["filtered"]["x_rmse_m"].get<double>(), 0.01);
  // Cut mid-row, as a recording stopped by a power loss.
  {
    std::ofstream out(seq + "/imu.csv");
    for (std::size_t i = 0; i < 80; ++i) out << lines[i] << "\n";
    out << lines[80].substr(0, 12);
  }
  const CommandResult r = RunTool("fpr-replay", "--sequence " + seq + " --out " + seq + "_cut");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("imu.csv:81"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // A sequence without imu.csv cannot be replayed.
  std::filesystem::remove(seq + "/imu.csv");
  const CommandResult none = RunTool("fpr-replay", "--sequence " + seq + " --out " + seq + "_none");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("needs imu.csv"), std::string::npos) << none.err;
}

}  // namespace
