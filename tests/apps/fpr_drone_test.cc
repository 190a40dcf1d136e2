// fpr-drone and fpr-teleop as a lab runs them, process by process over real
// sockets: three fpr-drone, each on a recorded synthetic flight of its leg
// and a PX4 stand-in (tests/comms/px4_standin.js, node-mavlink) replaying the
// same recording's IMU, and a scripted fpr-teleop, on a DDS domain pinned to
// loopback. The robot does not move in answer (the recordings are fixed), so
// this checks the programs, not the flight: the start that none makes alone,
// the states and their reasons, the setpoints on the wire, and that drone 0
// sent, step for step, what an in-process onboard::DroneNode computes on the
// inputs its log recorded.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "../support/command.h"
#include "drone_setup.h"
#include "fpr/comms/dds.h"
#include "fpr/control/transport.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/csv.h"
#include "fpr/io/extrinsics.h"
#include "fpr/io/image_source.h"
#include "fpr/io/process.h"
#include "fpr/io/sequence.h"
#include "fpr/model/robot_model.h"
#include "fpr/onboard/drone_node.h"

namespace fpr {
namespace {

namespace fs = std::filesystem;
const std::string kBin = std::string(FPR_BINARY_DIR) + "/bin/";
const std::string kRobot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";
const std::string kCamera = std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml";

std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::map<std::string, std::string>> rows;
  std::string line;
  std::vector<std::string> header;
  const auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::string cur;
    for (char c : l) {
      if (c == ',') {
        f.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    f.push_back(cur);
    return f;
  };
  if (!std::getline(in, line)) return rows;
  header = split(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < f.size(); ++k) row[header[k]] = f[k];
    rows.push_back(row);
  }
  return rows;
}

// One run of the three drones and the operator (about 30 s), checked three
// ways in one test: ctest runs each test in its own process, so three tests
// would fly it three times.
class ThreeDrones {
 public:
  static inline std::string dir_;
  static inline bool ran_ = false;
  static inline std::string failure_;
  static inline std::vector<io::ExitStatus> drone_status_;

  static std::string Log(int i) { return dir_ + "/log" + std::to_string(i); }

