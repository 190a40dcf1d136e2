// fpr-sim: runs a scenario in the simulator (MuJoCo's robot, PX4-like
// autopilots, and the centralized interaction controller on ground truth or
// one decentralized agent per drone on its own camera or noisy truth) and
// writes log.csv (every control step), quadrotors.csv (per drone and control
// step) and metrics.json.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "data_path.h"
#include "fpr/control/teleop_reference.h"
#include "fpr/io/csv.h"
#include "fpr/sim/scenario.h"
#include "fpr/sim/simulation.h"
#include "fpr/vision/camera_io.h"
#include "pose_rmse.h"

namespace {

using namespace fpr;
namespace fs = std::filesystem;
constexpr double kRadToDeg = 180.0 / M_PI;

using apps::ResolveData;

struct Rms {
  double sq = 0;
  int n = 0;
  void Add(double e) {
    sq += e * e;
    ++n;
  }
  double Value() const { return n > 0 ? std::sqrt(sq / n) : 0.0; }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Run a scenario in the simulator and write log.csv and metrics.json.", "fpr-sim"};
  std::string scenario_arg, out_dir;
  unsigned seed = 1;
  double duration = 0;
  app.add_option("--scenario", scenario_arg,
                 "scenario file, or the name of one in data/scenarios: the paper's experiment1, experiment2, appendix; "
                 "comm-blackout, wide-legs, hover, teleop, contact, pickup, gusts")
      ->required();
  app.add_option("--out", out_dir, "folder for log.csv and metrics.json (created)")->required();
  app.add_option("--seed", seed, "random seed (noise and disturbances; same seed, same run)");
  app.add_option("--duration", duration, "override the scenario's duration, s")->check(CLI::PositiveNumber);
  std::string controller, estimation, camera_arg, faults_arg;
  app.add_option("--controller", controller,
                 "centralized (one controller on the true state) or decentralized (one agent per drone on its "
                 "own measurements, zeta shared over the simulated network); default: the scenario's "
                 "(controller_mode), else centralized")
      ->check(CLI::IsMember({"centralized", "decentralized"}));
  app.add_option("--estimation", estimation,
                 "what the decentralized agents measure: vision (each drone's rendered camera, marker detection "
                 "and filter) or noisy-truth (the paper's appendix noise on X_PB: 4 cm, 4 degrees); default: the "
                 "scenario's, else noisy-truth")
      ->check(CLI::IsMember({"vision", "noisy-truth"}));
  app.add_option("--camera", camera_arg,
                 "camera intrinsics (camera_info YAML, or a name in data/cameras) for vision; default: the "
                 "scenario's, else rpi-v2-640x480");
  app.add_option("--faults", faults_arg,
                 "faults file (format fpr-faults/1: frame_drop, camera_blackouts, network latency/jitter/loss/"
                 "blackouts/silent peers), added to the scenario's");
  bool quiet = false;
  app.add_flag("--quiet", quiet, "no progress line on stderr");
  CLI11_PARSE(app, argc, argv);

