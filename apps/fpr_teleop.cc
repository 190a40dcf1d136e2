// fpr-teleop: the operator's program. It turns the operator's input into the
// reference every drone tracks (the paper's reference filter, eq. 27,
// control::TeleopReference, with the robot file's leg limits and a tilt
// limit), publishes it on DDS at 50 Hz with the operator's actions (arm,
// land, kill, hold, allow a rejoin), and shows each drone's state.
// The input comes from one of:
//   --script FILE   a timed track (fpr-teleop-script/1), for tests and SITL;
//   --joystick DEV  a Linux joystick (/dev/input/js0);
//   the keyboard    in a terminal (the default when stdin is one).
#include <fcntl.h>
#include <linux/joystick.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/common/pose.h"
#include "fpr/comms/dds.h"
#include "fpr/comms/dds_security.h"
#include "fpr/control/drone_agent.h"
#include "fpr/control/teleop_reference.h"
#include "fpr/io/clock.h"
#include "fpr/model/robot_description.h"
#include "fpr/model/robot_model.h"
#include "lockstep_clock.h"
#include "security_files.h"
#include "signals.h"

namespace {

using namespace fpr;
using control::OperatorAction;

using io::MonotonicNs;

// The operator's intent at an instant: the input held, and actions to send.
struct Intent {
  double vx = 0, vy = 0, vz = 0, yaw_rate = 0, roll_deg = 0, pitch_deg = 0;
  std::vector<double> legs_deg;  // empty: nominal
  // The wrench the robot should apply (force in W, moment in P): a contact
  // task's, from a script (a joystick has no axis for it).
  Eigen::Matrix<double, 6, 1> wrench_d = Eigen::Matrix<double, 6, 1>::Zero();
};

// One step of a script: from t on, the input holds these values; the action
// (if any) is sent once at t.
struct ScriptStep {
  double t = 0;
  std::optional<OperatorAction> action;
  int drone = -1;
  bool end = false;
  std::optional<Intent> intent;  // the keys given, over the previous step's
};

// A script's simulated operator (SITL): from `from_t` on, the operator
// watches the platform (its pose on `topic`) and corrects the scripted
// velocity towards where the script alone leads from `start`, as
// control::SimulatedOperator does in fpr-sim (a PI in H, limited in speed).
struct Watch {
  std::string topic = comms::kWatchedPlatformTopic;
  double from_t = 0;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  double start_yaw = 0;
  control::OperatorModel model;
};

std::optional<Watch> LoadWatch(const ConfigNode& root) {
  if (!root.Has("watch")) return std::nullopt;
  const ConfigNode w = root.Child("watch");
  w.ExpectOnlyKeys({"topic", "from_t", "start", "start_yaw", "gain", "integral_gain", "max_speed", "correct_z"});
  Watch watch;
  if (w.Has("topic")) watch.topic = w.GetString("topic");
  watch.from_t = w.GetDouble("from_t", Range::NonNegative());
  watch.start = w.GetVector3("start");
  if (w.Has("start_yaw")) watch.start_yaw = w.GetDouble("start_yaw", Range::Closed(-4, 4));
  if (w.Has("gain")) watch.model.gain = w.GetDouble("gain", Range::NonNegative());
  if (w.Has("integral_gain")) watch.model.integral_gain = w.GetDouble("integral_gain", Range::NonNegative());
  if (w.Has("max_speed")) watch.model.max_speed = w.GetDouble("max_speed", Range::Closed(0, 2));
  if (w.Has("correct_z")) watch.model.correct_z = w.Child("correct_z").AsBool();
  return watch;
}

std::vector<ScriptStep> LoadScript(const std::string& path, int n) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectOnlyKeys({"format", "steps", "watch"});
  if (root.GetString("format") != "fpr-teleop-script/1") {
    root.Child("format").Fail("expected 'fpr-teleop-script/1', got '" + root.GetString("format") + "'");
  }
  const ConfigNode steps = root.Child("steps");
  std::vector<ScriptStep> out;
  Intent held;
  for (std::size_t k = 0; k < steps.Size(); ++k) {
    const ConfigNode s = steps.At(k);
    s.ExpectOnlyKeys(
        {"t", "action", "drone", "v_H", "yaw_rate", "roll_deg", "pitch_deg", "legs_deg", "force_d", "moment_d"});
    ScriptStep step;
    step.t = s.GetDouble("t", Range::NonNegative());
    if (!out.empty() && step.t < out.back().t) s.Child("t").Fail("times must not decrease");
    if (s.Has("action")) {
      const std::string a = s.Child("action").AsEnum({"arm", "land", "kill", "hold", "allow-rejoin", "end"});
      if (a == "end") step.end = true;
      if (a == "arm") step.action = OperatorAction::kArm;
      if (a == "land") step.action = OperatorAction::kLand;
      if (a == "kill") step.action = OperatorAction::kKill;
      if (a == "hold") step.action = OperatorAction::kHold;
      if (a == "allow-rejoin") step.action = OperatorAction::kAllowRejoin;
    }
    if (s.Has("drone")) step.drone = static_cast<int>(s.GetInt("drone", -1, n - 1));
    bool changed = false;
    if (s.Has("v_H")) {
      const Eigen::Vector3d v = s.GetVector3("v_H", Range::Closed(-2, 2));
      held.vx = v.x(), held.vy = v.y(), held.vz = v.z();
      changed = true;
    }
    if (s.Has("yaw_rate")) held.yaw_rate = s.GetDouble("yaw_rate", Range::Closed(-1, 1)), changed = true;
    if (s.Has("roll_deg")) held.roll_deg = s.GetDouble("roll_deg", Range::Closed(-30, 30)), changed = true;
    if (s.Has("pitch_deg")) held.pitch_deg = s.GetDouble("pitch_deg", Range::Closed(-30, 30)), changed = true;
    if (s.Has("legs_deg")) {
      held.legs_deg = s.Child("legs_deg").AsDoubleList(Range::Closed(0, 90), static_cast<std::size_t>(n));
      changed = true;
    }
    if (s.Has("force_d")) held.wrench_d.head<3>() = s.GetVector3("force_d", Range::Closed(-50, 50)), changed = true;
    if (s.Has("moment_d")) held.wrench_d.tail<3>() = s.GetVector3("moment_d", Range::Closed(-10, 10)), changed = true;
    if (changed) step.intent = held;
    out.push_back(step);
  }
  return out;
}

