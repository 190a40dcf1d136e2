#include "fpr/sitl/sitl_run.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "fpr/common/config.h"
#include "fpr/comms/link.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/csv.h"
#include "fpr/model/robot_model.h"

namespace fpr::sitl {

namespace {

std::string Num(double v) { return io::CsvWriter::Num(std::abs(v) < 1e-12 ? 0.0 : v); }

// Appended piecewise: GCC 12 at -O3 reports a false -Wrestrict on a chain
// of `"literal" + std::string` (GCC bug 105651).
std::string Vec(const Eigen::Vector3d& v) {
  std::string s = "[";
  s += Num(v.x());
  s += ", ";
  s += Num(v.y());
  s += ", ";
  s += Num(v.z());
  s += ']';
  return s;
}

// One script step's inputs: everything TeleopAt gives, so that each step
// says the whole input (the script holds a key until a step changes it).
std::string Inputs(const control::TeleopInput& in) {
  std::string s = "v_H: " + Vec(in.v_H) + ", yaw_rate: " + Num(in.yaw_rate) + ", roll_deg: " + Num(in.roll / kDeg) +
                  ", pitch_deg: " + Num(in.pitch / kDeg) + ", legs_deg: [";
  for (Eigen::Index k = 0; k < in.legs.size(); ++k) s += (k > 0 ? ", " : "") + Num(in.legs(k) / kDeg);
  return s + "], force_d: " + Vec(in.wrench_d.head<3>()) + ", moment_d: " + Vec(in.wrench_d.tail<3>());
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::equivalent(a, b, ec)) return true;
  return ReadAll(a) == ReadAll(b);
}

}  // namespace

std::string TeleopScript(const sim::Scenario& s, const Timeline& tl, const std::vector<ScriptAction>& actions) {
  std::ostringstream out;
  out << "# " << s.name << " for fpr-sitl: its operator track (" << s.source
      << ") on fpr-teleop's clock, the scenario's time zero at " << Num(tl.ScenarioStart()) << " s.\n"
      << "format: fpr-teleop-script/1\n";
  if (s.op) {
    // The scenario's operator watches the platform (fpr-sitl publishes it)
    // from the scenario's start, towards where its track leads from its start.
    out << "watch: {from_t: " << Num(tl.ScenarioStart()) << ", start: " << Vec(s.start_position)
        << ", start_yaw: " << Num(s.start_yaw) << ", gain: " << Num(s.op->gain)
        << ", integral_gain: " << Num(s.op->integral_gain) << ", max_speed: " << Num(s.op->max_speed)
        << ", correct_z: " << (s.op->correct_z ? "true" : "false") << "}\n";
  }
  // Steps in time order; at one time the track's input before an action.
  std::vector<std::pair<double, std::string>> steps = {{tl.arm_at_s, "action: arm"}};
  // The inputs at every boundary of the track.
  std::vector<double> times = {0.0};
  for (const sim::TeleopSegment& seg : s.teleop) {
    times.push_back(seg.from_s);
    times.push_back(seg.to_s);
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  for (double t : times) {
    if (t < 0 || t >= s.duration_s) continue;
    steps.emplace_back(tl.ScenarioStart() + t, Inputs(sim::TeleopAt(s, t)));
  }
  for (const ScriptAction& a : actions) {
    steps.emplace_back(tl.ScenarioStart() + a.t,
                       "action: " + a.action + (a.drone >= 0 ? ", drone: " + std::to_string(a.drone) : ""));
  }
  const control::TeleopInput rest = sim::TeleopAt(s, -1.0);  // nominal, no motion
  steps.emplace_back(tl.LandAt(), Inputs(rest) + ", action: land");
  steps.emplace_back(tl.End(), "action: end");
  std::stable_sort(steps.begin(), steps.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  out << "steps:\n";
  for (const auto& [t, what] : steps) out << "  - {t: " << Num(t) << ", " << what << "}\n";
  return out.str();
}

void CheckDroneConfigs(const std::vector<io::DroneConfig>& drones, const sim::Scenario& s,
                       const vision::CameraModel& rendered) {
  const int n = s.robot.num_legs();
  if (static_cast<int>(drones.size()) != n) {
    throw ConfigError("the robot '" + s.robot_file + "' has " + std::to_string(n) + " legs but " +
                      std::to_string(drones.size()) + " drone configurations were given");
  }
  std::map<int, std::string> index_owner;
  std::map<int, std::string> port_owner;
  for (int i = 0; i < n; ++i) {
    const io::DroneConfig& c = drones[static_cast<std::size_t>(i)];
    const auto fail = [&](const std::string& key, const std::string& what) {
      throw ConfigError(c.source + ": drone " + std::to_string(c.drone) + ", key '" + key + "': " + what);
    };
    if (const auto it = index_owner.find(c.drone); it != index_owner.end()) {
      fail("drone", "index " + std::to_string(c.drone) + " is already " + it->second + "'s");
    }
    index_owner[c.drone] = c.source;
    if (c.drone != i) fail("drone", "expected " + std::to_string(i) + " (the drone files are given in leg order)");
    if (!SameFile(c.robot, s.robot_file)) {
      fail("robot", "'" + c.robot + "' differs from the scenario's robot file '" + s.robot_file +
                        "': every drone must fly the robot that is simulated");
    }
    const vision::CameraModel cam = io::LoadCamera(c.camera_calibration);
    const auto close = [](double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b)); };
    if (cam.width != rendered.width || cam.height != rendered.height) {
      fail("camera.calibration", "'" + c.camera_calibration + "' is " + std::to_string(cam.width) + "x" +
                                     std::to_string(cam.height) + " but the simulated camera renders " +
                                     std::to_string(rendered.width) + "x" + std::to_string(rendered.height));
    }
    bool same = close(cam.fx, rendered.fx) && close(cam.fy, rendered.fy) && close(cam.cx, rendered.cx) &&
                close(cam.cy, rendered.cy);
    for (std::size_t k = 0; k < cam.distortion.size(); ++k)
      same = same && close(cam.distortion[k], rendered.distortion[k]);
    if (!same) {
      fail("camera.calibration", "'" + c.camera_calibration +
                                     "' has other intrinsics than the simulated camera's (fx " + Num(cam.fx) +
                                     " against " + Num(rendered.fx) +
                                     "); a calibration error is a scenario's "
                                     "imperfection, not a stale file");
    }
    const std::string topic = "/fpr/drone" + std::to_string(i) + "/camera";
    if (c.camera_kind != io::DroneConfig::CameraKind::kDds || c.camera_location != topic) {
      fail("camera.source",
           "expected \"dds:" + topic + "\" (the simulator publishes drone " + std::to_string(i) + "'s frames there)");
    }
    const comms::LinkUrl url = comms::ParseLinkUrl(c.autopilot_url);
    if (url.kind != comms::LinkUrl::Kind::kUdpServer) {
      fail("autopilot.url", "'" + c.autopilot_url + "': the simulated PX4 sends to a UDP port (udp://:PORT)");
    }
    if (const auto it = port_owner.find(url.port); it != port_owner.end()) {
      fail("autopilot.url", "port " + std::to_string(url.port) + " is already " + it->second + "'s");
    }
    port_owner[url.port] = c.source;
    if (c.domain != drones[0].domain) {
      fail("network.domain", std::to_string(c.domain) + " differs from drone 0's " + std::to_string(drones[0].domain) +
                                 ": the drones would not hear each other");
    }
  }
}

