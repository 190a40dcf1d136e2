// fpr-sitl: a scenario flown by the real programs, process by process, over
// real sockets (DESIGN.md section 8). The simulator is the world: MuJoCo's
// robot, one simulated PX4 per quadrotor on a MAVLink 2 UDP endpoint (PX4
// SITL's ports, 14540 + i), each camera's rendered frames on DDS
// (sensor_msgs/Image + CameraInfo, stamped at mid-exposure) and /clock. It
// starts n fpr-drone (their data/drones/sitl-drone<i>.yaml) and a scripted
// fpr-teleop (the scenario's operator track), flies the arm, the take-off
// from the launch stand, the task and the landing in real time, and writes
// the same metrics.json and logs as fpr-sim, plus each process's CPU, the
// setpoint period at the autopilots and the message counts on each link.
// docs/simulator.md.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "data_path.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/common/files.h"
#include "fpr/common/pose.h"
#include "fpr/comms/dds.h"
#include "fpr/comms/dds_security.h"
#include "fpr/comms/link.h"
#include "fpr/comms/mavlink_messages.h"
#include "fpr/comms/mavlink_signing.h"
#include "fpr/estimation/consistency.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/clock.h"
#include "fpr/io/csv.h"
#include "fpr/io/drone_config.h"
#include "fpr/io/metrics_json.h"
#include "fpr/io/output.h"
#include "fpr/io/process.h"
#include "fpr/sim/scenario_run.h"
#include "fpr/sitl/simulated_px4.h"
#include "fpr/sitl/sitl_run.h"
#include "sitl_network.h"

