#include "fpr/sim/scenario.h"
#include "fpr/common/files.h"
#include "fpr/common/pose.h"
#include "fpr/model/robot_model.h"

#include <cmath>
#include <filesystem>

namespace fpr::sim {

namespace {
// How far past the robot file's leg limits `beyond_leg_limits: true` may go.
constexpr double kBeyondLegLimitsDeg = 15.0;

void ParseController(const ConfigNode& c, control::CentralizedControllerConfig& out) {
  c.ExpectOnlyKeys({"impedance", "observer", "use_wrench_estimate", "max_tilt_deg"});
  if (const auto imp = c.OptionalChild("impedance")) {
    imp->ExpectOnlyKeys({"position", "orientation", "legs"});
    const auto group = [&](const char* key, Eigen::Vector3d& m, Eigen::Vector3d& d, Eigen::Vector3d& k) {
      if (const auto g = imp->OptionalChild(key)) {
        g->ExpectOnlyKeys({"mass", "damping", "stiffness"});
        if (g->Has("mass")) m = g->GetVector3("mass", Range::Positive());
        if (g->Has("damping")) d = g->GetVector3("damping", Range::NonNegative());
        if (g->Has("stiffness")) k = g->GetVector3("stiffness", Range::NonNegative());
      }
    };
    control::ImpedanceGains& g = out.impedance;
    group("position", g.position_mass, g.position_damping, g.position_stiffness);
    group("orientation", g.orientation_mass, g.orientation_damping, g.orientation_stiffness);
    if (const auto l = imp->OptionalChild("legs")) {
      l->ExpectOnlyKeys({"mass", "damping", "stiffness"});
      if (l->Has("mass")) g.leg_mass = l->GetDouble("mass", Range::Positive());
      if (l->Has("damping")) g.leg_damping = l->GetDouble("damping", Range::NonNegative());
      if (l->Has("stiffness")) g.leg_stiffness = l->GetDouble("stiffness", Range::NonNegative());
    }
  }
  if (const auto o = c.OptionalChild("observer")) {
    o->ExpectOnlyKeys({"position", "orientation", "legs"});
    if (o->Has("position")) out.observer.position = o->GetDouble("position", Range::Positive());
    if (o->Has("orientation")) out.observer.orientation = o->GetDouble("orientation", Range::Positive());
    if (o->Has("legs")) out.observer.leg = o->GetDouble("legs", Range::Positive());
  }
  if (c.Has("use_wrench_estimate")) out.use_wrench_estimate = c.Child("use_wrench_estimate").AsBool();
  if (c.Has("max_tilt_deg")) out.limits.max_tilt_rad = c.GetDouble("max_tilt_deg", Range::Open(0, 90)) * kDeg;
}

// A file named in the scenario: absolute, or relative to the scenario's folder.
std::string Beside(const std::string& scenario, const std::filesystem::path& file) {
  return (file.is_absolute() ? file : std::filesystem::path(scenario).parent_path() / file).lexically_normal();
}

using control::Interval;  // from_s / to_s of a scenario's window

}  // namespace

void ParseFaults(const ConfigNode& f, int drones, double duration, SimulationConfig& sim) {
  f.ExpectOnlyKeys({"format", "frame_drop", "camera_blackouts", "network"});
  if (f.Has("frame_drop")) sim.faults.frame_drop = f.GetDouble("frame_drop", Range::Closed(0, 1));
  const auto drone_of = [&](const ConfigNode& e) {
    return e.Has("drone") ? static_cast<int>(e.GetInt("drone", -1, drones - 1)) : -1;  // a whole drone (0.5 was one)
  };
  if (const auto b = f.OptionalChild("camera_blackouts")) {
    for (std::size_t k = 0; k < b->Size(); ++k) {
      const ConfigNode e = b->At(k);
      e.ExpectOnlyKeys({"drone", "from_s", "to_s"});
      FaultConfig::Window w;
      w.drone = drone_of(e);
      std::tie(w.from_s, w.to_s) = Interval(e, duration);
      sim.faults.camera_blackouts.push_back(w);
    }
  }
  if (const auto n = f.OptionalChild("network")) sim.bus = control::ParseNetworkFaults(*n, drones, duration);
}

void LoadFaults(const std::string& path, int drones, double duration, SimulationConfig& sim) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  const std::string format = root.GetString("format");
  if (format != kFaultsFormat) {
    root.Child("format").Fail("unsupported format '" + format + "' (this build reads " + kFaultsFormat + ")");
  }
  ParseFaults(root, drones, duration, sim);
}