// The terminal in raw mode while the program runs (restored on exit).
class RawTerminal {
 public:
  RawTerminal() {
    if (::tcgetattr(STDIN_FILENO, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    active_ = ::tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  ~RawTerminal() {
    if (active_) ::tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  // The keys typed since the last call.
  std::string Keys() const {
    char buf[64];
    const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  }

 private:
  termios saved_{};
  bool active_ = false;
};

const char* kKeys =
    "keys: A arm  L land  K kill  R allow rejoin  H hold | i/k forward/back  j/l left/right  u/o up/down  "
    "q/e yaw  [ ] legs -/+ 1 deg  space stop | x quit";

// A key's effect on the intent; an action to send, if any.
std::optional<OperatorAction> ApplyKey(char key, Intent& in, int n, double nominal_deg) {
  constexpr double dv = 0.05, dw = 0.1;
  if (in.legs_deg.empty()) in.legs_deg.assign(static_cast<std::size_t>(n), nominal_deg);
  switch (key) {
    case 'A':
      return OperatorAction::kArm;
    case 'L':
      return OperatorAction::kLand;
    case 'K':
      return OperatorAction::kKill;
    case 'R':
      return OperatorAction::kAllowRejoin;
    case 'H':
    case ' ':
      in.vx = in.vy = in.vz = in.yaw_rate = 0;
      return key == 'H' ? std::optional(OperatorAction::kHold) : std::nullopt;
    case 'i':
      in.vx += dv;
      break;
    case 'k':
      in.vx -= dv;
      break;
    case 'j':
      in.vy += dv;
      break;
    case 'l':
      in.vy -= dv;
      break;
    case 'u':
      in.vz += dv;
      break;
    case 'o':
      in.vz -= dv;
      break;
    case 'q':
      in.yaw_rate += dw;
      break;
    case 'e':
      in.yaw_rate -= dw;
      break;
    case '[':
    case ']':
      for (double& l : in.legs_deg) l += key == ']' ? 1 : -1;
      break;
    default:
      break;
  }
  return std::nullopt;
}

// A Linux joystick (joydev), read without blocking: axes 0/1 the horizontal
// velocity, axis 2 the yaw rate, axis 3 the vertical velocity; button 0
// arms, 1 lands, 4 and 5 together kill.
class Joystick {
 public:
  explicit Joystick(const std::string& device) : device_(device) {
    fd_ = ::open(device.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd_ < 0) throw ConfigError("--joystick '" + device + "': cannot open it (" + std::strerror(errno) + ")");
    // A joystick is a joystick: a folder, a regular file or /dev/null would
    // read as a stick at rest and fly an operator who cannot steer. Taken:
    // a joydev device (it answers JSIOCGAXES), or a FIFO carrying js_event
    // records (a joystick forwarded from another machine, or a test's).
    struct stat st {};
    std::uint8_t axes = 0;
    const bool fifo = ::fstat(fd_, &st) == 0 && S_ISFIFO(st.st_mode);
    const bool joydev = !fifo && S_ISCHR(st.st_mode) && ::ioctl(fd_, JSIOCGAXES, &axes) == 0;
    if (!fifo && !joydev) {
      ::close(fd_);
      throw ConfigError("--joystick '" + device +
                        "': not a Linux joystick (a joydev device such as /dev/input/js0, which answers "
                        "JSIOCGAXES, or a FIFO of js_event records; this is neither)");
    }
  }
  ~Joystick() { ::close(fd_); }
  Joystick(const Joystick&) = delete;
  Joystick& operator=(const Joystick&) = delete;
  std::optional<OperatorAction> Read(Intent& in, double max_speed) {
    std::optional<OperatorAction> action;
    js_event e{};
    while (::read(fd_, &e, sizeof e) == static_cast<ssize_t>(sizeof e)) {
      const unsigned type = e.type & ~static_cast<unsigned>(JS_EVENT_INIT);
      if (type == JS_EVENT_AXIS && e.number < axes_.size()) axes_[e.number] = e.value / 32767.0;
      if (type == JS_EVENT_BUTTON && e.number < buttons_.size()) {
        buttons_[e.number] = e.value != 0;
        if (e.value != 0 && (e.type & JS_EVENT_INIT) == 0) {
          if (e.number == 0) action = OperatorAction::kArm;
          if (e.number == 1) action = OperatorAction::kLand;
          if ((e.number == 4 || e.number == 5) && buttons_[4] && buttons_[5]) action = OperatorAction::kKill;
        }
      }
    }
    in.vx = -axes_[1] * max_speed;  // stick forward is negative
    in.vy = -axes_[0] * max_speed;
    in.yaw_rate = -axes_[2] * 0.5;
    in.vz = -axes_[3] * max_speed;
    return action;
  }

 private:
  std::string device_;
  int fd_ = -1;
  std::array<double, 8> axes_{};
  std::array<bool, 16> buttons_{};
};

struct Options {
  std::string robot;
  int domain = 0;
  std::string script;
  std::string joystick;
  double rate_hz = 50;
  double duration_s = 0;
  double max_tilt_deg = 10;
  double max_speed = 0.3;
  bool quiet = false;
  bool lockstep = false;  // the time is /clock's; each tick answered (fpr-sitl --lockstep)
  std::string security;   // the key set (fpr-keys init), or "off"
};

// The autopilot link as the operator should read it: "ok", "LOST" once it
// had been ok, and "wait" for a drone whose autopilot never answered yet.
const char* LinkText(const comms::DroneStatusMessage& s, bool ever_connected) {
  return s.autopilot_connected ? "ok" : ever_connected ? "LOST" : "wait";
}

void PrintTable(const std::map<int, comms::DroneStatusMessage>& statuses, const std::set<int>& connected_once, int n,
                TimeNs now, bool tty) {
  if (tty) std::fprintf(stderr, "\x1b[H\x1b[J%s\n", kKeys);
  std::fprintf(stderr, "%-5s %-18s %-14s %-6s %-6s %-8s %-5s %-5s %-8s %s\n", "drone", "state", "agent", "marker",
               "filter", "peers", "link", "armed", "offboard", "last reason");
  for (int j = 0; j < n; ++j) {
    const auto it = statuses.find(j);
    if (it == statuses.end()) {
      std::fprintf(stderr, "%-5d (not heard)\n", j);
      continue;
    }
    const comms::DroneStatusMessage& s = it->second;
    std::string peers;
    for (int k = 0; k < n; ++k) peers += (s.peers_fresh >> k & 1u) ? '+' : '-';
    const double age = SecondsFromNs(now - s.t_ns);
    std::fprintf(stderr, "%-5d %-18s %-14s %-6s %-6s %-8s %-5s %-5s %-8s %s%s\n", j, s.state_name.c_str(),
                 s.agent_mode.c_str(), s.marker_seen ? "yes" : "NO", s.filter_converged ? "ok" : "-", peers.c_str(),
                 LinkText(s, connected_once.count(j) > 0), s.armed ? "ARMED" : "-", s.offboard ? "yes" : "-",
                 s.last_reason.c_str(), age > 1.0 ? "  (status stale)" : "");
    if (s.peers_rejected != 0) {
      std::string who;
      for (int k = 0; k < n; ++k) who += (s.peers_rejected >> k & 1u) ? " " + std::to_string(k) : "";
      std::fprintf(stderr, "      drone %d DROPS the zeta of drone%s (implausible: see its summary.json)\n", j,
                   who.c_str());
    }
  }
}

int Run(const Options& o) {
  const model::RobotDescription robot = model::LoadRobotDescription(o.robot);
  const int n = robot.num_legs();
  const model::RobotModel model(robot);
  std::vector<ScriptStep> script;
  std::optional<Watch> watch;
  if (!o.script.empty()) {
    script = LoadScript(o.script, n);
    watch = LoadWatch(ConfigNode::LoadFile(o.script));
  }
  std::optional<Joystick> joystick;
  if (!o.joystick.empty()) joystick.emplace(o.joystick);
  const bool tty = ::isatty(STDIN_FILENO) != 0 && script.empty() && !joystick;

  // DDS Security: the operator's certificate and permissions, unless off.
  std::optional<comms::DdsSecurityFiles> security;
  if (o.security != "off") {
    security = apps::SecurityFilesWithWarning(o.security, "operator", "fpr-teleop");
  }
  if (!security && !o.quiet) {
    std::fprintf(stderr, "operator: DDS SECURITY OFF: anyone on the network can command this robot\n");
  }
  comms::DdsParticipant participant(o.domain, security ? &*security : nullptr);
  // The time: the monotonic clock, or the simulator's /clock in lockstep
  // (then the stamps on DDS are its time, unconverted).
  std::optional<apps::LockstepClock> lockstep;
  if (o.lockstep) lockstep.emplace(participant, "operator", apps::Signals::count());
  const TimeNs start = lockstep ? lockstep->First(60.0) : MonotonicNs();
  const auto Now = [&] { return lockstep ? lockstep->now() : MonotonicNs(); };
  comms::DdsTransportConfig tc;
  tc.drones = n;
  tc.self = comms::DdsTransport::kOperator;
  tc.unix_minus_monotonic_ns = lockstep ? 0 : io::UnixMinusMonotonicNs();
  tc.lockstep = o.lockstep;
  comms::DdsTransport dds(participant, tc);

  control::TeleopReference teleop(model);
  const Eigen::VectorXd q0 = model.NominalConfiguration();
  teleop.Reset(q0);
  // The watch: the script alone from the start (where the operator means
  // the platform to be), and what the operator sees.
  std::unique_ptr<comms::DdsPoseSubscriber> watched;
  control::TeleopReference script_alone(model);
  control::ControlReference scripted;
  std::optional<control::SimulatedOperator> eye;
  std::optional<Pose> seen;
  TimeNs seen_at = 0;
  bool watching = false;
  if (watch) {
    watched = std::make_unique<comms::DdsPoseSubscriber>(participant, std::vector<std::string>{watch->topic},
                                                         tc.unix_minus_monotonic_ns, o.lockstep);
    script_alone.Reset(model.NominalConfiguration(PoseFromPositionQuaternion(
        watch->start, Eigen::Quaterniond(Eigen::AngleAxisd(watch->start_yaw, Eigen::Vector3d::UnitZ())))));
    scripted = control::ControlReference{};
    scripted.q_d = q0;
    scripted.nu_d = scripted.nudot_d = scripted.tau_e_d = Eigen::VectorXd::Zero(model.nv());
    eye.emplace(watch->model);
  }
  control::ControlReference world;  // sized once: Fill writes into it
  world.q_d = q0;
  world.nu_d = world.nudot_d = world.tau_e_d = Eigen::VectorXd::Zero(model.nv());
  control::ControlReference flat = world;
  double nominal_deg = robot.nominal_leg_angles.empty() ? 50 : robot.nominal_leg_angles[0] / kDeg;
  Intent intent;
  std::uint32_t seq = 0;
  std::map<int, comms::DroneStatusMessage> statuses;
  std::map<int, std::string> last_state;
  std::map<int, std::string> last_refusal;
  std::set<int> connected_once;  // drones whose autopilot link was ok at least once
  const TimeNs period = NsFromSeconds(1.0 / o.rate_hz);
  TimeNs next = start, next_table = start;
  std::size_t script_next = 0;
  bool ended = false;
  const auto send = [&](TimeNs t, OperatorAction a, int drone) {
    dds.PublishAction({t, ++seq, drone, a});
    if (!o.quiet) {
      std::fprintf(stderr, "[%8.3f] operator: %s%s\n", SecondsFromNs(t - start), control::ToString(a),
                   drone < 0 ? "" : (" (drone " + std::to_string(drone) + ")").c_str());
    }
  };
  // The terminal goes raw only now: a signal during the start-up ends the
  // program at once (apps/signals.h), which must not leave it raw.
  std::optional<RawTerminal> terminal;
  if (tty) terminal.emplace();
  apps::Signals::LoopRunning();
  bool first_tick = true;
  long flush_timeouts = 0;
  while (!ended && apps::Signals::Count() == 0) {
    if (lockstep) {
      if (!first_tick && !lockstep->Next()) break;
      first_tick = false;
      dds.HoldBackFrom(lockstep->now());
    }
    const TimeNs now = Now();
    if (o.duration_s > 0 && now - start >= NsFromSeconds(o.duration_s)) break;
    // The operator's input.
    while (script_next < script.size() && SecondsFromNs(now - start) >= script[script_next].t) {
      const ScriptStep& s = script[script_next++];
      if (s.intent) intent = *s.intent;
      if (s.action) send(now, *s.action, s.drone);
      ended = ended || s.end;
    }
    if (terminal) {
      for (char key : terminal->Keys()) {
        if (key == 'x') ended = true;
        if (const auto a = ApplyKey(key, intent, n, nominal_deg)) send(now, *a, -1);
      }
    }
    if (joystick) {
      if (const auto a = joystick->Read(intent, o.max_speed)) send(now, *a, -1);
    }
    if (now >= next) {
      next += period;
      if (now >= next) next = now + period;
      control::TeleopInput in;
      in.v_H = Eigen::Vector3d(intent.vx, intent.vy, intent.vz).cwiseMax(-o.max_speed).cwiseMin(o.max_speed);
      in.yaw_rate = intent.yaw_rate;
      in.roll = std::clamp(intent.roll_deg, -o.max_tilt_deg, o.max_tilt_deg) * kDeg;
      in.pitch = std::clamp(intent.pitch_deg, -o.max_tilt_deg, o.max_tilt_deg) * kDeg;
      if (!intent.legs_deg.empty()) {
        in.legs = Eigen::Map<const Eigen::VectorXd>(intent.legs_deg.data(), n) * kDeg;
      }
      in.wrench_d = intent.wrench_d;
      if (watched) {
        watched->Take([&](int, TimeNs t, const Pose& X) {
          seen = X;
          seen_at = t;
        });
        watching = SecondsFromNs(now - start) >= watch->from_t;
        if (watching) {
          script_alone.Step(SecondsFromNs(period), in);
          script_alone.Fill(scripted);
          // Seen lately: the correction; the platform out of sight: none.
          if (seen && SecondsFromNs(now - seen_at) < 0.5) {
            const double yaw = RollPitchYawFromRotation(seen->rotation()).z();
            in.v_H += eye->Correction(SecondsFromNs(period), scripted.q_d.head<3>(), seen->translation(), yaw);
          }
        }
      }
      teleop.Step(SecondsFromNs(period), in);
      teleop.Fill(world);
      control::FlatReferenceFromWorld(world, flat);
      dds.PublishOperator(now, {now, flat});
    }
    dds.DeliverUntil(
        now, [](int, const control::InformationVector&) {}, [](int, const control::OperatorCommand&) {});
    dds.TakeStatuses([&](const comms::DroneStatusMessage& s) {
      // A refused action (the drone's status leads with it for 5 s) is
      // printed once, like a change of state.
      const std::size_t bar = s.last_reason.find(" | now: ");
      const std::string refusal = bar == std::string::npos ? std::string() : s.last_reason.substr(0, bar);
      if (!tty && !o.quiet &&
          (last_state[s.drone] != s.state_name || (!refusal.empty() && refusal != last_refusal[s.drone]))) {
        std::fprintf(stderr, "[%8.3f] drone %d: %s (%s)\n", SecondsFromNs(now - start), s.drone, s.state_name.c_str(),
                     s.last_reason.c_str());
      }
      if (!refusal.empty()) last_refusal[s.drone] = refusal;
      if (s.autopilot_connected) connected_once.insert(s.drone);
      last_state[s.drone] = s.state_name;
      statuses[s.drone] = s;
    });
    if (tty && now >= next_table) {
      next_table = now + 500'000'000;
      PrintTable(statuses, connected_once, n, now, true);
    }
    if (lockstep) {
      // The tick's reference and actions at the drones, then the answer.
      if (!dds.Flush(1'000'000'000)) ++flush_timeouts;
      lockstep->Answer();
      continue;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (lockstep && !o.quiet) {
    std::fprintf(stderr, "operator: lockstep: %ld ticks answered, %.1f s of /clock, %ld flush timeouts\n",
                 lockstep->ticks_answered(), SecondsFromNs(lockstep->now() - start), flush_timeouts);
  }
  if (!o.quiet) PrintTable(statuses, connected_once, n, Now(), false);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "fpr-teleop: the operator's program. Publishes the reference (eq. 27's filter) and the actions (arm, land, "
      "kill) to every drone over DDS and shows their state. docs/flight.md."};
  Options o;
  app.add_option("--robot", o.robot, "the robot file the drones fly (data/robots/NAME.yaml)")->required();
  app.add_option("--domain", o.domain, "DDS domain (CYCLONEDDS_URI still applies)")->check(CLI::Range(0, 232));
  app.add_option("--script", o.script, "a timed track (fpr-teleop-script/1) instead of the keyboard");
  app.add_option("--joystick", o.joystick,
                 "a Linux joystick (a joydev device, e.g. /dev/input/js0), or a FIFO of its js_event records "
                 "(a joystick forwarded from another machine)");
  app.add_option("--rate", o.rate_hz, "reference rate, Hz")->check(apps::Number(Range::Closed(5, 200)));
  app.add_option("--duration", o.duration_s, "stop after this many seconds (0: at the script's end or x)")
      ->check(apps::Number(Range::NonNegative()));
  app.add_option("--max-tilt", o.max_tilt_deg, "largest platform roll and pitch asked, degrees")
      ->check(apps::Number(Range::Closed(0, 30)));
  app.add_option("--max-speed", o.max_speed, "largest platform speed asked, m/s")
      ->check(apps::Number(Range::Closed(0, 2)));
  app.add_flag("--quiet", o.quiet, "print nothing but errors");
  app.add_option("--security", o.security,
                 "the robot's key set (fpr-keys init --out DIR; this is its operator), or off to run without DDS "
                 "Security (anyone on the network could then command the robot)")
      ->required();
  app.add_flag("--lockstep", o.lockstep,
               "take the time from the simulator's /clock and answer each tick on /fpr/lockstep/operator once its "
               "work is done (fpr-sitl --lockstep)");
  FPR_PARSE(app, argc, argv);
  apps::Signals::Install("fpr-teleop");
  try {
    return Run(o);
  } catch (const std::exception& e) {
    return apps::Fail("fpr-teleop", e);
  }
}
