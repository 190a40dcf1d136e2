// fpr-sitl as a lab runs it: the simulator as the world, three real
// fpr-drone and a scripted fpr-teleop over real sockets (MAVLink 2 on UDP,
// DDS pinned to loopback), in real time. The short scenario (sitl-check:
// take-off from the launch stand, 3 s of motion, a hold, the landing) is
// flown once and checked against the bounds: the flight (tracking,
// each drone's filter), the setpoint period at the autopilots (p99 <= 25
// ms), the links (no loss), every process ended well and on the ground, no
// process left behind. A stale configuration is refused before anything
// starts. In lockstep the same seed flies the same flight byte for byte. The full experiments are fpr-sitl's
// (docs/simulator.md).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "../support/command.h"
#include "fpr/comms/dds.h"
#include "fpr/io/csv.h"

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
    EXPECT_EQ(l["dds"]["dropped"], 0) << "nothing malformed or implausible: " << l["dds"].dump();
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

// A drone's state changes from its flight log, "to: reason".
std::vector<std::string> Transitions(const std::string& log_dir) {
  std::vector<std::string> path;
  std::ifstream in(log_dir + "/transitions.csv");
  std::string line;
  std::getline(in, line);  // t_ns,from,to,reason
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::size_t start = 0;
    for (int k = 0; k < 3; ++k) {
      const std::size_t comma = line.find(',', start);
      f.push_back(line.substr(start, comma - start));
      start = comma + 1;
    }
    if (f[1] != f[2]) path.push_back(f[2] + ": " + line.substr(start));
  }
  return path;
}

bool Has(const std::vector<std::string>& path, const std::string& needle) {
  for (const std::string& p : path) {
    if (p.find(needle) != std::string::npos) return true;
  }
  return false;
}

nlohmann::json Fly(const std::string& out, const std::string& args, int port_base) {
  const test::CommandResult r = test::RunCommand(kBin + "fpr-sitl --scenario sitl-check --arm-at 6 --quiet --out " +
                                                 out + " " + args + Ports(port_base));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(ProcessesMentioning(out).empty()) << "left behind: " << ProcessesMentioning(out).front();
  std::ifstream in(out + "/metrics.json");
  if (!in) return nullptr;
  return nlohmann::json::parse(in);
}

std::string FileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// --lockstep: the world advances a tick only when every program has
// answered it, so the same seed flies the same flight, byte for byte, in
// every program's log, whatever the machine's load; and another seed
// does not (the comparison can fail).
TEST(FprSitl, LockstepFliesTheSameFlightTwiceByteForByte) {
  const int base = 32000 + (::getpid() % 500) * 10;
  const std::string a = test::FreshPath("sitl_lockstep_a"), b = test::FreshPath("sitl_lockstep_b"),
                    other = test::FreshPath("sitl_lockstep_seed2");
  const nlohmann::json ma = Fly(a, "--lockstep", base);
  const nlohmann::json mb = Fly(b, "--lockstep", base + 5);
  const nlohmann::json mo = Fly(other, "--lockstep --seed 2", base);
  ASSERT_FALSE(ma.is_null() || mb.is_null() || mo.is_null());
  for (const nlohmann::json* m : {&ma, &mb, &mo}) {
    const nlohmann::json& s = (*m)["sitl"];
    EXPECT_TRUE(s["failures"].empty()) << s["failures"].dump(2);
    EXPECT_EQ(s["mode"], "lockstep");
    EXPECT_EQ(s["lockstep"]["timeouts"], 0);
    EXPECT_EQ(s["lockstep"]["flush_timeouts"], 0);
    EXPECT_FALSE((*m)["crashed"].get<bool>());
    EXPECT_LT((*m)["pos_err_rmse_m"].get<double>(), 0.05) << "it flew the track";
    for (const nlohmann::json& l : s["links"]) {
      EXPECT_GT(l["setpoint_interval_ms"]["n"].get<long>(), 500) << "drone " << l["drone"];
      // On the world's clock each setpoint comes one control period after
      // the last: the drones step on the ticks.
      EXPECT_EQ(l["setpoint_interval_ms"]["max"].get<double>(), 20.0) << "drone " << l["drone"];
    }
    for (int i = 0; i < 3; ++i) {
      EXPECT_GT(s["processes"][static_cast<std::size_t>(i)]["lockstep"]["ticks_answered"].get<long>(), 5000);
    }
  }
  // Every program's inputs in the order used (events.csv), its setpoints,
  // and the world's log: identical.
  for (const std::string f : {"drone0/events.csv", "drone1/events.csv", "drone2/events.csv", "drone0/setpoints.csv",
                              "drone1/setpoints.csv", "drone2/setpoints.csv", "log.csv", "quadrotors.csv"}) {
    const std::string ta = FileText(a + "/" + f), tb = FileText(b + "/" + f);
    EXPECT_GT(ta.size(), 10000u) << f;
    EXPECT_TRUE(ta == tb) << f << " differs between two lockstep runs of the same seed";
  }
  EXPECT_EQ(ma["pos_err_rmse_m"], mb["pos_err_rmse_m"]);
  EXPECT_EQ(ma["sitl"]["exposure_to_setpoint_ms"], mb["sitl"]["exposure_to_setpoint_ms"]);
  EXPECT_FALSE(FileText(a + "/log.csv") == FileText(other + "/log.csv")) << "another seed, another flight";
  // quadrotors.csv has fpr-sim's per-drone X_PB (Fig. 6): the truth and the
  // drone's estimate from its pose topic, within millimetres while tracking.
  const io::CsvTable quads = io::CsvTable::Load(a + "/quadrotors.csv");
  ASSERT_TRUE(quads.HasColumn("pb_est_px") && quads.HasColumn("pb_pz") && quads.HasColumn("tracking"));
  double sum = 0;
  long tracked = 0;
  for (std::size_t r = 0; r < quads.Rows(); ++r) {
    if (quads.Cell(r, quads.Column("tracking")) != "1") continue;
    ++tracked;
    for (const char* c : {"px", "py", "pz"}) {
      sum += std::abs(quads.Double(r, quads.Column(std::string("pb_est_") + c)) -
                      quads.Double(r, quads.Column(std::string("pb_") + c)));
    }
  }
  ASSERT_GT(tracked, static_cast<long>(quads.Rows()) / 2);
  EXPECT_LT(sum / (3.0 * static_cast<double>(tracked)), 0.005) << "mean |estimate - truth| per axis, m";
  EXPECT_FALSE(FileText(a + "/drone0/events.csv") == FileText(other + "/drone0/events.csv"));
}