  static void Fly() {
    dir_ = test::FreshPath("three_drones");
    fs::create_directories(dir_);
    // Loopback only, and a domain of this process's own.
    ::setenv("CYCLONEDDS_URI", fpr::comms::kLoopbackOnlyConfig, 1);
    const int domain = 10 + ::getpid() % 200;
    const int port0 = 30000 + (::getpid() % 1000) * 10;
    // The recordings, rendered side by side.
    std::vector<io::ChildProcess> synth;
    for (int i = 0; i < 3; ++i) {
      const std::string out = dir_ + "/synth" + std::to_string(i) + ".out";
      synth.push_back(io::ChildProcess::Start(
          {kBin + "fpr-synth-sequence", "--out", dir_ + "/seq" + std::to_string(i), "--camera", kCamera, "--flight",
           "paper-like", "--robot", kRobot, "--leg", std::to_string(i), "--duration", "17", "--seed", "3"},
          {out, out}));
    }
    for (io::ChildProcess& p : synth) {
      const std::optional<io::ExitStatus> s = p.Wait(180.0);
      if (!s || !s->Ok()) failure_ = "fpr-synth-sequence: " + (s ? s->Describe() : std::string("timed out"));
    }
    if (!failure_.empty()) return;
    for (int i = 0; i < 3; ++i) {
      const std::string seq = "seq" + std::to_string(i);
      std::ofstream(dir_ + "/drone" + std::to_string(i) + ".yaml")
          << "format: fpr-drone/1\ndrone: " << i << "\nrobot: " << kRobot << "\ncamera:\n  calibration: " << seq
          << "/camera.yaml\n  source: \"sequence:" << seq << "\"\nextrinsics: " << seq
          << "/extrinsics.yaml\nautopilot:\n  url: \"udp://127.0.0.1:" << port0 + i
          << "\"\n  sysid: 1\n  signing_key: null\nnetwork:\n  domain: " << domain
          << "\n  security: off\nlog:\n  images_every: " << (i == 0 ? 1 : 10) << "\n";
    }
    std::ofstream(dir_ + "/script.yaml") << "format: fpr-teleop-script/1\nsteps:\n"
                                         // 8 s to be ready: they take 2-3 s here, more
                                         // on a loaded machine (ctest runs two tests at once)
                                         << "  - {t: 8.0, action: arm}\n"
                                         << "  - {t: 10.5, v_H: [0, 0, 0.2]}\n"
                                         << "  - {t: 12.0, v_H: [0, 0, 0]}\n"
                                         // Drone 0 lands, drone 1 is killed in the air,
                                         // drone 2 flies on until its Ctrl-C.
                                         << "  - {t: 13.5, action: land, drone: 0}\n"
                                         << "  - {t: 13.5, action: kill, drone: 1}\n"
                                         << "  - {t: 14.0, action: end}\n";
    std::vector<io::ChildProcess> standins, drones;
    for (int i = 0; i < 3; ++i) {
      const std::string s = std::to_string(i);
      standins.push_back(
          io::ChildProcess::Start({FPR_NODE_EXECUTABLE, std::string(FPR_SOURCE_DIR) + "/tests/comms/px4_standin.js",
                                   FPR_NPM_MODULES, std::to_string(port0 + i), "--imu", dir_ + "/seq" + s, "--record",
                                   dir_ + "/wire" + s + ".csv", "--duration", "60"},
                                  {dir_ + "/standin" + s + ".out", dir_ + "/standin" + s + ".out"}));
    }
    for (int i = 0; i < 3; ++i) {
      const std::string s = std::to_string(i);
      drones.push_back(io::ChildProcess::Start(
          {kBin + "fpr-drone", "--config", dir_ + "/drone" + s + ".yaml", "--log", Log(i), "--duration", "40"},
          {dir_ + "/drone" + s + ".out", dir_ + "/drone" + s + ".out"}));
    }
    const io::ExitStatus teleop =
        io::RunProcess({kBin + "fpr-teleop", "--robot", kRobot, "--security", "off", "--domain", std::to_string(domain),
                        "--script", dir_ + "/script.yaml"},
                       {dir_ + "/teleop.out", dir_ + "/teleop.out"}, 60.0);
    if (!teleop.Ok()) failure_ += "fpr-teleop: " + teleop.Describe() + "; ";
    // Ctrl-C to each: the two on the ground stop at once, the one in the
    // air lands first.
    for (io::ChildProcess& d : drones) d.Signal(SIGINT);
    for (io::ChildProcess& d : drones) {
      const std::optional<io::ExitStatus> s = d.Wait(30.0);
      drone_status_.push_back(s ? *s : io::ExitStatus{});
    }
    for (io::ChildProcess& s : standins) {
      s.Signal(SIGTERM);
      s.Wait(10.0);
    }
    ran_ = true;
  }
};

void CheckTheStatesAndTheirReasons() {
  const std::string& dir_ = ThreeDrones::dir_;
  const auto& drone_status_ = ThreeDrones::drone_status_;
  const auto Log = ThreeDrones::Log;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(drone_status_[static_cast<std::size_t>(i)].Ok())
        << "drone " << i << ": " << drone_status_[static_cast<std::size_t>(i)].Describe() << "\n"
        << test::ReadTextFile(dir_ + "/drone" + std::to_string(i) + ".out");
    std::vector<std::string> path;
    for (const auto& row : ReadCsv(Log(i) + "/transitions.csv")) {
      if (row.at("from") != row.at("to")) path.push_back(row.at("to") + ": " + row.at("reason"));
    }
    // The flight from the arm on (the ground phase before it may go back
    // and forth between connected and ready): each drone armed on the
    // operator's command and took OFFBOARD; then drone 0 landed on the
    // operator's land and disarmed at touchdown, drone 1 was killed in the
    // air, and drone 2, flying on, landed at its Ctrl-C before it exited.
    // (The recording does not descend when told to: the agent's observer
    // takes the force that holds the robot up as the ground's, as a land
    // detector would.)
    // PX4's order without a local position: OFFBOARD disarmed, then armed in it.
    std::vector<std::string> tail = {"arming: the operator armed", "starting: OFFBOARD engaged",
                                     "flying: armed in OFFBOARD"};
    if (i == 0) tail.insert(tail.end(), {"landing: the operator's land", "disarmed: touched down and disarmed"});
    if (i == 1) tail.insert(tail.end(), {"disarmed: killed by the operator"});
    // Drone 2 lands at its Ctrl-C, or before it on drone 0's zeta: once
    // disarmed beside a robot in the air, drone 0 flags its zeta as a
    // failsafe (it no longer holds its leg), and drone 2's agent lands on a
    // peer's failsafe; which comes first depends on the touchdown's timing.
    if (i == 2) {
      const bool on_peer = std::find(path.begin(), path.end(),
                                     "landing: the agent's failsafe (vision lost beyond its hold; or a peer's "
                                     "failsafe)") != path.end();
      tail.insert(tail.end(), {on_peer ? "landing: the agent's failsafe (vision lost beyond its hold; or a peer's "
                                         "failsafe)"
                                       : "landing: shutdown asked: landing first",
                               "disarmed: touched down and disarmed"});
    }
    ASSERT_GE(path.size(), tail.size()) << test::ReadTextFile(dir_ + "/drone" + std::to_string(i) + ".out");
    EXPECT_EQ(std::vector<std::string>(path.end() - static_cast<std::ptrdiff_t>(tail.size()), path.end()), tail)
        << "drone " << i << ":\n"
        << test::ReadTextFile(dir_ + "/drone" + std::to_string(i) + ".out");
    std::ifstream in(Log(i) + "/summary.json");
    const nlohmann::json summary = nlohmann::json::parse(in);
    EXPECT_EQ(summary["final_state"], "disarmed") << "each stopped on the ground";
    EXPECT_GT(summary["dds"]["zeta_in"].get<long>(), 500) << "two peers at 50 Hz";
    EXPECT_GT(summary["dds"]["reference_in"].get<long>(), 300) << "the operator at 50 Hz";
    // Nothing a peer sent was dropped: malformed or implausible (before its
    // first relative pose a drone withholds its zeta, whose leg angle would
    // be that of no pose).
    EXPECT_EQ(summary["dds"]["dropped"], 0) << summary["dds"].dump();
    EXPECT_GT(summary["dds"]["zeta_withheld_no_pose"].get<long>(), 0) << "the first steps, before a frame";
    EXPECT_EQ(summary["frames_refused"], 0) << "the recordings are the camera file's size";
    EXPECT_EQ(summary["autopilot"]["wrong_system"], 0);
    // The log is a sequence fpr-replay reads.
    EXPECT_NO_THROW(io::SequenceDataset::Open(Log(i)));
  }
}