namespace fpr {
namespace {

namespace fs = std::filesystem;
using io::MonotonicNs;

std::atomic<int> g_signals{0};

// The children's process groups, for a crash of fpr-sitl itself: its
// fatal-signal handler kills them (kill(2) is async-signal-safe) before
// the default action, so that no fpr-drone outlives the world it flew in.
constexpr int kMaxChildren = 64;
std::atomic<pid_t> g_children[kMaxChildren];

void RememberChild(pid_t pid) {
  for (std::atomic<pid_t>& c : g_children) {
    pid_t none = 0;
    if (c.compare_exchange_strong(none, pid)) return;
  }
}

void KillChildrenAndDie(int sig) {
  for (std::atomic<pid_t>& c : g_children) {
    const pid_t p = c.load();
    if (p > 0) ::kill(-p, SIGKILL);
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

// A process event of the run: drone i killed (SIGKILL) or restarted at a
// scenario time, or the operator killed.
struct ProcessEvent {
  enum class Kind { kKillDrone, kRestartDrone, kKillOperator } kind = Kind::kKillDrone;
  int drone = -1;
  double t = 0;  // scenario seconds
  bool done = false;
};

struct Options {
  std::string scenario;
  std::string out;
  std::vector<std::string> drone_files;  // default: data/drones/sitl-drone<i>.yaml
  std::uint64_t seed = 1;
  double duration = 0;
  int port_base = -1;  // -1: the drone files' ports
  int domain = -1;     // -1: the drone files' domain
  double arm_at_s = 8.0;
  std::vector<std::string> kill_drone, restart_drone;
  double kill_operator_s = -1;
  std::vector<std::string> px4_params;  // NAME=VALUE of the simulated PX4s
  std::string faults;                   // fpr-faults/1: the camera's in the world, the network's in each fpr-drone
  double flood_zeta_hz = 0;             // a stranger's zeta packets per second to each drone's DDS sockets
  double flood_mavlink_hz = 0;          // bogus MAVLink frames per second on each drone's link, during the scenario
  bool netns = false;
  bool lockstep = false;
  bool secure = false;  // a key set of the run's own, every participant on DDS Security
  bool force = false;
  bool quiet = false;
};

// --px4 NAME=VALUE: PX4's parameters that the simulated PX4s honour.
void ApplyPx4Param(const std::string& s, sitl::SimulatedPx4Config& c) {
  const std::size_t eq = s.find('=');
  const std::string name = s.substr(0, eq);
  const std::optional<double> v = eq == std::string::npos ? std::nullopt : ParseNumber(s.substr(eq + 1));
  if (!v) throw ConfigError("--px4 '" + s + "': expected NAME=NUMBER (e.g. COM_OF_LOSS_T=1.0)");
  const auto positive = [&](double& field) {
    if (!(*v > 0)) throw ConfigError("--px4 " + name + " must be > 0, got '" + s.substr(eq + 1) + "'");
    field = *v;
  };
  if (name == "COM_OF_LOSS_T") {
    positive(c.offboard_loss_timeout_s);
  } else if (name == "MPC_LAND_SPEED") {
    positive(c.land_speed_m_s);
  } else if (name == "COM_DISARM_LAND") {
    positive(c.disarm_after_land_s);
  } else if (name == "COM_DISARM_PRFLT") {
    c.preflight_disarm_s = *v;  // <= 0: never, as PX4's
  } else {
    throw ConfigError("--px4 '" + name +
                      "': the simulated PX4 honours COM_OF_LOSS_T, MPC_LAND_SPEED, COM_DISARM_LAND and "
                      "COM_DISARM_PRFLT");
  }
}

// "I@T" -> (I, T).
ProcessEvent ParseEvent(const std::string& s, ProcessEvent::Kind kind, const char* option) {
  const std::size_t at = s.find('@');
  ProcessEvent e;
  e.kind = kind;
  try {
    if (at == std::string::npos) throw std::invalid_argument("no @");
    std::size_t used = 0;
    e.drone = std::stoi(s.substr(0, at), &used);
    if (used != at) throw std::invalid_argument("index");
    // The one number parser (finite only): std::stod took "nan" and "inf",
    // and a NaN time killed at 0.
    const std::optional<double> t = ParseNumber(s.substr(at + 1));
    if (!t || *t < 0) throw std::invalid_argument("time");
    e.t = *t;
  } catch (const std::exception&) {
    throw ConfigError(std::string(option) + " '" + s +
                      "': expected DRONE@SECONDS, a finite time >= 0 (e.g. 1@10: drone 1 at 10 s)");
  }
  return e;
}

// The drone's file as flown: its paths made absolute, the autopilot port
// and the DDS domain replaced when asked, the log images off (SITL's logs
// would be gigabytes); written into the run's folder.
std::string EffectiveDroneFile(const std::string& file, int index, const Options& o, const std::string& dir,
                               const std::string& keys) {
  YAML::Node y;
  // Read once, as a regular file of bounded size; checked as every
  // configuration file is (its aliases' expansion bounded: ConfigNode), then
  // edited as YAML.
  const std::string text = ReadRegularFile(file, kMaxConfigFileBytes, "drone file");
  ConfigNode::LoadString(text, file);
  try {
    y = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": " + e.what());
  }
  const fs::path base = fs::absolute(file).parent_path();
  const auto absolute = [&](YAML::Node node) {
    if (node && node.IsScalar() && !node.as<std::string>().empty() && node.as<std::string>() != "null") {
      const fs::path p(node.as<std::string>());
      node = (p.is_absolute() ? p : (base / p).lexically_normal()).string();
    }
  };
  absolute(y["robot"]);
  absolute(y["extrinsics"]);
  absolute(y["filter"]);
  if (y["camera"]) absolute(y["camera"]["calibration"]);
  if (y["autopilot"] && y["autopilot"]["signing_key"] && !y["autopilot"]["signing_key"].IsNull()) {
    absolute(y["autopilot"]["signing_key"]);
  }
  // On loopback the port alone; in its own namespace on every interface
  // (the simulated PX4 sends from the bridge).
  if (o.port_base >= 0) {
    y["autopilot"]["url"] = std::string(o.netns ? "udp://:" : "udp://127.0.0.1:") + std::to_string(o.port_base + index);
  }
  if (o.domain >= 0) y["network"]["domain"] = o.domain;
  // DDS Security: the run's key set (--secure), else none: a set of the
  // user's would not hold the world's certificate.
  y["network"]["security"] = keys.empty() ? std::string("off") : keys;
  if (!y["log"]) y["log"] = YAML::Node(YAML::NodeType::Map);
  y["log"]["images_every"] = 0;
  YAML::Emitter e;
  e << y;
  const std::string out = dir + "/drone" + std::to_string(index) + ".yaml";
  io::WriteFileAtomically(out, std::string("# ") + file + " as fpr-sitl flies it\n" + e.c_str() + "\n");
  return out;
}

// CPU seconds of a running process, from /proc (0 once it has gone).
double ProcessCpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(in, line)) return 0;
  const std::size_t close = line.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream rest(line.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int k = 3; k <= 15 && rest >> field; ++k) {
    if (k == 14) utime = std::stod(field);
    if (k == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// The UDP ports a process has open within [lo, hi) (its DDS sockets):
// /proc/PID/fd's socket inodes looked up in /proc/net/udp.
std::vector<int> UdpPortsOf(pid_t pid, int lo, int hi) {
  std::vector<std::string> inodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
    std::error_code ec2;
    const std::string target = std::filesystem::read_symlink(e.path(), ec2).string();
    if (target.rfind("socket:[", 0) == 0) inodes.push_back(target.substr(8, target.size() - 9));
  }
  std::vector<int> ports;
  std::ifstream udp("/proc/net/udp");
  std::string line;
  std::getline(udp, line);  // the header
  while (std::getline(udp, line)) {
    std::istringstream f(line);
    std::string slot, local, remote, state, queues, timer, retr, uid, timeout, inode;
    f >> slot >> local >> remote >> state >> queues >> timer >> retr >> uid >> timeout >> inode;
    const auto colon = local.find(':');
    if (colon == std::string::npos || std::find(inodes.begin(), inodes.end(), inode) == inodes.end()) continue;
    const int port = static_cast<int>(std::stol(local.substr(colon + 1), nullptr, 16));
    if (port >= lo && port < hi) ports.push_back(port);
  }
  std::sort(ports.begin(), ports.end());
  return ports;
}

// One RTPS message (RTPS 2.1 as Cyclone sends it): the header, INFO_TS and
// a DATA submessage from a writer of a participant nobody discovered, to
// any reader, carrying `payload` (its encapsulation header included).
std::vector<std::uint8_t> RtpsData(std::uint32_t sn, TimeNs unix_ns, const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> m;
  m.reserve(64 + payload.size());
  const auto put = [&](std::initializer_list<std::uint8_t> bytes) {
    for (std::uint8_t b : bytes) m.push_back(b);
  };
  put({'R', 'T', 'P', 'S', 2, 1, 0x01, 0x10});                        // protocol 2.1, vendor 1.16 (Cyclone)
  put({0x01, 0x10, 0x5e, 0x1f, 0xde, 0xad, 0xbe, 0xef, 0, 0, 0, 1});  // GUID prefix
  const auto u32 = [&](std::uint32_t v) {
    for (int k = 0; k < 4; ++k) m.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
  };
  put({0x09, 0x01, 8, 0});  // INFO_TS, little endian, 8 bytes
  u32(static_cast<std::uint32_t>(unix_ns / kNsPerSecond));
  u32(static_cast<std::uint32_t>(static_cast<double>(unix_ns % kNsPerSecond) * 4.294967296));  // 2^-32 s units
  const std::size_t padded = (payload.size() + 3) / 4 * 4;
  const std::size_t length = 20 + padded;
  m.insert(m.end(), {0x15, 0x05, static_cast<std::uint8_t>(length & 0xFF), static_cast<std::uint8_t>(length >> 8)});
  m.insert(m.end(), {0, 0, 16, 0});                   // extra flags; octetsToInlineQos
  m.insert(m.end(), {0, 0, 0, 0, 0, 0, 0x12, 0x03});  // reader: unknown; writer: a user writer without a key
  u32(0);
  u32(sn);  // sequence number
  m.insert(m.end(), payload.begin(), payload.end());
  m.resize(m.size() + padded - payload.size(), 0);
  return m;
}

struct Managed {
  std::string name;
  std::vector<std::string> prefix;  // --netns: ip netns exec NS env CYCLONEDDS_URI=...
  std::vector<std::string> argv;
  std::string output;
  std::optional<io::ChildProcess> process;
  double started_s = 0;  // world seconds
  double cpu_s = 0;      // the last reading while it ran
  std::string netns;     // its network namespace (/proc/PID/ns/net), read once it runs
  std::optional<io::ExitStatus> status;
  bool expected_end = false;  // killed or stopped by us, or its script ended
  std::string failure;
  // Lockstep: whether it has answered a tick since it started, and the
  // latest tick it answered (the world waits only for those that joined).
  bool joined = false;
  TimeNs answered = -1;

  void Start(double world_s) {
    std::vector<std::string> full = prefix;
    full.insert(full.end(), argv.begin(), argv.end());
    process.emplace(io::ChildProcess::Start(full, {output, output}));
    netns.clear();
    RememberChild(process->pid());
    started_s = world_s;
    status.reset();
    expected_end = false;
    joined = false;
    answered = -1;
  }
  bool Running() { return process && process->running() && !(status = process->Wait(0.0)); }
};

std::string Tail(const std::string& path, std::size_t lines) {
  std::ifstream in(path);
  std::deque<std::string> last;
  for (std::string l; std::getline(in, l);) {
    last.push_back(l);
    if (last.size() > lines) last.pop_front();
  }
  std::string s;
  for (const std::string& l : last) s += "    " + l + "\n";
  return s;
}

// From a drone's flight log (events.csv, the node's inputs in the order
// used): for each frame, from its mid-exposure to the step that first used
// it, when that step's setpoint left for the autopilot; ms, on the drone's
// clock (the exposure stamp came over DDS on the realtime clock).
std::vector<double> FrameToSetpointMs(const std::string& log_dir) {
  std::vector<double> out;
  if (!fs::exists(log_dir + "/events.csv")) return out;
  const io::CsvTable ev = io::CsvTable::Load(log_dir + "/events.csv");
  const std::size_t kind = ev.Column("kind"), t = ev.Column("t_ns");
  std::vector<std::int64_t> pending;
  for (std::size_t r = 0; r < ev.Rows(); ++r) {
    if (ev.Cell(r, kind) == "frame") pending.push_back(ev.Int64(r, t));
    if (ev.Cell(r, kind) != "step") continue;
    for (std::int64_t e : pending) out.push_back(1e-6 * static_cast<double>(ev.Int64(r, t) - e));
    pending.clear();
  }
  return out;
}

// The load's weight as drone 0's observer saw it (setpoints.csv's fz_e),
// averaged as fpr-sim averages it: 5 s from load_settle_s after the pickup.
void LoadEstimateFromLog(const sim::Scenario& sc, const std::string& log_dir, TimeNs world_zero, double scenario_start,
                         nlohmann::json& m) {
  if (!sc.sim.world.load || !m.contains("pickup_time_s") || !fs::exists(log_dir + "/setpoints.csv")) return;
  const double from = m["pickup_time_s"].get<double>() + sc.load_settle_s, to = from + 5.0;
  const io::CsvTable sp = io::CsvTable::Load(log_dir + "/setpoints.csv");
  const std::size_t t = sp.Column("t_ns"), fz = sp.Column("fz_e");
  double sum = 0, sq = 0;
  long count = 0;
  for (std::size_t r = 0; r < sp.Rows(); ++r) {
    const double s = SecondsFromNs(sp.Int64(r, t) - world_zero) - scenario_start;
    if (s < from || s >= to) continue;
    const double f = sp.Double(r, fz);
    sum += f;
    sq += f * f;
    ++count;
  }
  if (count == 0) return;
  const double mean = sum / static_cast<double>(count);
  const double weight = -sc.sim.world.load->mass * model::kGravity;
  m["force_est_n"] = mean;
  m["force_est_std_n"] = std::sqrt(std::max(0.0, sq / static_cast<double>(count) - mean * mean));
  m["force_est_window_s"] = static_cast<double>(count) / sc.sim.control_rate_hz;
  m["force_true_n"] = weight;
  m["force_est_err_n"] = std::abs(mean - weight);
  m["force_est_source"] = log_dir + "/setpoints.csv";
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

int Run(const Options& o, const char* argv0) {
  // ---- The scenario, as fpr-sim configures it, with the world external.
  sim::Scenario sc = sim::LoadScenario(apps::ResolveData(o.scenario, "scenarios", "scenario", argv0));
  if (o.duration > 0) sc.duration_s = o.duration;
  sc.sim.seed = o.seed;
  if (sc.sim.mode != sim::ControllerMode::kDecentralized || sc.sim.estimation != sim::EstimationMode::kVision) {
    throw ConfigError(
        sc.source +
        ": SITL flies fpr-drone, which estimates from its camera: the scenario must be "
        "decentralized with estimation vision (it is " +
        std::string(sc.sim.mode == sim::ControllerMode::kDecentralized ? "decentralized" : "centralized") + ", " +
        (sc.sim.estimation == sim::EstimationMode::kVision ? "vision" : "noisy truth") + ")");
  }
  if (!(sc.duration_s > sc.metrics_from_s)) {
    throw ConfigError("the duration (" + std::to_string(sc.duration_s) + " s) must be longer than metrics_from_s");
  }
  const std::string camera_file =
      !sc.camera_file.empty() ? sc.camera_file : apps::ResolveData("rpi-v2-640x480", "cameras", "camera", argv0);
  sc.sim.cameras.camera = io::LoadCameraInfoYaml(camera_file);
  sc.sim.mode = sim::ControllerMode::kExternal;
  // Faults: the cameras' (frame drops, blackouts) in the world; the
  // network's on each drone's real sockets (fpr-drone --faults).
  if (!o.faults.empty()) sim::LoadFaults(o.faults, sc.robot.num_legs(), sc.duration_s, sc.sim);
  // The scenario's simulated operator (a human watching the platform) is
  // fpr-teleop's, on the platform's pose fpr-sitl publishes (its script's
  // `watch`); the driver's copy only scores against the track alone.
  const int n = sc.robot.num_legs();

  std::vector<ProcessEvent> events;
  for (const std::string& s : o.kill_drone)
    events.push_back(ParseEvent(s, ProcessEvent::Kind::kKillDrone, "--kill-drone"));
  for (const std::string& s : o.restart_drone) {
    events.push_back(ParseEvent(s, ProcessEvent::Kind::kRestartDrone, "--restart-drone"));
  }
  for (const ProcessEvent& e : events) {
    if (e.kind != ProcessEvent::Kind::kKillOperator && (e.drone < 0 || e.drone >= n))
      throw ConfigError("no drone " + std::to_string(e.drone) + " (the robot has " + std::to_string(n) + ")");
    if (!(e.t >= 0 && e.t <= sc.duration_s)) {
      char text[160];
      std::snprintf(text, sizeof text, "an event at %.6g s is outside the scenario's [0, %.6g] s", e.t, sc.duration_s);
      throw ConfigError(text);
    }
  }
  if (o.kill_operator_s >= 0) events.push_back({ProcessEvent::Kind::kKillOperator, -1, o.kill_operator_s, false});

  // ---- The run's folder and the drones' files as flown.
  io::PrepareRunFolder(o.out, {"metrics.json", "log.csv", "quadrotors.csv", "teleop-script.yaml"}, o.force);
  if (o.force) {
    // The programs' own folders of the run replaced (PrepareRunFolder
    // clears fpr-sitl's files; each fpr-drone refuses a log folder in use).
    for (int i = 0; i < n; ++i) {
      for (const std::string& d : {"/drone" + std::to_string(i), "/drone" + std::to_string(i) + "-restarted"}) {
        fs::remove_all(o.out + d);
      }
    }
  }
  const std::string config_dir = o.out + "/config";
  fs::create_directories(config_dir);
  // --secure: a key set of the run's own (fpr-keys'), with the world as a
  // participant that publishes the cameras, /clock and what SITL adds.
  const std::string keys = o.secure ? fs::absolute(o.out + "/keys").string() : std::string();
  if (o.secure) fs::create_directories(keys);  // the files name it; the set is made below
  std::vector<std::string> files;
  std::vector<io::DroneConfig> drones;
  for (int i = 0; i < n; ++i) {
    const std::string given =
        i < static_cast<int>(o.drone_files.size())
            ? o.drone_files[static_cast<std::size_t>(i)]
            : apps::ResolveData("sitl-drone" + std::to_string(i), "drones", "drone configuration", argv0);
    if (!o.drone_files.empty() && static_cast<int>(o.drone_files.size()) != n) {
      throw ConfigError(std::to_string(o.drone_files.size()) + " --drone files for a robot of " + std::to_string(n) +
                        " legs");
    }
    files.push_back(EffectiveDroneFile(given, i, o, config_dir, keys));
    drones.push_back(io::LoadDroneConfig(files.back()));
    drones.back().source = given;  // the faults named in the user's file
  }
  sitl::CheckDroneConfigs(drones, sc, *sc.sim.cameras.camera);
  const int domain = drones[0].domain;
  if (o.secure) {
    comms::KeySetConfig kc;
    kc.drones = n;
    kc.domain = domain;
    kc.valid_days = 2;
    comms::MakeKeySet(keys, kc, true);
    comms::IssueParticipant(keys, "world", domain, {"rt/clock", "rt/fpr/drone*/camera/*", "rt/fpr/sitl/*"}, 2, 0, true);
  }

  sitl::Timeline tl;
  tl.arm_at_s = o.arm_at_s;
  tl.duration_s = sc.duration_s;
  const std::string script = o.out + "/teleop-script.yaml";

  // ---- The world.
  sim::Simulation simulation(sc.robot, sc.sim);
  const model::RobotModel& model = simulation.model();
  const Eigen::VectorXd q_start = model.NominalConfiguration(PoseFromPositionQuaternion(
      sc.start_position, Eigen::Quaterniond(Eigen::AngleAxisd(sc.start_yaw, Eigen::Vector3d::UnitZ()))));
  Eigen::VectorXd q0 = q_start;
  q0.head<3>() += sc.start_offset;
  simulation.Reset(q0);
  simulation.world().Hold(true);
  sim::ScenarioDriver driver(sc, simulation, q_start, o.seed);
  // quadrotors.csv with fpr-sim's decentralized columns: X_PB's truth, the
  // drone's estimate (its newest on /fpr/drone<i>/pose) and its agent's
  // mode (its status); the raw measurements stay in the drones' own logs.
  sim::RunLog log(o.out, n, true);
  sim::RunMetrics metrics(sc, n, false);
  control::ControlReference reference;  // sized once: the driver's filter writes into it
  reference.q_d = q_start;
  reference.nu_d = reference.nudot_d = reference.tau_e_d = Eigen::VectorXd::Zero(model.nv());

  if (o.flood_zeta_hz > 0 && o.netns) {
    throw ConfigError("--flood-zeta sends to the programs' sockets on this machine's loopback: not with --netns");
  }
  // ---- Separate machines: each program in its own network namespace.
  std::optional<apps::SitlNetwork> network;
  if (o.netns) {
    network.emplace(n + 1);
    ::setenv("CYCLONEDDS_URI", apps::SitlNetwork::DdsConfig(network->bridge()).c_str(), 1);
  }
  // Lockstep waits, each tick, for the reliable writers' acknowledgements
  // (dds_wait_for_acks). Cyclone asks for them with its writers' periodic
  // heartbeat, every 100 ms by default: a tick then took 100-200 ms
  // (measured: 0.15x real time). Heartbeats every millisecond: 2.7x. For
  // fpr-sitl and the programs it starts (CYCLONEDDS_URI is a list).
  if (o.lockstep) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    const std::string fast =
        "<Internal><HeartbeatInterval min=\"0 ms\" minsched=\"1 ms\">1 ms</HeartbeatInterval></Internal>";
    ::setenv("CYCLONEDDS_URI", (uri != nullptr && *uri != '\0' ? std::string(uri) + "," + fast : fast).c_str(), 1);
  }
  // ---- Its network ends: DDS (CYCLONEDDS_URI applies) and the autopilots' UDP.
  // The programs' clock: the monotonic clock (world time 0 when they
  // start), or in lockstep /clock, whose ticks are kLockstepEpochNs + the
  // world's time; DDS stamps are then that time unconverted (ROS 2's
  // use_sim_time). The epoch keeps every stamp positive and far from the
  // programs' "never" of 0.
  constexpr TimeNs kLockstepEpochNs = 1'000 * kNsPerSecond;
  const TimeNs unix_minus_monotonic = io::UnixMinusMonotonicNs();
  const TimeNs dds_offset = o.lockstep ? 0 : unix_minus_monotonic;
  std::optional<comms::DdsSecurityFiles> security;
  if (o.secure) security = comms::SecurityFilesIn(keys, "world");
  comms::DdsParticipant participant(domain, security ? &*security : nullptr);
  std::vector<std::unique_ptr<comms::DdsImagePublisher>> cameras;
  comms::DdsClockPublisher clock(participant);
  std::vector<std::string> pose_topics;
  for (int j = 0; j < n; ++j) pose_topics.push_back(comms::PoseTopic(j));
  comms::DdsPoseSubscriber poses(participant, pose_topics, dds_offset, o.lockstep);
  comms::DdsPosePublisher platform(participant, comms::kWatchedPlatformTopic, "W", dds_offset, o.lockstep);
  // The drones' statuses (their agents' modes for quadrotors.csv), read as
  // the operator's table reads them.
  comms::DdsTransportConfig watch_config;
  watch_config.drones = n;
  watch_config.self = comms::DdsTransport::kOperator;
  watch_config.unix_minus_monotonic_ns = dds_offset;
  watch_config.lockstep = o.lockstep;
  watch_config.watch_only = true;
  comms::DdsTransport statuses(participant, watch_config);
  struct Seen {
    Pose X_PB = Pose::Identity();
    TimeNs stamp = -1;
    control::AgentMode mode;
  };
  std::vector<Seen> seen(static_cast<std::size_t>(n));
  const vision::CameraModel& cam = *sc.sim.cameras.camera;
  std::vector<std::unique_ptr<comms::Link>> links;
  std::vector<std::unique_ptr<sitl::SimulatedPx4>> px4;
  const control::ThrustCurve curve{sc.robot.thrust_max, sc.robot.thrust_model_factor};
  TimeNs world_zero = 0;  // the programs' clock at world time 0
  TimeNs wall_zero = 0;   // the monotonic clock then
  std::vector<std::vector<double>> intervals(static_cast<std::size_t>(n));
  std::vector<TimeNs> last_setpoint(static_cast<std::size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    const io::DroneConfig& c = drones[static_cast<std::size_t>(i)];
    cameras.push_back(
        std::make_unique<comms::DdsImagePublisher>(participant, c.camera_location, dds_offset, o.lockstep));
    const comms::LinkUrl url = comms::ParseLinkUrl(c.autopilot_url);
    links.push_back(comms::OpenLink("udpout://" + (network ? network->Address(i) : std::string("127.0.0.1")) + ":" +
                                    std::to_string(url.port)));
    sitl::SimulatedPx4Config pc;
    pc.sysid = static_cast<std::uint8_t>(c.autopilot_sysid);
    pc.clock_drift_ppm = 20.0 * (i + 1);  // each crystal its own
    for (const std::string& param : o.px4_params) ApplyPx4Param(param, pc);
    if (!c.signing_key.empty()) pc.signing_key = io::LoadSigningKey(c.signing_key);
    // The signing clock is Unix time; world time 0 is about now.
    pc.unix_minus_sim_ns = unix_minus_monotonic + MonotonicNs();
    comms::Link* link = links.back().get();
    px4.push_back(
        std::make_unique<sitl::SimulatedPx4>(pc, curve, [link](std::span<const std::uint8_t> b) { link->Write(b); }));
    px4.back()->on_event([&, i](TimeNs t, const std::string& e) {
      if (!o.quiet) std::fprintf(stderr, "[%8.3f] px4 %d: %s\n", SecondsFromNs(t), i, e.c_str());
    });
    px4.back()->on_setpoint([&, i](TimeNs t_arrival, const control::AutopilotCommand&) {
      // Real time: when the bytes arrived, to the microsecond. Lockstep:
      // the tick they were handled at (the world's clock).
      const TimeNs now = o.lockstep ? t_arrival : MonotonicNs();
      TimeNs& last = last_setpoint[static_cast<std::size_t>(i)];
      if (last >= 0 && px4[static_cast<std::size_t>(i)]->armed()) {
        intervals[static_cast<std::size_t>(i)].push_back(1e3 * SecondsFromNs(now - last));
      }
      last = now;
    });
  }

  // ---- The programs, their clock's zero (the world's) now.
  wall_zero = MonotonicNs();
  world_zero = o.lockstep ? kLockstepEpochNs : wall_zero;
  const fs::path bin = fs::canonical("/proc/self/exe").parent_path();
  std::vector<Managed> procs;
  for (int i = 0; i < n; ++i) {
    Managed m;
    m.name = "fpr-drone " + std::to_string(i);
    m.argv = {(bin / "fpr-drone").string(), "--config", files[static_cast<std::size_t>(i)], "--log",
              o.out + "/drone" + std::to_string(i), "--force",
              // A bound should fpr-sitl be killed outright (SIGKILL leaves no handler to run).
              "--duration", std::to_string(static_cast<int>(tl.End() + 60))};
    if (sc.sim.bus.any()) {
      // The faults' windows in scenario seconds: their zero is the scenario's.
      const TimeNs t0 = world_zero + NsFromSeconds(tl.ScenarioStart()) + dds_offset;
      m.argv.insert(m.argv.end(), {"--faults", fs::absolute(o.faults).string(), "--faults-t0", std::to_string(t0)});
    }
    if (o.lockstep) m.argv.push_back("--lockstep");
    m.output = o.out + "/drone" + std::to_string(i) + ".out";
    if (network) m.prefix = network->Prefix(i);
    procs.push_back(std::move(m));
  }
  {
    Managed m;
    m.name = "fpr-teleop";
    m.argv = {(bin / "fpr-teleop").string(),
              "--robot",
              sc.robot_file,
              "--domain",
              std::to_string(domain),
              "--script",
              script,
              "--security",
              keys.empty() ? std::string("off") : keys};
    if (o.lockstep) m.argv.push_back("--lockstep");
    m.output = o.out + "/teleop.out";
    if (network) m.prefix = network->Prefix(n);
    procs.push_back(std::move(m));
  }
  Managed& teleop = procs.back();
  // Lockstep: each program's answers (procs' order: drone0.., operator).
  std::optional<comms::DdsClockSubscriber> answers;
  if (o.lockstep) {
    std::vector<std::string> topics;
    for (int i = 0; i < n; ++i) topics.push_back(comms::LockstepAnswerTopic("drone" + std::to_string(i)));
    topics.push_back(comms::LockstepAnswerTopic("operator"));
    answers.emplace(participant, topics);
  }
  // A drone restarted in flight: the operator tries to arm it 3 s later
  // (it must refuse while the robot flies, without an allow-rejoin).
  std::vector<sitl::ScriptAction> actions;
  for (const ProcessEvent& e : events) {
    if (e.kind == ProcessEvent::Kind::kRestartDrone) actions.push_back({e.t + 3.0, "arm", e.drone});
  }
  io::WriteFileAtomically(script, sitl::TeleopScript(sc, tl, actions));
  for (Managed& m : procs) m.Start(0.0);

  // ---- The loop, in real time: one autopilot step per period.
  const double dt = 1.0 / sc.sim.autopilot_rate_hz;
  const TimeNs period = NsFromSeconds(dt);
  const int per_control = static_cast<int>(std::lround(sc.sim.autopilot_rate_hz / sc.sim.control_rate_hz));
  std::vector<Eigen::Vector3d> v_prev(static_cast<std::size_t>(n), Eigen::Vector3d::Zero());
  std::vector<estimation::PoseRmse> filtered(static_cast<std::size_t>(n));
  std::deque<std::pair<double, std::vector<Pose>>> truth;  // (world s, X_PB of each drone), the last 2 s
  std::vector<long> poses_in(static_cast<std::size_t>(n), 0);
  std::array<std::uint8_t, 2048> buffer{};
  std::vector<pollfd> fds;
  for (const auto& l : links) fds.push_back({l->fd(), POLLIN, 0});
  std::vector<std::string> failures, warnings;
  std::optional<double> released_s;
  // From the first fault on (a program killed), what the robot does.
  std::optional<sitl::Aftermath> aftermath;
  for (const ProcessEvent& e : events) {
    if (!aftermath || e.t < aftermath->from_s()) aftermath.emplace(e.t);
  }
  long takeoff_saturations = 0;
  long ticks = 0, late_ticks = 0;
  double max_lag_ms = 0;
  std::optional<double> behind_since_s;  // scenario time it first fell 250 ms behind
  bool behind_after_crash = false;       // ... once the robot had come down or tipped over
  bool stopping = false;
  double stop_at_s = -1;
  TimeNs next = wall_zero;
  const double scenario_start = tl.ScenarioStart();
  rusage usage0{};
  ::getrusage(RUSAGE_SELF, &usage0);
  double last_cpu_sample = 0;

  // --flood-mavlink: what a broken radio or a stranger on the link sends, in
  // turn: line noise, frames of the autopilot's messages with a bad CRC,
  // well-formed frames of another system (77), a frame cut short.
  struct Flood {
    std::vector<std::vector<std::uint8_t>> frames;
  };
  std::optional<Flood> flood;
  double flood_owed = 0;
  long flood_sent = 0;
  if (o.flood_mavlink_hz > 0) {
    flood.emplace();
    std::mt19937 rng(static_cast<std::uint32_t>(o.seed));
    comms::FrameWriter stranger(77, 1);
    comms::FrameWriter autopilot(static_cast<std::uint8_t>(drones[0].autopilot_sysid), 1);
    for (int k = 0; k < 64; ++k) {
      std::vector<std::uint8_t> f;
      switch (k % 4) {
        case 0: {  // noise, with a start byte or two in it
          f.resize(24);
          for (std::uint8_t& b : f) b = static_cast<std::uint8_t>(rng());
          f[static_cast<std::size_t>(rng() % 24)] = 0xFD;
          break;
        }
        case 1: {  // the autopilot's attitude, its CRC broken
          comms::AttitudeQuaternion a;
          a.q = {0.0f, 1.0f, 0.0f, 0.0f};  // upside down, were it taken
          const std::span<const std::uint8_t> w = autopilot.Encode(a, 0);
          f.assign(w.begin(), w.end());
          f[f.size() - 1] ^= 0x5A;
          break;
        }
        case 2: {  // another system's heartbeat, well formed
          comms::Heartbeat h;
          h.type = 2, h.autopilot = 12, h.base_mode = 0x81;
          const std::span<const std::uint8_t> w = stranger.Encode(h, 0);
          f.assign(w.begin(), w.end());
          break;
        }
        default: {  // a frame cut short
          comms::AttitudeQuaternion a;
          const std::span<const std::uint8_t> w = autopilot.Encode(a, 0);
          f.assign(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2));
        }
      }
      flood->frames.push_back(std::move(f));
    }
  }

  // --flood-zeta: what a stranger without a certificate sends the drones:
  // well-formed, plausible zetas of every drone, stamped now, in RTPS DATA
  // from a writer nobody discovered, to each drone's own DDS sockets (found
  // in /proc when the scenario starts; an attacker on the network finds
  // them from the domain's port numbers). Without DDS Security Cyclone
  // drops them as from an unknown writer; with it, as messages not
  // protected; what is measured is what that costs the drones.
  struct ZetaFlood {
    int socket = -1;
    std::vector<std::vector<int>> ports;  // per drone
    double owed = 0;
    long sent = 0, send_errors = 0;
    std::uint32_t sn = 0;
    ~ZetaFlood() {
      if (socket >= 0) ::close(socket);
    }
  };
  std::optional<ZetaFlood> zeta_flood;
  if (o.flood_zeta_hz > 0) {
    zeta_flood.emplace();
    zeta_flood->socket = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (zeta_flood->socket < 0) throw ConfigError(std::string("--flood-zeta: no UDP socket: ") + std::strerror(errno));
  }

  // Lockstep's tick: the frames and the platform's pose at their readers
  // (reliable writers, acknowledged), then /clock, then the wait for every
  // program that has joined to answer it. The first tick is the start's
  // handshake: every program answers it (each has found the world and its
  // peers), then it is repeated for a second more so that the discovery
  // among the programs settles too before anything they say counts. A tick
  // not answered in 50 ms is published again (best effort: one lost must
  // not stall the run).
  struct LockstepStats {
    long ticks = 0, republished = 0, flush_timeouts = 0, timeouts = 0;
    std::vector<double> wait_ms;
  } lockstep;
  const auto lockstep_tick = [&](TimeNs tick, bool handshake) {
    for (const auto& c : cameras) lockstep.flush_timeouts += c->Flush(kNsPerSecond) ? 0 : 1;
    lockstep.flush_timeouts += platform.Flush(kNsPerSecond) ? 0 : 1;
    clock.Publish(tick);
    ++lockstep.ticks;
    const TimeNs from = MonotonicNs();
    TimeNs published = from, all_since = -1;
    for (;;) {
      answers->Take([&](int j, TimeNs answered) {
        Managed& m = procs[static_cast<std::size_t>(j)];
        m.joined = true;
        m.answered = std::max(m.answered, answered);
      });
      bool all = true;
      std::string missing;
      for (Managed& m : procs) {
        if (!m.Running() || (!handshake && !m.joined) || m.answered >= tick) continue;
        all = false;
        missing += (missing.empty() ? "" : ", ") + m.name;
      }
      const TimeNs now = MonotonicNs();
      if (all && !handshake) break;
      if (all && all_since < 0) all_since = now;
      if (all && now - all_since > kNsPerSecond) break;
      const double waited_s = SecondsFromNs(now - from);
      if (!all && waited_s > (handshake ? 60.0 : 10.0)) {
        ++lockstep.timeouts;
        failures.push_back(
            std::string(handshake ? "lockstep: no answer to the first tick of /clock" : "lockstep: tick ") +
            (handshake ? "" : std::to_string(SecondsFromNs(tick - world_zero)) + " s not answered") + " within " +
            std::to_string(static_cast<int>(waited_s)) + " s by " + missing + " (started with --lockstep? hung?)");
        return false;
      }
      if (now - published > 50'000'000) {
        clock.Publish(tick);
        published = now;
        ++lockstep.republished;
      }
      answers->Wait(5'000'000);
    }
    lockstep.wait_ms.push_back(1e3 * SecondsFromNs(MonotonicNs() - from));
    return true;
  };

  while (true) {
    const double t = simulation.time();
    const TimeNs t_ns = NsFromSeconds(t);
    const double s = t - scenario_start;  // the scenario's time
    // The setpoints that arrived, then one step of the world.
    for (int i = 0; i < n; ++i) {
      sitl::SimulatedPx4& p = *px4[static_cast<std::size_t>(i)];
      for (std::size_t got; (got = links[static_cast<std::size_t>(i)]->Read(buffer)) > 0;) {
        p.HandleBytes(std::span<const std::uint8_t>(buffer.data(), got), t_ns);
      }
      simulation.SetExternalCommand(i, p.command(), p.armed());
    }
    bool control_step = ticks % per_control == 0;
    if (control_step && s >= 0 && s < sc.duration_s) driver(s, reference);  // disturbances, wind; the scored reference
    try {
      simulation.StepExternal();
    } catch (const sim::SimulationDiverged& e) {
      metrics.Diverged(e.what(), s);
      // A robot tumbling on the ground after a crash can drive MuJoCo out
      // of its domain: that ends the world, not a failed program.
      if (aftermath && (aftermath->landed() || aftermath->tipped_over())) {
        warnings.push_back(std::string("the world ended after the robot's crash or touchdown: ") + e.what());
      } else {
        failures.push_back(std::string("the world: ") + e.what());
      }
      break;
    }
    std::vector<Pose> X_PB(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const sim::QuadrotorSample& q = simulation.quad(i);
      px4[k]->Tick(t_ns, sitl::ReadingOf(q, v_prev[k], ticks == 0 ? 0.0 : dt));
      v_prev[k] = q.truth.v_WB_W;
      X_PB[k] = q.X_PB;
    }
    truth.emplace_back(t, std::move(X_PB));
    while (truth.size() > 2 && truth.front().first < t - 2.0) truth.pop_front();
    // A flood on each drone's autopilot link (--flood-mavlink): frames per
    // tick from the scenario's start to its end, from the autopilot's own
    // socket (the drone answers the last sender: it cannot tell them apart).
    if (flood && s >= 0 && s < sc.duration_s) {
      flood_owed += o.flood_mavlink_hz * dt;
      for (; flood_owed >= 1.0; flood_owed -= 1.0) {
        const std::vector<std::uint8_t>& b = flood->frames[flood_sent % flood->frames.size()];
        for (const auto& l : links) l->Write(b);
        ++flood_sent;
      }
    }
    if (zeta_flood && s >= 0 && s < sc.duration_s) {
      ZetaFlood& z = *zeta_flood;
      if (z.ports.empty()) {
        const int base = 7400 + 250 * domain;  // Cyclone's port mapping: the domain's 250 ports
        for (int i = 0; i < n; ++i) {
          const Managed& m = procs[static_cast<std::size_t>(i)];
          z.ports.push_back(m.process ? UdpPortsOf(m.process->pid(), base, base + 250) : std::vector<int>{});
        }
      }
      z.owed += o.flood_zeta_hz * dt;
      for (; z.owed >= 1.0; z.owed -= 1.0) {
        for (int i = 0; i < n; ++i) {
          const std::vector<int>& ports = z.ports[static_cast<std::size_t>(i)];
          if (ports.empty()) continue;
          control::InformationVector fake;
          fake.drone = static_cast<int>(z.sn % static_cast<std::uint32_t>(n));
          fake.theta = 50.0 * kDeg;
          fake.v_WB_H = Eigen::Vector3d(0.2, 0, 0);
          fake.thrust_n = 12.0;
          const TimeNs now_ns = MonotonicNs();
          const std::vector<std::uint8_t> msg = RtpsData(++z.sn, now_ns + unix_minus_monotonic,
                                                         comms::ZetaWirePayload(now_ns, fake, unix_minus_monotonic));
          sockaddr_in to{};
          to.sin_family = AF_INET;
          to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
          to.sin_port = htons(static_cast<std::uint16_t>(ports[z.sn % ports.size()]));
          if (::sendto(z.socket, msg.data(), msg.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) < 0) {
            ++z.send_errors;
          } else {
            ++z.sent;
          }
        }
      }
    }
    for (const sim::Simulation::RenderedFrame& f : simulation.TakeFrames()) {
      comms::DdsImagePublisher& c = *cameras[static_cast<std::size_t>(f.drone)];
      const TimeNs stamp = f.exposure_ns + world_zero;  // on the programs' clock
      c.PublishMono8(stamp, static_cast<std::uint32_t>(f.image.cols), static_cast<std::uint32_t>(f.image.rows),
                     f.image.ptr<std::uint8_t>(0));
      c.PublishCameraInfo(stamp, static_cast<std::uint32_t>(cam.width), static_cast<std::uint32_t>(cam.height), cam.fx,
                          cam.fy, cam.cx, cam.cy, cam.distortion);
    }
    if (!o.lockstep) clock.Publish(t_ns);  // lockstep: once the frames are at the drones, below
    // The drones' estimates against the truth at their stamps.
    poses.Take([&](int j, TimeNs stamp, const Pose& X) {
      ++poses_in[static_cast<std::size_t>(j)];
      seen[static_cast<std::size_t>(j)].X_PB = X;
      seen[static_cast<std::size_t>(j)].stamp = stamp;
      const double at = SecondsFromNs(stamp - world_zero);
      if (at - scenario_start < sc.metrics_from_s || at - scenario_start >= sc.duration_s || truth.empty()) return;
      auto it = std::lower_bound(truth.begin(), truth.end(), at, [](const auto& e, double v) { return e.first < v; });
      if (it == truth.end()) it = std::prev(truth.end());
      filtered[static_cast<std::size_t>(j)].Add(estimation::AxisErrors(X, it->second[static_cast<std::size_t>(j)]));
    });
    if (control_step) {
      // What the operator sees.
      {
        Eigen::VectorXd q(model.nq()), nu(model.nv());
        simulation.world().ReadState(q, nu);
        platform.Publish(t_ns + world_zero, PoseFromPositionQuaternion(q.head<3>(), model::PlatformQuaternion(q)));
      }
      // The stand lets go once every vehicle flies its setpoints.
      bool all_offboard = true;
      for (const auto& p : px4) all_offboard = all_offboard && p->armed() && p->offboard();
      if (!released_s && all_offboard) {
        released_s = t;
        simulation.world().Release(tl.release_s);
        if (!o.quiet) {
          std::fprintf(stderr, "[%8.3f] fpr-sitl: every vehicle in OFFBOARD: the stand lets go over %.1f s\n", t,
                       tl.release_s);
        }
      }
      if (!released_s && s >= 0) {
        std::string who;
        for (int i = 0; i < n; ++i) {
          const sitl::SimulatedPx4& p = *px4[static_cast<std::size_t>(i)];
          if (!(p.armed() && p.offboard()))
            who += (who.empty() ? "" : ", ") + std::string("drone ") + std::to_string(i) +
                   (p.armed() ? " (armed, not in OFFBOARD)" : " (not armed)");
        }
        failures.push_back("no take-off by the scenario's start (" + std::to_string(scenario_start) +
                           " s after fpr-teleop started): " + who + "; see the drones' .out files");
        break;
      }
      if (aftermath) {
        Eigen::VectorXd q(model.nq()), nu(model.nv());
        simulation.world().ReadState(q, nu);
        double lowest = q(2);
        for (int i = 0; i < n; ++i) lowest = std::min(lowest, simulation.world().Quadrotor(i).X_WB.translation().z());
        aftermath->Add(s, q, nu, lowest);
      }
      // Logged from the take-off (negative times: before the scenario's
      // start) to the landing's end (after the scenario's), scored from
      // metrics_from_s to the scenario's end as fpr-sim scores.
      if (released_s) {
        sim::SimulationSample sample = simulation.ExternalSample();
        // Saturations counted from the scenario's start, as fpr-sim's
        // (whose robot starts in hover); the take-off's apart.
        if (s < 0) takeoff_saturations = sample.saturations;
        sample.saturations = s < 0 ? 0 : sample.saturations - takeoff_saturations;
        sample.t = s;
        sample.q_d = reference.q_d;
        sample.nu_d = reference.nu_d;
        statuses.TakeStatuses([&](const comms::DroneStatusMessage& st) {
          // Its one reported mode (the status names the first that holds).
          control::AgentMode& a = seen[static_cast<std::size_t>(st.drone)].mode;
          a = control::AgentMode{};
          a.landed = st.agent_mode == "landed";
          a.landing = st.agent_mode == "landing";
          a.failsafe = st.agent_mode == "failsafe";
          a.holding = st.agent_mode == "holding";
          a.operator_stale = st.agent_mode == "operator-stale";
          for (int j = 0; j < n; ++j) a.stale_peers += j != st.drone && !(st.peers_fresh >> j & 1u) ? 1 : 0;
        });
        for (int i = 0; i < n; ++i) {
          const Seen& e = seen[static_cast<std::size_t>(i)];
          sim::QuadrotorSample& qs = sample.quads[static_cast<std::size_t>(i)];
          qs.X_PB_estimate = e.X_PB;
          qs.tracking = e.stamp >= 0 && t_ns + world_zero - e.stamp < 200'000'000;
          qs.has_raw = false;
          qs.mode = e.mode;
        }
        log.Add(sample);
        if (s < sc.duration_s) metrics.Add(sample, driver.ScoredPosition(sample));
      }
      // The process events, and the processes' health.
      for (ProcessEvent& e : events) {
        if (e.done || s < e.t) continue;
        e.done = true;
        Managed& m = e.kind == ProcessEvent::Kind::kKillOperator ? teleop : procs[static_cast<std::size_t>(e.drone)];
        if (e.kind == ProcessEvent::Kind::kRestartDrone) {
          if (m.Running()) m.process->Signal(SIGKILL), m.process->Wait(5.0);
          *(std::find(m.argv.begin(), m.argv.end(), "--log") + 1) =
              o.out + "/drone" + std::to_string(e.drone) + "-restarted";
          m.output = o.out + "/drone" + std::to_string(e.drone) + "-restarted.out";
          m.Start(t);
        } else {
          m.expected_end = true;
          m.cpu_s = std::max(m.cpu_s, ProcessCpuSeconds(m.process->pid()));
          m.process->Signal(SIGKILL);
        }
        if (!o.quiet)
          std::fprintf(stderr, "[%8.3f] fpr-sitl: %s %s\n", t, m.name.c_str(),
                       e.kind == ProcessEvent::Kind::kRestartDrone ? "restarted" : "killed (SIGKILL)");
      }
      if (t - last_cpu_sample > 1.0) {
        last_cpu_sample = t;
        for (Managed& m : procs) {
          if (m.process && m.process->running()) {
            m.cpu_s = std::max(m.cpu_s, ProcessCpuSeconds(m.process->pid()));
            std::error_code ec;
            if (m.netns.empty())
              m.netns = fs::read_symlink("/proc/" + std::to_string(m.process->pid()) + "/ns/net", ec);
          }
        }
      }
      bool drones_running = false;
      for (Managed& m : procs) {
        const bool running = m.Running();
        if (&m != &teleop) drones_running = drones_running || running;
        if (!running && m.status && !m.expected_end && m.failure.empty() && !stopping &&
            !(&m == &teleop && m.status->Ok())) {
          m.failure = m.name + " ended at " + std::to_string(t) + " s of the world: " + m.status->Describe();
          failures.push_back(m.failure + "\n" + Tail(m.output, 8));
        }
      }
      if (!failures.empty() && !released_s) break;  // nothing will fly: stop now
      // The end: after the script's end, Ctrl-C to the drones (each lands
      // first if still in the air); the world runs until they have exited.
      if (g_signals.load() > 0 && !stopping) failures.push_back("fpr-sitl interrupted");
      const bool teleop_ended = !teleop.Running() && !teleop.expected_end;
      if (!stopping && (t >= tl.End() || g_signals.load() > 0 || teleop_ended)) {
        stopping = true;
        stop_at_s = t;
        for (Managed& m : procs) {
          if (m.Running()) {
            m.expected_end = true;
            m.process->Signal(SIGINT);
          }
        }
      }
      if (stopping && (!drones_running || t > stop_at_s + 20.0 || g_signals.load() > 1)) break;
    }
    ++ticks;
    if (o.lockstep) {
      // The tick's clock counted in whole periods (the world's time in
      // seconds would round to a nanosecond off the drones' step times).
      if (!lockstep_tick(world_zero + (ticks - 1) * period, ticks == 1)) break;
      continue;
    }
    // Until the next step: read the autopilots' sockets as bytes arrive
    // (the setpoints' arrival times are the autopilot's, to the
    // microsecond, not the step's).
    next += period;
    for (;;) {
      const TimeNs now = MonotonicNs();
      if (now >= next) {
        const double lag_ms = 1e3 * SecondsFromNs(now - next);
        max_lag_ms = std::max(max_lag_ms, lag_ms);
        if (lag_ms > 250.0 && !behind_since_s) {
          behind_since_s = t - scenario_start;
          behind_after_crash = aftermath && (aftermath->landed() || aftermath->tipped_over());
        }
        if (now - next > period) ++late_ticks;
        break;
      }
      const TimeNs left = next - now;
      const timespec timeout{static_cast<time_t>(left / kNsPerSecond), static_cast<long>(left % kNsPerSecond)};
      if (::ppoll(fds.data(), fds.size(), &timeout, nullptr) <= 0) continue;
      for (std::size_t i = 0; i < fds.size(); ++i) {
        if (!(fds[i].revents & POLLIN)) continue;
        for (std::size_t got; (got = links[i]->Read(buffer)) > 0;) {
          px4[i]->HandleBytes(std::span<const std::uint8_t>(buffer.data(), got), t_ns + period);
        }
      }
    }
  }
  const double wall_s = SecondsFromNs(MonotonicNs() - wall_zero);
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  const auto cpu = [](const rusage& u) {
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  };
  // Everyone stops: Ctrl-C, then the group's SIGKILL when it does not.
  for (Managed& m : procs) {
    if (m.process && m.process->running()) {
      m.cpu_s = std::max(m.cpu_s, ProcessCpuSeconds(m.process->pid()));
      m.expected_end = true;
      m.process->Signal(SIGINT);
      if (!m.process->Wait(10.0)) m.process->Signal(SIGKILL);
      m.status = m.process->Wait(5.0);
    }
  }

  // ---- metrics.json: fpr-sim's, with each drone's filter from its pose
  // topic, and what SITL adds.
  nlohmann::json m = metrics.Json(simulation);
  m["scenario"] = sc.name;
  m["controller"] = "decentralized";
  m["estimation"] = "vision";
  m["scenario_file"] = sc.source;
  m["seed"] = o.seed;
  m["duration_s"] = sc.duration_s;
  m["metrics_from_s"] = sc.metrics_from_s;
  m["wall_s"] = wall_s;
  nlohmann::json sitl;
  sitl["mode"] = o.lockstep ? "lockstep" : "realtime";
  sitl["dds_security"] = o.secure ? keys : std::string("off");
  sitl["flood_mavlink"] = {{"hz_per_link", o.flood_mavlink_hz}, {"frames_per_link", flood_sent}};
  if (zeta_flood) {
    sitl["flood_zeta"] = {{"hz_per_drone", o.flood_zeta_hz},
                          {"packets", zeta_flood->sent},
                          {"send_errors", zeta_flood->send_errors},
                          {"ports_per_drone", zeta_flood->ports}};
  } else {
    sitl["flood_zeta"] = {{"hz_per_drone", 0}, {"packets", 0}};
  }
  if (o.lockstep) {
    const sitl::Spread w = sitl::SpreadOf(lockstep.wait_ms);
    sitl["lockstep"] = {{"ticks", lockstep.ticks},
                        {"sim_s_per_wall_s", simulation.time() / std::max(wall_s, 1e-9)},
                        {"answer_wait_ms", {{"n", w.n}, {"p50", w.p50}, {"p99", w.p99}, {"max", w.max}}},
                        {"republished", lockstep.republished},
                        {"flush_timeouts", lockstep.flush_timeouts},
                        {"timeouts", lockstep.timeouts}};
  }
  sitl["px4_params"] = o.px4_params;
  sitl["faults"] = o.faults;
  std::error_code ec;
  sitl["netns"] = {{"separate", network.has_value()},
                   {"world", fs::read_symlink("/proc/self/ns/net", ec).string()},
                   {"bridge", network ? network->bridge() : std::string()}};
  sitl["operator_model"] = sc.op ? "fpr-teleop's, watching the platform's true pose" : "none";
  sitl["released_at_s"] = released_s ? nlohmann::json(*released_s - scenario_start) : nlohmann::json(nullptr);
  sitl["world"] = {{"steps", ticks},
                   {"late_steps", late_ticks},
                   {"max_lag_ms", max_lag_ms},
                   {"behind_since_s", behind_since_s ? nlohmann::json(*behind_since_s) : nlohmann::json(nullptr)},
                   {"cpu_percent", 100 * (cpu(usage) - cpu(usage0)) / std::max(wall_s, 1e-9)}};
  nlohmann::json processes = nlohmann::json::array();
  for (const Managed& p : procs) {
    processes.push_back({{"name", p.name},
                         {"exit", p.status ? p.status->Describe() : std::string("running")},
                         {"failure", p.failure},
                         {"cpu_s", p.cpu_s},
                         {"cpu_percent", 100 * p.cpu_s / std::max(wall_s - p.started_s, 1e-9)},
                         {"netns", p.netns}});
  }
  nlohmann::json links_json = nlohmann::json::array();
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const sitl::SimulatedPx4Counters& c = px4[k]->counters();
    const sitl::Spread sp = sitl::SpreadOf(intervals[k]);
    m["drones"][k]["relative_pose_filtered"] = io::PoseRmseJson(filtered[k].Value(), filtered[k].n);
    m["drones"][k]["poses_received"] = poses_in[k];
    links_json.push_back({{"drone", i},
                          {"mavlink_in", c.frames_in},
                          {"mavlink_out", c.frames_out},
                          {"setpoints", c.setpoints},
                          {"setpoints_in_offboard", c.setpoints_flown},
                          {"commands", c.commands},
                          {"attitude_out", c.attitude_out},
                          {"bad_crc", px4[k]->parser_counters().bad_crc},
                          {"writes_dropped", links[k]->counters().writes_dropped},
                          {"offboard_entered", c.offboard_entered},
                          {"offboard_lost", c.offboard_lost},
                          {"auto_disarms", c.auto_disarms},
                          {"setpoint_interval_ms", {{"n", sp.n}, {"p50", sp.p50}, {"p99", sp.p99}, {"max", sp.max}}}});
  }
  // What the drones' own logs say: their CPU, their DDS counts, the
  // latency from exposure to setpoint; the load's estimate.
  std::vector<double> latency_ms;
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const std::string dir = o.out + "/drone" + std::to_string(i);
    const nlohmann::json summary = ReadJson(dir + "/summary.json");
    if (!summary.is_null()) {
      links_json[k]["dds"] = summary["dds"];
      // What the drone's own MAVLink parser and client refused.
      links_json[k]["drone_side"] = {{"bad_crc", summary["autopilot"]["bad_crc"]},
                                     {"garbage_bytes", summary["autopilot"]["garbage_bytes"]},
                                     {"wrong_system", summary["autopilot"]["wrong_system"]},
                                     {"frames_in", summary["autopilot"]["frames_in"]}};
      processes[k]["cpu_s"] = summary["cpu_s"];
      processes[k]["cpu_percent"] = 100 * summary["cpu_fraction_of_one_core"].get<double>();
      processes[k]["step_overruns"] = summary["step_overruns"];
      processes[k]["final_state"] = summary["final_state"];
      if (summary.contains("lockstep")) processes[k]["lockstep"] = summary["lockstep"];
    }
    const std::vector<double> l = FrameToSetpointMs(dir);
    latency_ms.insert(latency_ms.end(), l.begin(), l.end());
  }
  const sitl::Spread lat = sitl::SpreadOf(latency_ms);
  sitl["exposure_to_setpoint_ms"] = {{"n", lat.n},
                                     {"p50", lat.p50},
                                     {"p99", lat.p99},
                                     {"max", lat.max},
                                     {"in_process_camera_latency_ms", 1e3 * sc.sim.cameras.latency_s}};
  sitl["processes"] = processes;
  sitl["takeoff_saturations"] = takeoff_saturations;
  if (aftermath) sitl["aftermath"] = aftermath->Json();
  nlohmann::json ev = nlohmann::json::array();
  for (const ProcessEvent& e : events) {
    ev.push_back({{"kind", e.kind == ProcessEvent::Kind::kKillDrone      ? "kill-drone"
                           : e.kind == ProcessEvent::Kind::kRestartDrone ? "restart-drone"
                                                                         : "kill-operator"},
                  {"drone", e.drone},
                  {"at_s", e.t},
                  {"done", e.done}});
  }
  sitl["events"] = ev;
  LoadEstimateFromLog(sc, o.out + "/drone0", world_zero, scenario_start, m);
  sitl["links"] = links_json;
  // A world behind real time flew the programs on stale sensors: its
  // results are not a flight's.
  if (max_lag_ms > 250.0) {
    const bool after_touchdown = behind_after_crash;
    const std::string what = "the world fell behind real time by up to " +
                             std::to_string(static_cast<int>(max_lag_ms)) + " ms (" + std::to_string(late_ticks) +
                             " steps late) from " + std::to_string(*behind_since_s) + " s of the scenario";
    // After a crash's touchdown the flight is over: what it measured stands.
    if (after_touchdown) {
      warnings.push_back(what + ", after the robot had tipped over or come down: the aftermath before it stands");
    } else {
      failures.push_back(what + ": this machine was too busy for a real-time run, its figures are not a flight's");
    }
  }
  sitl["warnings"] = warnings;
  sitl["failures"] = failures;
  m["sitl"] = sitl;
  log.Close();
  io::WriteFileAtomically(o.out + "/metrics.json", m.dump(2) + "\n");
  std::printf(
      "%s (SITL, %d fpr-drone + fpr-teleop): %.1f s in %.1f s; from %.1f s: position %.3f m, roll %.2f, "
      "pitch %.2f, legs %.2f deg RMS%s\n",
      sc.name.c_str(), n, sc.duration_s, wall_s, sc.metrics_from_s, metrics.position_rmse_m(), metrics.roll_rmse_deg(),
      metrics.pitch_rmse_deg(), metrics.leg_rmse_deg(), metrics.crashed() ? "; CRASHED" : "");
  for (const std::string& w : warnings) std::fprintf(stderr, "fpr-sitl: warning: %s\n", w.c_str());
  for (const std::string& f : failures) std::fprintf(stderr, "fpr-sitl: %s\n", f.c_str());
  return failures.empty() ? kExitOk : kExitPartial;
}

}  // namespace
}  // namespace fpr