// Load: 10,000 bogus MAVLink frames a second on each drone's autopilot link
// (noise, the autopilot's frames with bad CRCs, another system's, frames cut
// short) through the whole scenario: the setpoint period keeps the issue's
// bound, the flight its track, and each drone counts what it refused.
TEST(FprSitl, AFloodOfBogusMavlinkFramesLeavesTheSetpointPeriodWithinBounds) {
  const std::string out = test::FreshPath("sitl_flood");
  const nlohmann::json m = Fly(out, "--flood-mavlink 10000", 32000 + (::getpid() % 500) * 10);
  ASSERT_FALSE(m.is_null());
  const nlohmann::json& s = m["sitl"];
  EXPECT_TRUE(s["failures"].empty()) << s["failures"].dump(2);
  EXPECT_GT(s["flood_mavlink"]["frames_per_link"].get<long>(), 70000) << "8 s at 10 kHz";
  EXPECT_FALSE(m["crashed"].get<bool>());
  EXPECT_LT(m["pos_err_rmse_m"].get<double>(), 0.05);
  for (const nlohmann::json& l : s["links"]) {
    EXPECT_LE(l["setpoint_interval_ms"]["p99"].get<double>(), 25.0) << "drone " << l["drone"];
    EXPECT_EQ(l["offboard_lost"], 0);
    const nlohmann::json& d = l["drone_side"];
    EXPECT_GT(d["bad_crc"].get<long>(), 10000) << d.dump();
    EXPECT_GT(d["wrong_system"].get<long>(), 10000) << d.dump();
    EXPECT_GT(d["garbage_bytes"].get<long>(), 100000) << d.dump();
  }
}