// The setpoints on the wire (as node-mavlink decoded them) are the log's,
// converted once to PX4's frames: q (w, x, -y, -z), thrust as is.
void CheckTheWireCarriesTheLoggedSetpoints() {
  const std::string& dir_ = ThreeDrones::dir_;
  const auto Log = ThreeDrones::Log;
  for (int i = 0; i < 3; ++i) {
    const auto logged = ReadCsv(Log(i) + "/setpoints.csv");
    const auto wire = ReadCsv(dir_ + "/wire" + std::to_string(i) + ".csv");
    ASSERT_GT(logged.size(), 200u) << "drone " << i;
    ASSERT_EQ(wire.size(), logged.size()) << "drone " << i << ": every setpoint arrives on loopback";
    for (std::size_t k = 0; k < logged.size(); ++k) {
      const auto& a = logged[k];
      const auto& b = wire[k];
      EXPECT_NEAR(std::stod(b.at("qw")), std::stod(a.at("qw")), 1e-6);
      EXPECT_NEAR(std::stod(b.at("qx")), std::stod(a.at("qx")), 1e-6);
      EXPECT_NEAR(std::stod(b.at("qy")), -std::stod(a.at("qy")), 1e-6);
      EXPECT_NEAR(std::stod(b.at("qz")), -std::stod(a.at("qz")), 1e-6);
      EXPECT_NEAR(std::stod(b.at("thrust")), std::stod(a.at("thrust")), 1e-6);
    }
  }
}

// What the node of drone 0 took in, in the order it took it.
class LoggedTransport final : public control::Transport {
 public:
  void Publish(TimeNs, const control::InformationVector&) override {}
  void PublishOperator(TimeNs, const control::OperatorCommand&) override {}
  void DeliverUntil(TimeNs, const std::function<void(int, const control::InformationVector&)>& zeta,
                    const std::function<void(int, const control::OperatorCommand&)>& command) override {
    for (const control::InformationVector& z : zetas) zeta(0, z);
    for (const control::OperatorCommand& c : commands) command(0, c);
    zetas.clear();
    commands.clear();
  }
  std::vector<control::InformationVector> zetas;
  std::vector<control::OperatorCommand> commands;
};