namespace {

// start: the platform's position and yaw, the actual start's offset.
void ParseStart(const ConfigNode& root, Scenario& s) {
  if (const auto st = root.OptionalChild("start")) {
    st->ExpectOnlyKeys({"position", "yaw_deg", "offset"});
    if (st->Has("position")) s.start_position = st->GetVector3("position");
    if (st->Has("yaw_deg")) s.start_yaw = st->GetDouble("yaw_deg", Range::Closed(-180, 180)) * kDeg;
    if (st->Has("offset")) s.start_offset = st->GetVector3("offset", Range::Closed(-1, 1));
  }
}

// teleop: the operator's input segments (eq. 27); legs within the robot
// file's limits, or beyond them by kBeyondLegLimitsDeg.
void ParseTeleop(const ConfigNode& root, Scenario& s, bool beyond) {
  const int n = s.robot.num_legs();
  if (const auto t = root.OptionalChild("teleop")) {
    for (std::size_t k = 0; k < t->Size(); ++k) {
      const ConfigNode e = t->At(k);
      e.ExpectOnlyKeys(
          {"from_s", "to_s", "v_H", "yaw_rate_deg_s", "roll_deg", "pitch_deg", "legs_deg", "force_d", "moment_d"});
      TeleopSegment seg;
      std::tie(seg.from_s, seg.to_s) = Interval(e, s.duration_s);
      if (e.Has("v_H")) seg.v_H = e.GetVector3("v_H", Range::Closed(-2, 2));
      if (e.Has("yaw_rate_deg_s")) seg.yaw_rate = e.GetDouble("yaw_rate_deg_s", Range::Closed(-90, 90)) * kDeg;
      if (e.Has("roll_deg")) seg.roll = e.GetDouble("roll_deg", Range::Closed(-20, 20)) * kDeg;
      if (e.Has("pitch_deg")) seg.pitch = e.GetDouble("pitch_deg", Range::Closed(-20, 20)) * kDeg;
      if (e.Has("legs_deg")) {
        // The robot file's limits keep the marker in view; `beyond_leg_limits:
        // true` lets a scenario command up to 15 degrees past them (wide-legs).
        const double margin = beyond ? kBeyondLegLimitsDeg : 0.0;
        const double lo = s.robot.leg_angle_min / kDeg - margin, hi = s.robot.leg_angle_max / kDeg + margin;
        const std::vector<double> legs =
            e.Child("legs_deg").AsDoubleList(Range::Closed(lo, hi), static_cast<std::size_t>(n));
        for (double v : legs) seg.legs.push_back(v * kDeg);
      }
      if (e.Has("force_d")) seg.wrench_d.head<3>() = e.GetVector3("force_d", Range::Closed(-30, 30));
      if (e.Has("moment_d")) seg.wrench_d.tail<3>() = e.GetVector3("moment_d", Range::Closed(-5, 5));
      s.teleop.push_back(seg);
    }
  }
}

// The world: disturbances, boards, tool, load and the contact window.
void ParseWorld(const ConfigNode& root, Scenario& s) {
  if (const auto d = root.OptionalChild("disturbances")) {
    for (std::size_t k = 0; k < d->Size(); ++k) {
      const ConfigNode e = d->At(k);
      e.ExpectOnlyKeys({"from_s", "to_s", "platform_force", "platform_moment"});
      Disturbance dist;
      std::tie(dist.from_s, dist.to_s) = Interval(e, s.duration_s);
      if (e.Has("platform_force")) dist.force_W = e.GetVector3("platform_force", Range::Closed(-50, 50));
      if (e.Has("platform_moment")) dist.moment_W = e.GetVector3("platform_moment", Range::Closed(-10, 10));
      s.disturbances.push_back(dist);
    }
  }
  if (const auto b = root.OptionalChild("boards")) {
    for (std::size_t k = 0; k < b->Size(); ++k) {
      const ConfigNode e = b->At(k);
      e.ExpectOnlyKeys({"center", "half_size", "rpy_deg", "friction"});
      ContactBoard board;
      board.center_W = e.GetVector3("center");
      if (e.Has("half_size")) board.half_size = e.GetVector3("half_size", Range::Positive());
      if (e.Has("rpy_deg")) board.rpy = e.GetVector3("rpy_deg", Range::Closed(-180, 180)) * kDeg;
      if (e.Has("friction")) board.friction = e.GetDouble("friction", Range::NonNegative());
      s.sim.world.boards.push_back(board);
    }
  }
  if (const auto t = root.OptionalChild("tool")) {
    t->ExpectOnlyKeys({"height"});
    s.sim.world.tool = true;
    if (t->Has("height")) s.sim.world.tool_height = t->GetDouble("height", Range::Closed(0, 0.5));
  }
  if (!s.sim.world.boards.empty() && !s.sim.world.tool) {
    root.Child("boards").Fail("needs a tool on the platform to push with (add 'tool: {}')");
  }
  if (const auto l = root.OptionalChild("load")) {
    l->ExpectOnlyKeys({"target", "mass", "pickup_radius", "offset_P", "settle_s"});
    LoadSpec load;
    load.target_W = l->GetVector3("target");
    if (l->Has("mass")) load.mass = l->GetDouble("mass", Range::Open(0, 5));
    if (l->Has("pickup_radius")) load.pickup_radius = l->GetDouble("pickup_radius", Range::Open(0, 1));
    if (l->Has("offset_P")) load.offset_P = l->GetVector3("offset_P", Range::Closed(-0.5, 0.5));
    if (l->Has("settle_s")) s.load_settle_s = l->GetDouble("settle_s", Range::Positive());
    s.sim.world.load = load;
  }
  if (const auto c = root.OptionalChild("contact_metrics")) {
    c->ExpectOnlyKeys({"force_n", "from_s", "to_s"});
    if (c->Has("force_n")) s.contact_force_n = c->GetDouble("force_n", Range::Positive());
    std::tie(s.contact_from_s, s.contact_to_s) = Interval(*c, s.duration_s);
  }
}

// sensors, wind, the simulated operator.
void ParseSensorsWindOperator(const ConfigNode& root, Scenario& s) {
  if (const auto sn = root.OptionalChild("sensors")) {
    sn->ExpectOnlyKeys(
        {"gyro_noise_rad_s", "gyro_bias_rad_s", "gyro_bias_walk", "attitude_noise_deg", "velocity_noise_m_s"});
    SensorConfig& c = s.sim.sensors;
    if (sn->Has("gyro_noise_rad_s")) c.gyro_noise_rad_s = sn->GetDouble("gyro_noise_rad_s", Range::NonNegative());
    if (sn->Has("gyro_bias_rad_s")) c.gyro_bias_rad_s = sn->GetDouble("gyro_bias_rad_s", Range::NonNegative());
    if (sn->Has("gyro_bias_walk")) c.gyro_bias_walk = sn->GetDouble("gyro_bias_walk", Range::NonNegative());
    if (sn->Has("attitude_noise_deg"))
      c.attitude_noise_rad = sn->GetDouble("attitude_noise_deg", Range::NonNegative()) * kDeg;
    if (sn->Has("velocity_noise_m_s")) c.velocity_noise_m_s = sn->GetDouble("velocity_noise_m_s", Range::NonNegative());
  }
  if (const auto w = root.OptionalChild("wind")) {
    w->ExpectOnlyKeys({"mean_force", "gust_sigma_n", "gust_time_constant_s"});
    Wind wind;
    if (w->Has("mean_force")) wind.mean_force_W = w->GetVector3("mean_force", Range::Closed(-20, 20));
    if (w->Has("gust_sigma_n")) wind.gust_sigma_n = w->GetDouble("gust_sigma_n", Range::Closed(0, 10));
    if (w->Has("gust_time_constant_s")) {
      wind.gust_time_constant_s = w->GetDouble("gust_time_constant_s", Range::Closed(0.05, 60));
    }
    s.wind = wind;
  }
  if (const auto o = root.OptionalChild("operator")) {
    o->ExpectOnlyKeys({"gain", "integral_gain", "max_speed", "correct_z"});
    OperatorModel op;
    if (o->Has("correct_z")) op.correct_z = o->Child("correct_z").AsBool();
    if (o->Has("gain")) op.gain = o->GetDouble("gain", Range::Closed(0, 5));
    if (o->Has("integral_gain")) op.integral_gain = o->GetDouble("integral_gain", Range::Closed(0, 5));
    if (o->Has("max_speed")) op.max_speed = o->GetDouble("max_speed", Range::Positive());
    s.op = op;
  }
}

// estimation: what the agents measure, the cameras.
void ParseEstimation(const ConfigNode& root, const std::string& path, Scenario& s) {
  if (const auto e = root.OptionalChild("estimation")) {
    e->ExpectOnlyKeys({"mode", "camera", "marker_size", "camera_rate_hz", "exposure_s", "latency_s", "noise_sigma"});
    if (e->Has("mode")) {
      s.sim.estimation = e->Child("mode").AsEnum({"noisy-truth", "vision"}) == "vision" ? EstimationMode::kVision
                                                                                        : EstimationMode::kNoisyTruth;
    }
    if (e->Has("camera")) {
      s.camera_file = Beside(path, e->GetString("camera"));
      if (!PathExists(s.camera_file)) e->Child("camera").Fail("no such file: " + s.camera_file);
    }
    CameraSimConfig& c = s.sim.cameras;
    // A marker printed at another size than the robot file's: the simulated
    // one and the one the estimators assume, both.
    if (e->Has("marker_size")) s.robot.marker.size = e->GetDouble("marker_size", Range::Open(0, 2));
    if (e->Has("camera_rate_hz")) c.rate_hz = e->GetDouble("camera_rate_hz", Range::Closed(1, 200));
    if (e->Has("exposure_s")) c.exposure_s = e->GetDouble("exposure_s", Range::Closed(0, 0.05));
    if (e->Has("latency_s")) c.latency_s = e->GetDouble("latency_s", Range::Closed(0, 0.25));
    if (e->Has("noise_sigma")) c.render.noise_sigma = e->GetDouble("noise_sigma", Range::Closed(0, 50));
  }
}

// simulator: rates, physics step, heading drift.
void ParseSimulator(const ConfigNode& root, Scenario& s) {
  if (const auto m = root.OptionalChild("simulator")) {
    m->ExpectOnlyKeys({"timestep_s", "yaw_drift_deg_s", "autopilot_rate_hz", "control_rate_hz"});
    if (m->Has("autopilot_rate_hz"))
      s.sim.autopilot_rate_hz = m->GetDouble("autopilot_rate_hz", Range::Closed(50, 1000));
    if (m->Has("control_rate_hz")) s.sim.control_rate_hz = m->GetDouble("control_rate_hz", Range::Closed(10, 250));
    if (m->Has("timestep_s")) s.sim.world.timestep = m->GetDouble("timestep_s", Range::Closed(1e-4, 4e-3));
    if (m->Has("yaw_drift_deg_s")) s.sim.yaw_drift_rad_s = m->GetDouble("yaw_drift_deg_s", Range::Closed(-5, 5)) * kDeg;
  }
}

// A robot that starts inside a board is thrown out of it by the contact
// solver in the first step, and the flight that follows means nothing:
// refused when read. The platform's centre, each leg's middle and each
// quadrotor (with 0.15 m for its rotors) are held against each board's box.
void RefuseStartInsideABoard(const ConfigNode& root, const Scenario& s) {
  if (s.sim.world.boards.empty()) return;
  const model::RobotModel model(s.robot);
  Pose X_WP = Pose::Identity();
  X_WP.translation() = s.start_position + s.start_offset;
  X_WP.linear() = Eigen::AngleAxisd(s.start_yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::VectorXd q = model.NominalConfiguration(X_WP);
  model::ModelWorkspace ws(model);
  model.ComputeIgm(q, ws);
  std::vector<std::pair<Eigen::Vector3d, double>> points = {{X_WP.translation(), 0.02}};
  for (int i = 0; i < model.num_legs(); ++i) {
    const Eigen::Vector3d p_WB = ws.p_WB.segment<3>(3 * i);
    const Eigen::Vector3d p_WA = X_WP * s.robot.joints[static_cast<std::size_t>(i)].p_PA;
    points.push_back({p_WB, 0.15});
    points.push_back({0.5 * (p_WA + p_WB), 0.02});
  }
  for (std::size_t k = 0; k < s.sim.world.boards.size(); ++k) {
    const ContactBoard& b = s.sim.world.boards[k];
    const Eigen::Matrix3d R_WT = RotationFromRollPitchYaw(b.rpy);
    for (const auto& [p, margin] : points) {
      const Eigen::Vector3d local = R_WT.transpose() * (p - b.center_W);
      if ((local.cwiseAbs().array() <= (b.half_size.array() + margin)).all()) {
        root.Child("boards").Fail("board " + std::to_string(k) +
                                  " holds part of the robot at its start (the platform at start.position, legs at "
                                  "their nominal angles): move the board or the start");
      }
    }
  }
}

}  // namespace

Scenario LoadScenario(const std::string& path, const std::vector<std::pair<std::string, std::string>>& overrides) {
  const ConfigNode root = ConfigNode::LoadFile(path, overrides);
  root.ExpectOnlyKeys({"format",           "name",           "description", "robot",
                       "duration_s",       "metrics_from_s", "start",       "teleop",
                       "teleop_cutoff_hz", "disturbances",   "controller",  "simulator",
                       "boards",           "tool",           "load",        "contact_metrics",
                       "sensors",          "wind",           "operator",    "controller_mode",
                       "estimation",       "faults",         "success",     "beyond_leg_limits",
                       "realism",          "target"});
  const std::string format = root.GetString("format");
  if (format != kScenarioFormat) {
    root.Child("format").Fail("unsupported format '" + format + "' (this build reads " + kScenarioFormat + ")");
  }
  Scenario s;
  s.source = path;
  s.name = root.GetString("name");
  if (root.Has("description")) s.description = root.GetString("description");
  s.robot_file = Beside(path, root.GetString("robot"));
  if (!PathExists(s.robot_file)) root.Child("robot").Fail("no such file: " + s.robot_file);
  s.robot = model::LoadRobotDescription(s.robot_file);
  const int n = s.robot.num_legs();
  s.duration_s = root.GetDouble("duration_s", Range::Positive());
  if (root.Has("metrics_from_s")) s.metrics_from_s = root.GetDouble("metrics_from_s", Range::NonNegative());
  ParseStart(root, s);
  const bool beyond = root.Has("beyond_leg_limits") && root.Child("beyond_leg_limits").AsBool();
  if (root.Has("teleop_cutoff_hz")) s.teleop_cutoff_hz = root.GetDouble("teleop_cutoff_hz", Range::Open(0, 10));
  ParseTeleop(root, s, beyond);
  if (beyond) {
    // The operator filter and the agents hold the robot's leg limits at run
    // time; a scenario that goes past them on purpose widens them by its
    // margin, as a robot file that claimed them would.
    s.robot.leg_angle_min -= kBeyondLegLimitsDeg * kDeg;
    s.robot.leg_angle_max += kBeyondLegLimitsDeg * kDeg;
  }
  ParseWorld(root, s);
  ParseSensorsWindOperator(root, s);
  if (root.Has("controller_mode")) {
    s.sim.mode = root.Child("controller_mode").AsEnum({"centralized", "decentralized"}) == "centralized"
                     ? ControllerMode::kCentralized
                     : ControllerMode::kDecentralized;
  }
  ParseEstimation(root, path, s);
  if (const auto f = root.OptionalChild("faults")) ParseFaults(*f, n, s.duration_s, s.sim);
  if (root.Has("target")) s.target = root.GetVector3("target");
  if (const auto sc = root.OptionalChild("success")) {
    sc->ExpectOnlyKeys({"final_error_m"});
    if (!s.target) root.Fail("'success' needs the scenario's 'target'");
    s.success_error_m = sc->GetDouble("final_error_m", Range::Positive());
  }
  s.sim.controller = ControllerConfigFor(s.robot);
  if (const auto c = root.OptionalChild("controller")) ParseController(*c, s.sim.controller);
  ParseSimulator(root, s);
  if (const auto r = root.OptionalChild("realism")) s.sim.realism = ParseRealism(*r, path);
  RefuseStartInsideABoard(root, s);
  return s;
}

WindForce::WindForce(const Wind& wind, std::uint64_t seed) : wind_(wind), rng_(seed * 2654435761u + 17) {}

Eigen::Vector3d WindForce::Next(double dt) {
  // x' = a x + sigma sqrt(1 - a^2) n with a = exp(-dt / T): stationary with
  // standard deviation sigma whatever dt.
  const double a = std::exp(-dt / wind_.gust_time_constant_s);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 3; ++k) gust_(k) = GaussMarkovStep(gust_(k), wind_.gust_sigma_n, a, n(rng_));
  return wind_.mean_force_W + gust_;
}

control::TeleopInput TeleopAt(const Scenario& s, double t) {
  control::TeleopInput in;
  in.legs = Eigen::Map<const Eigen::VectorXd>(s.robot.nominal_leg_angles.data(),
                                              static_cast<Eigen::Index>(s.robot.nominal_leg_angles.size()));
  for (const TeleopSegment& seg : s.teleop) {
    if (t < seg.from_s || t >= seg.to_s) continue;
    in.v_H = seg.v_H;
    in.yaw_rate = seg.yaw_rate;
    in.roll = seg.roll;
    in.pitch = seg.pitch;
    in.wrench_d = seg.wrench_d;
    if (!seg.legs.empty()) {
      in.legs = Eigen::Map<const Eigen::VectorXd>(seg.legs.data(), static_cast<Eigen::Index>(seg.legs.size()));
    }
  }
  return in;
}

}  // namespace fpr::sim
