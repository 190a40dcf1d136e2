// fpr-sitl as a lab runs it: the simulator as the world, three real
// fpr-drone and a scripted fpr-teleop over real sockets (MAVLink 2 on UDP,
// DDS pinned to loopback), in real time. The short scenario (sitl-check:
// take-off from the launch stand, 3 s of motion, a hold, the landing) is
// flown once and checked against the bounds: the flight (tracking,
// each drone's filter), the setpoint period at the autopilots (p99 <= 25
// ms), the links (no loss), every process ended well and on the ground, no
// process left behind. A stale configuration is refused before anything
// starts. The full experiments are fpr-sitl's (docs/simulator.md).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../support/command.h"
#include "fpr/comms/dds.h"

namespace fpr {
namespace {

namespace fs = std::filesystem;
const std::string kBin = std::string(FPR_BINARY_DIR) + "/bin/";

// Processes whose command line mentions `needle` (this test's folder).
std::vector<std::string> ProcessesMentioning(const std::string& needle) {
  std::vector<std::string> found;
  for (const fs::directory_entry& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos || pid == std::to_string(::getpid())) continue;
    std::ifstream in(e.path() / "cmdline");
    std::string cmd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (char& c : cmd) c = c == '\0' ? ' ' : c;
    if (cmd.find(needle) != std::string::npos) found.push_back(pid + ": " + cmd);
  }
  return found;
}

std::string Ports(int base) {
  ::setenv("CYCLONEDDS_URI", comms::kLoopbackOnlyConfig, 1);
  return " --port-base " + std::to_string(base) + " --domain " + std::to_string(10 + ::getpid() % 200);
}

TEST(FprSitl, AShortScenarioFliesWithinTheBoundsAndEveryProcessEndsOnTheGround) {
  const std::string out = test::FreshPath("sitl_check");
  const int base = 32000 + (::getpid() % 500) * 10;
  const test::CommandResult r =
      test::RunCommand(kBin + "fpr-sitl --scenario sitl-check --arm-at 6 --quiet --out " + out + Ports(base));
  ASSERT_EQ(r.exit_code, 0) << (r.out + r.err);
  EXPECT_TRUE(ProcessesMentioning(out).empty()) << "left behind: " << ProcessesMentioning(out).front();
  std::ifstream in(out + "/metrics.json");
  const nlohmann::json m = nlohmann::json::parse(in);
  const nlohmann::json& s = m["sitl"];
  EXPECT_TRUE(s["failures"].empty()) << s["failures"].dump(2);
  // The flight: as fpr-sim flies it (0.018 m, about 1 degree here), with room.
  EXPECT_FALSE(m["crashed"].get<bool>());
  EXPECT_LT(m["pos_err_rmse_m"].get<double>(), 0.05);
  EXPECT_LT(m["roll_rmse_deg"].get<double>(), 2.0);
  EXPECT_LT(m["pitch_rmse_deg"].get<double>(), 2.0);
  EXPECT_LT(m["max_tilt_deg"].get<double>(), 10.0);
  EXPECT_EQ(m["saturation_count"], 0);
  for (const nlohmann::json& d : m["drones"]) {
    const nlohmann::json& f = d["relative_pose_filtered"];
    EXPECT_GT(f["samples"].get<int>(), 200) << "drone " << d["drone"] << ": its X_PB on /fpr/droneI/pose";
    for (const char* k : {"x_rmse_m", "y_rmse_m", "z_rmse_m"}) EXPECT_LT(f[k].get<double>(), 0.01) << k;
    for (const char* k : {"roll_rmse_deg", "pitch_rmse_deg", "yaw_rmse_deg"}) EXPECT_LT(f[k].get<double>(), 1.0) << k;
  }
  // The autopilots' side: the setpoint period, one OFFBOARD each, no loss.
  for (const nlohmann::json& l : s["links"]) {
    const nlohmann::json& p = l["setpoint_interval_ms"];
    EXPECT_GT(p["n"].get<long>(), 500) << "drone " << l["drone"];
    EXPECT_NEAR(p["p50"].get<double>(), 20.0, 1.0) << "50 Hz";
    EXPECT_LE(p["p99"].get<double>(), 25.0) << "the issue's bound, drone " << l["drone"];
    EXPECT_EQ(l["offboard_entered"], 1);
    EXPECT_EQ(l["offboard_lost"], 0) << "no drone went quiet";
    EXPECT_EQ(l["bad_crc"], 0);
    EXPECT_EQ(l["writes_dropped"], 0);
    EXPECT_EQ(l["dds"]["dropped"], 0);
    EXPECT_GT(l["dds"]["zeta_in"].get<long>(), 500) << "two peers at 50 Hz";
  }
  for (const nlohmann::json& p : s["processes"]) {
    EXPECT_EQ(p["exit"], "exit code 0") << p["name"] << "\n" << (r.out + r.err);
    EXPECT_GT(p["cpu_s"].get<double>(), 0.0) << p["name"];
    if (p.contains("final_state")) {
      EXPECT_EQ(p["final_state"], "disarmed") << p["name"] << " landed and disarmed";
    }
  }
  // From mid-exposure to the setpoint that first used the frame: after the
  // camera's own 50 ms, within the filter's 0.3 s of history.
  const nlohmann::json& lat = s["exposure_to_setpoint_ms"];
  EXPECT_GT(lat["n"].get<long>(), 300);
  EXPECT_GT(lat["p50"].get<double>(), 50.0);
  EXPECT_LT(lat["p99"].get<double>(), 300.0);
  // The same files as fpr-sim, plus each program's log.
  for (const char* f :
       {"log.csv", "quadrotors.csv", "teleop-script.yaml", "drone0/summary.json", "drone2/events.csv"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
}

TEST(FprSitl, AStaleDroneFileIsRefusedBeforeAnythingStarts) {
  // Drone 1's file taken for drone 2's: the leg index and the camera topic do not match.
  const std::string out = test::FreshPath("sitl_stale");
  const std::string data = std::string(FPR_SOURCE_DIR) + "/data/drones/";
  const test::CommandResult r = test::RunCommand(
      kBin + "fpr-sitl --scenario sitl-check --quiet --out " + out + " --drone " + data + "sitl-drone0.yaml --drone " +
      data + "sitl-drone1.yaml --drone " + data + "sitl-drone1.yaml" + Ports(33000 + (::getpid() % 500) * 10));
  EXPECT_EQ(r.exit_code, 2) << (r.out + r.err);
  EXPECT_NE(r.err.find("sitl-drone1.yaml: drone 1, key 'drone': index 1 is already"), std::string::npos)
      << (r.out + r.err);
  EXPECT_FALSE(fs::exists(out + "/metrics.json"));
  EXPECT_FALSE(fs::exists(out + "/drone0")) << "no program was started";
}

}  // namespace
}  // namespace fpr