// Load: 10,000 well-formed zeta packets a second at each drone's own DDS
// sockets from a stranger without a certificate (RTPS DATA from a writer
// nobody discovered), through the whole scenario, with DDS Security on:
// the setpoint period keeps the bound, the flight its track, and
// no drone took one of them for a peer's zeta (it hears two peers at the
// control rate, not thousands of zetas a second).
TEST(FprSitl, AFloodOfAStrangersZetaPacketsLeavesTheSetpointPeriodWithinBounds) {
  const std::string out = test::FreshPath("sitl_zeta_flood");
  const nlohmann::json m = Fly(out, "--secure --flood-zeta 10000", 35000 + (::getpid() % 500) * 10);
  ASSERT_FALSE(m.is_null());
  const nlohmann::json& s = m["sitl"];
  EXPECT_TRUE(s["failures"].empty()) << s["failures"].dump(2);
  const nlohmann::json& z = s["flood_zeta"];
  EXPECT_GT(z["packets"].get<long>(), 3 * 70000) << "8 s at 10 kHz for each of 3 drones: " << z.dump();
  EXPECT_LT(z["send_errors"].get<long>(), z["packets"].get<long>() / 100) << z.dump();
  for (const nlohmann::json& ports : z["ports_per_drone"]) EXPECT_FALSE(ports.empty()) << "its sockets found";
  EXPECT_FALSE(m["crashed"].get<bool>());
  EXPECT_LT(m["pos_err_rmse_m"].get<double>(), 0.05);
  long sent = 0;
  for (const nlohmann::json& l : s["links"]) sent += l["dds"]["zeta_out"].get<long>();
  for (const nlohmann::json& l : s["links"]) {
    EXPECT_LE(l["setpoint_interval_ms"]["p99"].get<double>(), 25.0) << "drone " << l["drone"];
    EXPECT_EQ(l["offboard_lost"], 0);
    EXPECT_EQ(l["dds"]["dropped"], 0) << "Cyclone refused them before our checks: " << l["dds"].dump();
    EXPECT_LE(l["dds"]["zeta_in"].get<long>(), sent - l["dds"]["zeta_out"].get<long>())
        << "no more than its two peers sent: " << l["dds"].dump();
  }
}

TEST(FprSitl, ADroneKilledInFlightAndRestartedTheOthersLandAndTheNewProcessNeverArms) {
  // Drone 1 killed (SIGKILL) 3 s into the scenario and started again at
  // once; 3 s later the operator sends it an arm.
  const std::string out = test::FreshPath("sitl_restart");
  const nlohmann::json m = Fly(out, "--duration 10 --restart-drone 1@3", 34000 + (::getpid() % 500) * 10);
  ASSERT_FALSE(m.is_null());
  const nlohmann::json& s = m["sitl"];
  EXPECT_TRUE(s["failures"].empty()) << s["failures"].dump(2);
  // Its autopilot: COM_OF_LOSS_T, then its own descent; the others' stay in OFFBOARD.
  EXPECT_EQ(s["links"][1]["offboard_lost"], 1);
  if (s["world"]["behind_since_s"].is_null()) {
    EXPECT_EQ(s["links"][0]["offboard_lost"], 0);
    EXPECT_EQ(s["links"][2]["offboard_lost"], 0);
  } else {
    // The wreck's contacts can slow MuJoCo below real time (CI saw 581 ms
    // behind from 2.3 s after the kill): the world's PX4s then fall silent
    // and the others' links time out too. fpr-sitl says so, as a warning
    // once the robot is down; what the autopilots did after it is not a
    // flight's.
    EXPECT_FALSE(s["warnings"].empty()) << "the lag is reported";
    EXPECT_GE(s["world"]["behind_since_s"].get<double>(), 3.0) << "after the kill, not before";
  }
  // The others fly their failsafe landing (a silent peer, or the agent's
  // failsafe when the robot tilts the marker out of view) and never fly
  // again. (The robot falls: after it the world may fall behind real time
  // or MuJoCo may leave its domain, which end the world as warnings.)
  for (int i : {0, 2}) {
    const std::vector<std::string> path = Transitions(out + "/drone" + std::to_string(i));
    EXPECT_TRUE(Has(path, "landing: peers silent for") || Has(path, "landing: the agent's failsafe"))
        << "drone " << i << ": " << testing::PrintToString(path);
    const auto landing =
        std::find_if(path.begin(), path.end(), [](const std::string& p) { return p.rfind("landing:", 0) == 0; });
    EXPECT_TRUE(std::none_of(landing, path.end(), [](const std::string& p) { return p.rfind("flying:", 0) == 0; }))
        << testing::PrintToString(path);
  }
  // The restarted process: never armed, never sent a setpoint to an
  // autopilot that was still flying its failsafe.
  // (It may never see the marker again: the robot may be down by then.)
  EXPECT_TRUE(fs::exists(out + "/drone1-restarted/summary.json")) << "it ran and stopped";
  const std::vector<std::string> restarted = Transitions(out + "/drone1-restarted");
  EXPECT_FALSE(Has(restarted, "arming:")) << testing::PrintToString(restarted);
  const std::string setpoints = test::ReadTextFile(out + "/drone1-restarted/setpoints.csv");
  EXPECT_EQ(std::count(setpoints.begin(), setpoints.end(), '\n'), 1) << "the header alone";
  // What the robot did is measured (docs/simulator.md), from the kill on.
  const nlohmann::json& a = s["aftermath"];
  EXPECT_DOUBLE_EQ(a["from_s"].get<double>(), 3.0);
  for (const char* k : {"max_tilt_deg", "min_height_m", "final_position", "landed", "crashed"}) {
    EXPECT_TRUE(a.contains(k)) << k;
  }
}

