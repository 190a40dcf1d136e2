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

std::string Vec(const Eigen::Vector3d& v) { return "[" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) + "]"; }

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

std::string TeleopScript(const sim::Scenario& s, const Timeline& tl) {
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
  out << "steps:\n"
      << "  - {t: " << Num(tl.arm_at_s) << ", action: arm}\n";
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
    out << "  - {t: " << Num(tl.ScenarioStart() + t) << ", " << Inputs(sim::TeleopAt(s, t)) << "}\n";
  }
  control::TeleopInput rest = sim::TeleopAt(s, -1.0);  // nominal, no motion
  out << "  - {t: " << Num(tl.LandAt()) << ", " << Inputs(rest) << ", action: land}\n"
      << "  - {t: " << Num(tl.End()) << ", action: end}\n";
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