int main(int argc, char** argv) {
  using namespace fpr;
  CLI::App app{
      "fpr-sitl: a scenario flown by the real fpr-drone and fpr-teleop over real sockets, the simulator as the "
      "world (PX4s on UDP 14540 + i, cameras on DDS). docs/simulator.md."};
  Options o;
  app.add_option("--scenario", o.scenario, "a scenario name (data/scenarios) or file; decentralized with vision")
      ->required();
  app.add_option("--out", o.out, "the run's folder: metrics.json, log.csv, each program's log and output")->required();
  app.add_option("--drone", o.drone_files, "the drones' configurations in leg order (default data/drones/sitl-droneI)");
  app.add_option("--seed", o.seed, "the world's seed (sensor noise, rendering, wind)");
  // Bounded: it reaches fpr-drone as a whole number of seconds (1e300 did as -2147483648).
  app.add_option("--duration", o.duration, "the scenario's duration instead of its own, s (at most a day)")
      ->check(apps::Number(Range{0.0, 86400.0, true, false}));
  app.add_option("--port-base", o.port_base, "drone i's autopilot on UDP port BASE + i instead of its file's")
      ->check(apps::Number(Range::Closed(1024, 65000)));
  app.add_option("--domain", o.domain, "the DDS domain instead of the files'")
      ->check(apps::Number(Range::Closed(0, 232)));
  app.add_option("--arm-at", o.arm_at_s, "the operator's arm, s after fpr-teleop starts")
      ->check(apps::Number(Range::Closed(1, 120)));
  app.add_option("--kill-drone", o.kill_drone, "SIGKILL drone I at scenario time T: I@T (repeatable)");
  app.add_option("--restart-drone", o.restart_drone, "kill and start drone I again at scenario time T: I@T");
  app.add_option("--kill-operator", o.kill_operator_s, "SIGKILL fpr-teleop at this scenario time, s")
      ->check(apps::Number(Range::Closed(0, 86400)));
  app.add_option("--faults", o.faults,
                 "a faults file (fpr-faults/1, times in scenario seconds): frame drops and camera blackouts in the "
                 "world, network latency, jitter, loss, blackouts and silent peers on the drones' real sockets");
  app.add_option("--px4", o.px4_params,
                 "a PX4 parameter of every simulated PX4, NAME=VALUE (COM_OF_LOSS_T, MPC_LAND_SPEED, "
                 "COM_DISARM_LAND, COM_DISARM_PRFLT; repeatable)");
  app.add_flag("--netns", o.netns,
               "each fpr-drone and fpr-teleop in its own network namespace, joined to the world by veth pairs on a "
               "bridge (DDS discovery over that network, not loopback); needs root");
  app.add_flag("--lockstep", o.lockstep,
               "advance the world a tick only once every program has answered it (fpr-drone and fpr-teleop follow "
               "/clock): reproducible, as fast as the machine allows, but no real-time figures");
  app.add_option("--flood-mavlink", o.flood_mavlink_hz,
                 "bogus MAVLink frames per second on each drone's autopilot link during the scenario (noise, bad "
                 "CRCs, another system's frames, frames cut short): the load test")
      ->check(apps::Number(Range::Closed(0, 100000)));
  app.add_option("--flood-zeta", o.flood_zeta_hz,
                 "well-formed zeta packets per second to each drone's DDS sockets during the scenario, as a stranger "
                 "without a certificate sends them (RTPS DATA from an undiscovered writer): the load test")
      ->check(apps::Number(Range::Closed(0, 100000)));
  app.add_flag("--secure", o.secure,
               "every participant on DDS Security, with a key set of the run's own (DIR/keys, as fpr-keys makes "
               "it); without it the run flies with security off");
  app.add_flag("--force", o.force, "replace the run already in --out");
  app.add_flag("--quiet", o.quiet, "print only the summary and failures");
  FPR_PARSE(app, argc, argv);
  std::signal(SIGINT, [](int) { g_signals.fetch_add(1); });
  std::signal(SIGTERM, [](int) { g_signals.fetch_add(1); });
  for (int sig : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, KillChildrenAndDie);
  try {
    return Run(o, argv[0]);
  } catch (const std::exception& e) {
    return apps::Fail("fpr-sitl", e);
  }
}