TEST(FprSitl, TheOperatorKilledTheDronesHoldThenLand) {
  const std::string out = test::FreshPath("sitl_operator");
  const nlohmann::json m = Fly(out, "--kill-operator 3", 35000 + (::getpid() % 500) * 10);
  ASSERT_FALSE(m.is_null());
  const nlohmann::json& s = m["sitl"];
  EXPECT_TRUE(s["failures"].empty()) << s["failures"].dump(2);
  for (int i = 0; i < 3; ++i) {
    const std::vector<std::string> path = Transitions(out + "/drone" + std::to_string(i));
    EXPECT_TRUE(Has(path, "landing: the operator silent for")) << "drone " << i << ": " << testing::PrintToString(path);
    EXPECT_EQ(path.back().substr(0, 9), "disarmed:") << testing::PrintToString(path);
    EXPECT_EQ(s["links"][static_cast<std::size_t>(i)]["offboard_lost"], 0) << "the drones, not their autopilots, land";
  }
  EXPECT_TRUE(s["aftermath"]["landed"].get<bool>()) << s["aftermath"].dump(2);
}

TEST(FprSitl, SeparateMachinesEachProgramInItsOwnNetworkNamespace) {
  if (::geteuid() != 0) {
    GTEST_SKIP() << "--netns makes network namespaces, veth pairs and a bridge: it needs root (CI runs it as root)";
  }
  // Root in a container may still be refused namespaces: then say so.
  const std::string probe = "fprprobe" + std::to_string(::getpid() % 100000);
  if (test::RunCommand("ip netns add " + probe + " 2>&1").exit_code != 0) {
    GTEST_SKIP() << "root, but 'ip netns add' is refused here (no CAP_SYS_ADMIN, or no iproute2)";
  }
  test::RunCommand("ip netns del " + probe);
  // And a lossy, late network, injected on the drones' real sockets.
  const std::string out = test::FreshPath("sitl_netns");
  const std::string faults = test::FreshPath("sitl_netns_faults.yaml");
  std::ofstream(faults) << "format: fpr-faults/1\nnetwork: {latency_s: 0.02, jitter_s: 0.01, loss: 0.1}\n";
  const nlohmann::json m = Fly(out, "--netns --faults " + faults, 36000 + (::getpid() % 500) * 10);
  ASSERT_FALSE(m.is_null());
  const nlohmann::json& s = m["sitl"];
  EXPECT_TRUE(s["failures"].empty()) << s["failures"].dump(2);
  EXPECT_TRUE(s["netns"]["separate"].get<bool>());
  // Every program in a namespace of its own, none the world's.
  std::set<std::string> seen = {s["netns"]["world"].get<std::string>()};
  for (const nlohmann::json& p : s["processes"]) {
    const std::string ns = p["netns"].get<std::string>();
    EXPECT_FALSE(ns.empty()) << p["name"];
    EXPECT_TRUE(seen.insert(ns).second) << p["name"] << " shares " << ns;
  }
  // DDS over that network: the drones heard each other and the operator.
  for (const nlohmann::json& l : s["links"]) {
    EXPECT_GT(l["dds"]["zeta_in"].get<long>(), 500) << "drone " << l["drone"];
    EXPECT_GT(l["dds"]["reference_in"].get<long>(), 300) << "drone " << l["drone"];
    EXPECT_EQ(l["offboard_entered"], 1);
    // A tenth lost, each kept one 20-30 ms late.
    const nlohmann::json& f = l["dds"]["faults"];
    const double lost = f["lost"].get<double>(), passed = f["passed"].get<double>();
    EXPECT_NEAR(lost / (lost + passed), 0.1, 0.03) << f.dump();
    EXPECT_GE(f["max_delay_ms"].get<double>(), 20.0);
    EXPECT_LE(f["max_delay_ms"].get<double>(), 30.0);
  }
  EXPECT_LT(m["pos_err_rmse_m"].get<double>(), 0.05);
  // Nothing of the network is left.
  const test::CommandResult links = test::RunCommand("ip -o link show");
  EXPECT_EQ(links.out.find(s["netns"]["bridge"].get<std::string>()), std::string::npos) << links.out;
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