VehicleReading ReadingOf(const sim::QuadrotorSample& q, const Eigen::Vector3d& v_prev_W, double dt) {
  VehicleReading r;
  r.q_OB = q.q_OB;
  r.w_B = q.w_WB_B;
  r.v_WB_B = q.v_WB_B;
  r.v_up = q.truth.v_WB_W.z();
  const Eigen::Vector3d a_W = dt > 0 ? Eigen::Vector3d((q.truth.v_WB_W - v_prev_W) / dt) : Eigen::Vector3d::Zero();
  r.f_B = q.truth.X_WB.linear().transpose() * (a_W + Eigen::Vector3d(0, 0, model::kGravity));
  return r;
}

void Aftermath::Add(double s, const Eigen::VectorXd& q, const Eigen::VectorXd& nu, double lowest_z) {
  if (s < from_s_) return;
  ++samples_;
  last_s_ = s;
  const Eigen::Quaterniond q_WP = model::PlatformQuaternion(q);
  const double tilt = std::acos(std::clamp((q_WP * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0)) / kDeg;
  max_tilt_deg_ = std::max(max_tilt_deg_, tilt);
  min_height_ = std::min(min_height_, q(2));
  final_ = q.head<3>();
  // On the ground: a quadrotor's centre (its frame 4 cm thick) or the
  // platform's within 5 cm of it; the speed is the platform's last one
  // above that.
  constexpr double kOnGround = 0.05;
  const bool down = lowest_z < kOnGround;
  if (!down) descent_speed_ = std::max(0.0, -nu(2));
  if (touchdown_s_ < 0 && down) {
    touchdown_s_ = s;
    touchdown_speed_ = descent_speed_;
  }
}

nlohmann::json Aftermath::Json(double hard_landing_m_s) const {
  nlohmann::json j = {{"from_s", from_s_},
                      {"until_s", last_s_},
                      {"max_tilt_deg", max_tilt_deg_},
                      {"min_height_m", samples_ > 0 ? min_height_ : 0.0},
                      {"final_position", {final_.x(), final_.y(), final_.z()}},
                      {"landed", touchdown_s_ >= 0}};
  if (touchdown_s_ >= 0) {
    j["touchdown_s"] = touchdown_s_;
    j["touchdown_speed_m_s"] = touchdown_speed_;
  }
  j["crashed"] = max_tilt_deg_ > 60.0 || (touchdown_s_ >= 0 && touchdown_speed_ > hard_landing_m_s);
  return j;
}

Spread SpreadOf(std::vector<double> v) {
  Spread s;
  s.n = static_cast<long>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto rank = [&](double p) {
    const std::size_t k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k > 0 ? k - 1 : 0)];
  };
  s.p50 = rank(0.5);
  s.p99 = rank(0.99);
  s.max = v.back();
  return s;
}

}  // namespace fpr::sitl