  try {
    sim::Scenario sc = sim::LoadScenario(ResolveData(scenario_arg, "scenarios", "scenario", argv[0]));
    if (duration > 0) sc.duration_s = duration;
    sc.sim.seed = seed;
    if (!controller.empty()) {
      sc.sim.mode =
          controller == "decentralized" ? sim::ControllerMode::kDecentralized : sim::ControllerMode::kCentralized;
    }
    controller = sc.sim.mode == sim::ControllerMode::kDecentralized ? "decentralized" : "centralized";
    if (sc.sim.mode == sim::ControllerMode::kDecentralized) {
      // The scenario's settings, with no stiffness on what no drone observes
      // (the platform's position and yaw).
      sc.sim.agent = control::DroneAgentConfig::FromController(sc.sim.controller);
    }
    if (controller == "centralized" && estimation.empty()) {
      estimation = "noisy-truth";  // the baseline flies on the truth, whatever the scenario's agents measure
    }
    if (!estimation.empty()) {
      sc.sim.estimation = estimation == "vision" ? sim::EstimationMode::kVision : sim::EstimationMode::kNoisyTruth;
    }
    const bool vision = sc.sim.estimation == sim::EstimationMode::kVision;
    estimation = vision ? "vision" : "noisy-truth";
    if (vision && sc.sim.mode != sim::ControllerMode::kDecentralized) {
      throw ConfigError(
          "--estimation vision needs --controller decentralized (the centralized controller flies on "
          "the truth)");
    }
    if (vision) {
      const std::string camera_file = !camera_arg.empty() ? ResolveData(camera_arg, "cameras", "camera", argv[0])
                                      : !sc.camera_file.empty()
                                          ? sc.camera_file
                                          : ResolveData("rpi-v2-640x480", "cameras", "camera", argv[0]);
      sc.sim.cameras.camera = vision::LoadCameraInfoYaml(camera_file);
    }
    if (!faults_arg.empty()) sim::LoadFaults(faults_arg, sc.robot.num_legs(), sc.duration_s, sc.sim);
    if (!(sc.duration_s > sc.metrics_from_s)) {
      throw ConfigError("the duration (" + std::to_string(sc.duration_s) +
                        " s) must be longer than the scenario's metrics_from_s (" + std::to_string(sc.metrics_from_s) +
                        " s)");
    }
    sim::Simulation simulation(sc.robot, sc.sim);
    const model::RobotModel& model = simulation.model();
    const int n = model.num_legs();
    const Eigen::VectorXd q_start = model.NominalConfiguration(PoseFromPositionQuaternion(
        sc.start_position, Eigen::Quaterniond(Eigen::AngleAxisd(sc.start_yaw, Eigen::Vector3d::UnitZ()))));
    control::TeleopReference teleop(model, sc.teleop_cutoff_hz);
    teleop.Reset(q_start);
    Eigen::VectorXd q0 = q_start;
    q0.head<3>() += sc.start_offset;
    simulation.Reset(q0);

    fs::create_directories(out_dir);
    std::vector<std::string> header = {"t"};
    for (const char* c : {"px", "py", "pz", "qw", "qx", "qy", "qz"}) header.push_back(c);
    for (int i = 0; i < n; ++i) header.push_back("theta" + std::to_string(i));
    for (const char* c : {"px_d", "py_d", "pz_d", "qw_d", "qx_d", "qy_d", "qz_d"}) header.push_back(c);
    for (int i = 0; i < n; ++i) header.push_back("theta" + std::to_string(i) + "_d");
    for (const char* c : {"fx_e", "fy_e", "fz_e", "mx_e", "my_e", "mz_e"}) header.push_back(c);
    for (int i = 0; i < n; ++i) header.push_back("leg" + std::to_string(i) + "_e");
    for (int i = 0; i < n; ++i) header.push_back("thrust" + std::to_string(i));
    header.push_back("saturations");
    for (const char* c : {"board_fx", "board_fy", "board_fz", "load_attached"}) header.push_back(c);
    io::CsvWriter log(out_dir + "/log.csv", header);
    // Per quadrotor and control step: the truth and its sensors' readings.
    // Decentralized runs add what each agent knew (X_PB: truth, the estimate
    // it used, the last raw measurement and its truth) and did (its attitude
    // setpoint in O_i, its mode).
    std::vector<std::string> quad_header = {
        "t",      "quad",   "px",     "py",     "pz",     "qw",       "qx",       "qy",       "qz",      "wx",
        "wy",     "wz",     "vx",     "vy",     "vz",     "gyro_x",   "gyro_y",   "gyro_z",   "att_qw",  "att_qx",
        "att_qy", "att_qz", "vel_bx", "vel_by", "vel_bz", "att_d_qw", "att_d_qx", "att_d_qy", "att_d_qz"};
    const bool decentralized = sc.sim.mode == sim::ControllerMode::kDecentralized;
    if (decentralized) {
      for (const char* prefix : {"pb_", "pb_est_", "pb_raw_", "pb_raw_true_"}) {
        for (const char* c : {"px", "py", "pz", "qw", "qx", "qy", "qz"}) quad_header.push_back(std::string(prefix) + c);
      }
      for (const char* c : {"has_raw", "tracking", "holding", "failsafe", "landed", "operator_stale", "singular",
                            "legs_limited", "stale_peers"}) {
        quad_header.push_back(c);
      }
    }
    io::CsvWriter quads_log(out_dir + "/quadrotors.csv", quad_header);
    std::vector<apps::PoseRmse> filtered_rmse(static_cast<std::size_t>(n)), raw_rmse(static_cast<std::size_t>(n));
    std::vector<apps::PoseRmse> attitude_rmse(static_cast<std::size_t>(n));  // roll, pitch, yaw in the last 3
    std::vector<long> holding(static_cast<std::size_t>(n), 0), failsafe(static_cast<std::size_t>(n), 0);
    bool crashed = false;
    double crash_t = -1, max_tilt_deg = 0;
    Eigen::Vector3d final_position = Eigen::Vector3d::Zero();

    const double dt_control = 1.0 / sc.sim.control_rate_hz;
    Rms pos, roll, pitch, yaw, leg, contact, target_xy;
    double contact_mean = 0;
    int contact_n = 0;
    std::optional<double> pickup_t;
    // The load estimate: the observer's vertical force averaged over 5 s
    // from load_settle_s after the pickup (with vision its 50 Hz output
    // fluctuates by about 0.25 N; one sample would report that noise).
    double load_sum = 0, load_sq = 0;
    int load_n = 0;
    long saturations = 0;
    Eigen::VectorXd last_estimate = Eigen::VectorXd::Zero(model.nv());
    std::optional<sim::WindForce> wind;
    if (sc.wind) wind.emplace(*sc.wind, seed);
    // With a simulated operator, the script alone (a second reference filter)
    // gives the position the operator keeps the platform at.
    std::optional<sim::SimulatedOperator> op;
    control::TeleopReference script(model, sc.teleop_cutoff_hz);
    script.Reset(q_start);
    control::ControlReference scripted;
    scripted.q_d = q_start;
    scripted.nu_d = scripted.nudot_d = scripted.tau_e_d = Eigen::VectorXd::Zero(model.nv());
    if (sc.op) op.emplace(*sc.op);
    Eigen::VectorXd q_true(model.nq()), nu_true(model.nv());
    const auto reference = [&](double t, control::ControlReference& r) {
      control::TeleopInput in = sim::TeleopAt(sc, t);
      if (op) {
        simulation.world().ReadState(q_true, nu_true);
        const double yaw_P = RollPitchYawFromRotation(model::PlatformQuaternion(q_true).toRotationMatrix()).z();
        const Eigen::Vector3d v = op->Correction(dt_control, scripted.q_d.head<3>(), q_true.head<3>(), yaw_P);
        script.Step(dt_control, in);
        script.Fill(scripted);
        in.v_H += v;
      }
      teleop.Step(dt_control, in);
      teleop.Fill(r);
      Eigen::Vector3d force = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
      for (const sim::Disturbance& d : sc.disturbances) {
        if (t >= d.from_s && t < d.to_s) {
          force += d.force_W;
          moment += d.moment_W;
        }
      }
      if (wind) force += wind->Next(dt_control);
      simulation.world().SetPlatformWrench(force, moment);
    };
    const auto record = [&](const sim::SimulationSample& s) {
      std::vector<std::string> row = {io::CsvWriter::Num(s.t)};
      for (int k = 0; k < model.nq(); ++k) row.push_back(io::CsvWriter::Num(s.q(k)));
      for (int k = 0; k < model.nq(); ++k) row.push_back(io::CsvWriter::Num(s.q_d(k)));
      for (int k = 0; k < model.nv(); ++k) row.push_back(io::CsvWriter::Num(s.tau_e_hat(k)));
      for (int i = 0; i < n; ++i) row.push_back(io::CsvWriter::Num(s.thrust_n(i)));
      row.push_back(std::to_string(s.saturations));
      for (int k = 0; k < 3; ++k) row.push_back(io::CsvWriter::Num(s.board_force_W(k)));
      row.push_back(s.load_attached ? "1" : "0");
      log.Row(row);
      for (std::size_t i = 0; i < s.quads.size(); ++i) {
        const sim::QuadrotorSample& qs = s.quads[i];
        const PositionQuaternion pq = ToPositionQuaternion(qs.truth.X_WB);
        std::vector<std::string> qrow = {io::CsvWriter::Num(s.t), std::to_string(i)};
        const auto add = [&](const auto& v) {
          for (Eigen::Index k = 0; k < v.size(); ++k) qrow.push_back(io::CsvWriter::Num(v(k)));
        };
        const auto add_q = [&](const Eigen::Quaterniond& q) { add(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())); };
        add(pq.p);
        add_q(pq.q);
        add(qs.truth.w_WB_B);
        add(qs.truth.v_WB_W);
        add(qs.gyro);
        add_q(qs.q_OB);
        add(qs.v_B);
        add_q(qs.q_OB_d);
        if (decentralized) {
          for (const Pose* X : {&qs.X_PB, &qs.X_PB_estimate, &qs.X_PB_raw, &qs.X_PB_raw_truth}) {
            const PositionQuaternion x = ToPositionQuaternion(*X);
            add(x.p);
            add_q(x.q);
          }
          for (bool b : {qs.has_raw, qs.tracking, qs.mode.holding, qs.mode.failsafe, qs.mode.landed,
                         qs.mode.operator_stale, qs.mode.singular, qs.mode.legs_limited}) {
            qrow.push_back(b ? "1" : "0");
          }
          qrow.push_back(std::to_string(qs.mode.stale_peers));
        }
        quads_log.Row(qrow);
        if (s.t < sc.metrics_from_s) continue;
        // Table 3: the attitude setpoint against the autopilot's attitude
        // estimate, both in O_i (the paper's are from the onboard estimates too).
        Eigen::Matrix<double, 6, 1> att = Eigen::Matrix<double, 6, 1>::Zero();
        const Eigen::Vector3d rpy_d = RollPitchYawFromRotation(qs.q_OB_d.toRotationMatrix());
        const Eigen::Vector3d rpy = RollPitchYawFromRotation(qs.q_OB.toRotationMatrix());
        for (int k = 0; k < 3; ++k) att(3 + k) = std::remainder(rpy_d(k) - rpy(k), 2 * M_PI);
        attitude_rmse[i].Add(att);
        if (decentralized) {
          // Table 2: the relative pose, filtered (what the agent used) and raw.
          if (qs.tracking) filtered_rmse[i].Add(apps::AxisErrors(qs.X_PB_estimate, qs.X_PB));
          if (qs.has_raw) raw_rmse[i].Add(apps::AxisErrors(qs.X_PB_raw, qs.X_PB_raw_truth));
          holding[i] += qs.mode.holding;
          failsafe[i] += qs.mode.failsafe;
        }
      }
      // Crashed: the platform below the ground or tilted over 60 degrees.
      const double tilt_deg =
          std::acos(std::clamp((model::PlatformQuaternion(s.q) * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0)) * kRadToDeg;
      max_tilt_deg = std::max(max_tilt_deg, tilt_deg);
      if (!crashed && (s.q(2) < 0 || tilt_deg > 60)) {
        crashed = true;
        crash_t = s.t;
      }
      final_position = s.q.head<3>();
      // Contact: the normal force the robot applies to the board (along the
      // platform normal z_P), against the desired one.
      if (sc.contact_to_s > 0 && s.t >= sc.contact_from_s && s.t <= sc.contact_to_s) {
        const Eigen::Vector3d z_P = model::PlatformQuaternion(s.q) * Eigen::Vector3d::UnitZ();
        const double applied = -s.board_force_W.dot(z_P);
        contact.Add(applied - sc.contact_force_n);
        if (sc.target) target_xy.Add((s.q.head<2>() - sc.target->head<2>()).norm());
        contact_mean += applied;
        ++contact_n;
      }
      // Load: the observer's vertical force 'load_settle_s' after the pickup.
      if (s.load_attached && !pickup_t) pickup_t = s.t;
      if (pickup_t && s.t >= *pickup_t + sc.load_settle_s && s.t < *pickup_t + sc.load_settle_s + 5.0) {
        load_sum += s.tau_e_hat(2);
        load_sq += s.tau_e_hat(2) * s.tau_e_hat(2);
        ++load_n;
      }
      saturations = s.saturations;
      last_estimate = s.tau_e_hat;
      if (s.t < sc.metrics_from_s) return;
      // Against the script's position: with a simulated operator the
      // reference also carries the operator's corrections.
      const Eigen::Vector3d p_ref = op ? Eigen::Vector3d(scripted.q_d.head<3>()) : Eigen::Vector3d(s.q_d.head<3>());
      pos.Add((p_ref - s.q.head<3>()).norm());
      const Eigen::Vector3d a = RollPitchYawFromRotation(model::PlatformQuaternion(s.q).toRotationMatrix());
      const Eigen::Vector3d b = RollPitchYawFromRotation(model::PlatformQuaternion(s.q_d).toRotationMatrix());
      roll.Add(std::remainder(a.x() - b.x(), 2 * M_PI) * kRadToDeg);
      pitch.Add(std::remainder(a.y() - b.y(), 2 * M_PI) * kRadToDeg);
      yaw.Add(std::remainder(a.z() - b.z(), 2 * M_PI) * kRadToDeg);
      for (int i = 0; i < n; ++i) leg.Add((s.q(7 + i) - s.q_d(7 + i)) * kRadToDeg);
    };
    const auto wall_start = std::chrono::steady_clock::now();
    const auto elapsed = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    };
    // In one-second pieces (a whole number of control periods), with a
    // progress line for runs longer than a few seconds.
    const bool progress = !quiet && sc.duration_s > 5;
    double done = 0, last_report = 0;
    std::string diverged;
    while (done < sc.duration_s - 1e-9 && diverged.empty()) {
      const double piece = std::min(1.0, sc.duration_s - done);
      try {
        simulation.Run(piece, reference, record);
      } catch (const sim::SimulationDiverged& e) {
        // The robot went out of control: the run ends here, reported as a crash.
        diverged = e.what();
        crashed = true;
        if (crash_t < 0) crash_t = simulation.time();
      }
      done += piece;
      if (progress && (elapsed() - last_report > 2 || done >= sc.duration_s - 1e-9)) {
        last_report = elapsed();
        std::fprintf(stderr, "fpr-sim: %s %.0f/%.0f s simulated, %.1fx real time%s\n", sc.name.c_str(), done,
                     sc.duration_s, done / std::max(elapsed(), 1e-9), crashed ? ", CRASHED" : "");
      }
    }
    const double wall = elapsed();