void CheckDroneZeroAgainstTheInProcessNode() {
  const std::string& dir_ = ThreeDrones::dir_;
  const auto Log = ThreeDrones::Log;
  const io::DroneConfig c = io::LoadDroneConfig(dir_ + "/drone0.yaml");
  const model::RobotDescription robot = model::LoadRobotDescription(c.robot);
  const model::RobotModel model(robot);
  const vision::CameraModel camera = io::LoadCamera(c.camera_calibration);
  const io::Extrinsics e = io::LoadExtrinsics(c.extrinsics);
  LoggedTransport transport;
  onboard::DroneNode node(model, 0, apps::DroneAgentConfigOf(c, robot), transport,
                          std::make_unique<onboard::RelativePoseEstimator>(camera, apps::MarkerOf(robot), e.X_BC,
                                                                           e.X_PM, apps::DroneFilterConfig(c, robot)));
  const io::SequenceDataset log = io::SequenceDataset::Open(Log(0));
  const auto references = ReadCsv(Log(0) + "/references.csv");
  const int n = robot.num_legs();
  std::map<TimeNs, control::AutopilotCommand> computed;
  std::size_t frame = 0;
  const auto num = [](const std::map<std::string, std::string>& r, const char* key) { return std::stod(r.at(key)); };
  for (const auto& ev : ReadCsv(Log(0) + "/events.csv")) {
    const std::string& kind = ev.at("kind");
    const TimeNs t = std::stoll(ev.at("t_ns"));
    if (kind == "gyro") {
      node.AddGyro(t, Eigen::Vector3d(num(ev, "a"), num(ev, "b"), num(ev, "c")));
    } else if (kind == "frame") {
      ASSERT_EQ(ev.at("d"), "1") << "every frame's image is in drone 0's log";
      ASSERT_LT(frame, log.frames().size());
      ASSERT_EQ(log.frames()[frame].t_ns, t);
      std::string error;
      const cv::Mat gray = io::ReadGrayImage(log.ImagePath(log.frames()[frame++]), error);
      ASSERT_TRUE(error.empty()) << error;
      node.AddFrame(t, gray);
    } else if (kind == "zeta") {
      control::InformationVector z;
      z.drone = static_cast<int>(num(ev, "a"));
      z.t_ns = t;
      z.theta = num(ev, "b");
      z.v_WB_H = Eigen::Vector3d(num(ev, "c"), num(ev, "d"), num(ev, "e"));
      z.q_HB = Eigen::Quaterniond(num(ev, "i"), num(ev, "f"), num(ev, "g"), num(ev, "h"));
      z.thrust_n = num(ev, "j");
      z.failsafe = num(ev, "k") != 0;
      transport.zetas.push_back(z);
    } else if (kind == "reference") {
      const auto& r = references.at(static_cast<std::size_t>(num(ev, "a")));
      control::OperatorCommand cmd;
      cmd.t_ns = std::stoll(r.at("t_ns"));
      const auto vec = [&](const char* name, int size) {
        Eigen::VectorXd v(size);
        for (int k = 0; k < size; ++k) v(k) = std::stod(r.at(std::string(name) + std::to_string(k)));
        return v;
      };
      cmd.reference.q_d = vec("q_d", 7 + n);
      cmd.reference.nu_d = vec("nu_d", 6 + n);
      cmd.reference.nudot_d = vec("nudot_d", 6 + n);
      cmd.reference.tau_e_d = vec("tau_e_d", 6 + n);
      transport.commands.push_back(cmd);
    } else if (kind == "step") {
      onboard::AutopilotState ap;
      ap.rpy_O = Eigen::Vector3d(num(ev, "a"), num(ev, "b"), num(ev, "c"));
      ap.v_WB_B = Eigen::Vector3d(num(ev, "d"), num(ev, "e"), num(ev, "f"));
      node.Step(t, ap);
      computed[t] = node.agent().command();
    } else if (kind == "land") {
      node.Land();
    }
  }
  int compared = 0;
  for (const auto& s : ReadCsv(Log(0) + "/setpoints.csv")) {
    if (s.at("agent") != "1") continue;
    const TimeNs t = std::stoll(s.at("t_ns"));
    ASSERT_EQ(computed.count(t), 1u) << "a setpoint at a step the log does not have: " << t;
    const control::AutopilotCommand& a = computed.at(t);
    // Bit for bit: the same inputs, the same code.
    EXPECT_EQ(a.q_OB.w(), num(s, "qw"));
    EXPECT_EQ(a.q_OB.x(), num(s, "qx"));
    EXPECT_EQ(a.q_OB.y(), num(s, "qy"));
    EXPECT_EQ(a.q_OB.z(), num(s, "qz"));
    EXPECT_EQ(a.thrust, num(s, "thrust"));
    ++compared;
  }
  EXPECT_GT(compared, 200) << "the agent's setpoints from OFFBOARD to the kill";
}

TEST(FprDrone, ThreeDronesAndTheOperatorOverRealSockets) {
  ThreeDrones::Fly();
  ASSERT_TRUE(ThreeDrones::ran_ && ThreeDrones::failure_.empty()) << ThreeDrones::failure_;
  {
    SCOPED_TRACE("the states and their reasons");
    CheckTheStatesAndTheirReasons();
  }
  {
    SCOPED_TRACE("the setpoints on the wire");
    CheckTheWireCarriesTheLoggedSetpoints();
  }
  {
    SCOPED_TRACE("drone 0 against the in-process node");
    CheckDroneZeroAgainstTheInProcessNode();
  }
}

}  // namespace
}  // namespace fpr