    nlohmann::json estimate = nlohmann::json::array();
    for (int k = 0; k < model.nv(); ++k) estimate.push_back(last_estimate(k));
    nlohmann::json metrics = {{"scenario", sc.name},
                              {"controller", controller},
                              {"estimation", decentralized ? estimation : "truth"},
                              {"scenario_file", sc.source},
                              {"seed", seed},
                              {"duration_s", sc.duration_s},
                              {"metrics_from_s", sc.metrics_from_s},
                              {"pos_err_rmse_m", pos.Value()},
                              {"roll_rmse_deg", roll.Value()},
                              {"pitch_rmse_deg", pitch.Value()},
                              {"yaw_rmse_deg", yaw.Value()},
                              {"leg_angle_rmse_deg", leg.Value()},
                              {"saturation_count", saturations},
                              {"wrench_estimate_final", estimate},
                              {"realtime_factor", sc.duration_s / std::max(wall, 1e-9)},
                              {"wall_s", wall}};
    metrics["crashed"] = crashed;
    if (!diverged.empty()) metrics["diverged"] = diverged;
    if (crashed) metrics["crash_time_s"] = crash_t;
    metrics["max_tilt_deg"] = max_tilt_deg;
    metrics["final_position"] = {final_position.x(), final_position.y(), final_position.z()};
    if (sc.target) {
      metrics["target"] = {sc.target->x(), sc.target->y(), sc.target->z()};
      const double final_error = (final_position - *sc.target).norm();
      metrics["final_error_m"] = final_error;
      if (sc.success_error_m > 0) metrics["success"] = !crashed && final_error <= sc.success_error_m;
      if (target_xy.n > 0) metrics["target_xy_error_rmse_m"] = target_xy.Value();
    }
    nlohmann::json drones = nlohmann::json::array();
    for (int i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      nlohmann::json d = {{"drone", i}};
      const nlohmann::json att = attitude_rmse[k].Json();
      d["attitude_tracking"] = {{"roll_rmse_deg", att["roll_rmse_deg"]},
                                {"pitch_rmse_deg", att["pitch_rmse_deg"]},
                                {"yaw_rmse_deg", att["yaw_rmse_deg"]}};
      if (decentralized) {
        const control::DroneAgent& a = simulation.agent(i);
        d["stale_peer_steps"] = a.stale_peer_steps();
        d["holding_steps"] = a.holding_steps();
        d["failsafe_steps"] = a.failsafe_steps();
        d["landed"] = a.mode().landed;
        d["operator_stale_steps"] = a.operator_stale_steps();
        d["fkm_singular_steps"] = a.singular_steps();
        d["leg_limited_steps"] = a.leg_limited_steps();
        d["relative_pose_filtered"] = filtered_rmse[k].Json();
      }
      if (vision) {
        const sim::CameraCounters& c = simulation.camera_counters(i);
        d["frames"] = c.frames;
        d["frames_dropped"] = c.dropped;
        d["frames_blacked_out"] = c.blacked;
        d["frames_delivered"] = c.delivered;
        d["detection_rate"] = c.delivered > 0 ? static_cast<double>(c.detected) / static_cast<double>(c.delivered) : 0;
        d["relative_pose_raw"] = raw_rmse[k].Json();
        const estimation::FilterCounters& fc = simulation.estimator(i).filter().counters();
        d["filter"] = {{"accepted", fc.accepted},
                       {"rejected_outliers", fc.rejected_outliers + fc.rejected_gate},
                       {"reacquisitions", fc.reacquisitions}};
      }
      drones.push_back(d);
    }
    metrics["drones"] = drones;
    if (decentralized) {
      metrics["messages"] = {{"published", simulation.bus().published()},
                             {"delivered", simulation.bus().delivered()},
                             {"lost", simulation.bus().lost()}};
    }
    if (sc.contact_to_s > 0) {
      metrics["force_rmse_n"] = contact.Value();
      metrics["force_mean_n"] = contact_n > 0 ? contact_mean / contact_n : 0.0;
      metrics["force_desired_n"] = sc.contact_force_n;
    }
    if (sc.sim.world.load) {
      const double weight = -sc.sim.world.load->mass * model::kGravity;  // on the platform, along z
      metrics["load_picked_up"] = pickup_t.has_value();
      if (pickup_t) metrics["pickup_time_s"] = *pickup_t;
      if (load_n > 0) {
        const double load_estimate = load_sum / load_n;
        metrics["force_est_n"] = load_estimate;
        metrics["force_est_std_n"] = std::sqrt(std::max(0.0, load_sq / load_n - load_estimate * load_estimate));
        metrics["force_est_window_s"] = load_n / sc.sim.control_rate_hz;
        metrics["force_true_n"] = weight;
        metrics["force_est_err_n"] = std::abs(load_estimate - weight);
      }
    }
    std::ofstream(out_dir + "/metrics.json") << metrics.dump(2) << "\n";
    if (!diverged.empty()) std::fprintf(stderr, "fpr-sim: %s\n", diverged.c_str());
    std::printf(
        "%s (%s, %s): %.1f s simulated in %.2f s (%.1fx real time); from %.1f s: position %.3f m, roll %.2f, "
        "pitch %.2f, legs %.2f deg RMS; %ld saturations%s\n",
        sc.name.c_str(), controller.c_str(), decentralized ? estimation.c_str() : "truth", sc.duration_s, wall,
        sc.duration_s / std::max(wall, 1e-9), sc.metrics_from_s, pos.Value(), roll.Value(), pitch.Value(), leg.Value(),
        saturations, crashed ? "; CRASHED" : "");
    if (vision) {
      for (int i = 0; i < n; ++i) {
        const sim::CameraCounters& c = simulation.camera_counters(i);
        std::printf("  drone %d: marker in %.1f %% of %ld frames\n", i,
                    c.delivered > 0 ? 100.0 * static_cast<double>(c.detected) / static_cast<double>(c.delivered) : 0.0,
                    c.delivered);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fpr-sim: %s\n", e.what());
    return 2;
  }
  return 0;
}
