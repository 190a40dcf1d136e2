// fpr-sim: runs a scenario in the simulator (MuJoCo's robot, PX4-like
// autopilots, the centralized interaction controller on ground truth) and
// writes log.csv (every control step) and metrics.json.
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

#include "fpr/control/teleop_reference.h"
#include "fpr/io/csv.h"
#include "fpr/sim/scenario.h"
#include "fpr/sim/simulation.h"

namespace {

using namespace fpr;
namespace fs = std::filesystem;
constexpr double kRadToDeg = 180.0 / M_PI;

// A scenario given by name: data/scenarios/NAME.yaml, installed or in the source tree.
std::string ResolveScenario(const std::string& arg, const char* argv0) {
  if (fs::exists(arg)) return arg;
  if (arg.find('/') == std::string::npos && arg.find(".yaml") == std::string::npos) {
    const fs::path exe_dir = fs::absolute(argv0).parent_path();
    for (const fs::path& dir : {exe_dir / "../share/fpr/scenarios", fs::path(FPR_SOURCE_DIR) / "data/scenarios"}) {
      if (fs::exists(dir / (arg + ".yaml"))) return (dir / (arg + ".yaml")).lexically_normal().string();
    }
    throw ConfigError("no scenario named '" + arg + "' (looked for " + arg + ".yaml in data/scenarios)");
  }
  throw ConfigError(arg + ": no such scenario file");
}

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
                 "scenario file, or the name of one in data/scenarios (hover, teleop, contact, pickup, gusts)")
      ->required();
  app.add_option("--out", out_dir, "folder for log.csv and metrics.json (created)")->required();
  app.add_option("--seed", seed, "random seed (noise and disturbances; same seed, same run)");
  app.add_option("--duration", duration, "override the scenario's duration, s")->check(CLI::PositiveNumber);
  std::string controller = "centralized";
  app.add_option("--controller", controller,
                 "centralized (one controller on the true state) or decentralized (one agent per drone on its "
                 "own measurements, zeta shared over the simulated network)")
      ->check(CLI::IsMember({"centralized", "decentralized"}));
  std::string estimation = "noisy-truth";
  app.add_option("--estimation", estimation,
                 "what the decentralized agents measure: noisy-truth (the paper's appendix noise on X_PB: 4 cm, "
                 "4 degrees)")
      ->check(CLI::IsMember({"noisy-truth"}));
  CLI11_PARSE(app, argc, argv);

  try {
    sim::Scenario sc = sim::LoadScenario(ResolveScenario(scenario_arg, argv[0]));
    if (duration > 0) sc.duration_s = duration;
    sc.sim.seed = seed;
    if (controller == "decentralized") {
      sc.sim.mode = sim::ControllerMode::kDecentralized;
      // The scenario's settings, with no stiffness on what no drone observes
      // (the platform's position and yaw).
      sc.sim.agent = control::DroneAgentConfig::FromController(sc.sim.controller);
    }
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
    io::CsvWriter quads_log(out_dir + "/quadrotors.csv",
                            {"t",      "quad",   "px",     "py",     "pz",     "qw",     "qx",     "qy",     "qz",
                             "wx",     "wy",     "wz",     "vx",     "vy",     "vz",     "gyro_x", "gyro_y", "gyro_z",
                             "att_qw", "att_qx", "att_qy", "att_qz", "vel_bx", "vel_by", "vel_bz"});

    const double dt_control = 1.0 / sc.sim.control_rate_hz;
    Rms pos, roll, pitch, yaw, leg, contact;
    double contact_mean = 0;
    int contact_n = 0;
    std::optional<double> pickup_t, load_estimate;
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
        quads_log.Row(qrow);
      }
      // Contact: the normal force the robot applies to the board (along the
      // platform normal z_P), against the desired one.
      if (sc.contact_to_s > 0 && s.t >= sc.contact_from_s && s.t <= sc.contact_to_s) {
        const Eigen::Vector3d z_P = model::PlatformQuaternion(s.q) * Eigen::Vector3d::UnitZ();
        const double applied = -s.board_force_W.dot(z_P);
        contact.Add(applied - sc.contact_force_n);
        contact_mean += applied;
        ++contact_n;
      }
      // Load: the observer's vertical force 'load_settle_s' after the pickup.
      if (s.load_attached && !pickup_t) pickup_t = s.t;
      if (pickup_t && !load_estimate && s.t >= *pickup_t + sc.load_settle_s) load_estimate = s.tau_e_hat(2);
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
    simulation.Run(sc.duration_s, reference, record);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

    nlohmann::json estimate = nlohmann::json::array();
    for (int k = 0; k < model.nv(); ++k) estimate.push_back(last_estimate(k));
    nlohmann::json metrics = {{"scenario", sc.name},
                              {"controller", controller},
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
    if (sc.contact_to_s > 0) {
      metrics["force_rmse_n"] = contact.Value();
      metrics["force_mean_n"] = contact_n > 0 ? contact_mean / contact_n : 0.0;
      metrics["force_desired_n"] = sc.contact_force_n;
    }
    if (sc.sim.world.load) {
      const double weight = -sc.sim.world.load->mass * model::kGravity;  // on the platform, along z
      metrics["load_picked_up"] = pickup_t.has_value();
      if (pickup_t) metrics["pickup_time_s"] = *pickup_t;
      if (load_estimate) {
        metrics["force_est_n"] = *load_estimate;
        metrics["force_true_n"] = weight;
        metrics["force_est_err_n"] = std::abs(*load_estimate - weight);
      }
    }
    std::ofstream(out_dir + "/metrics.json") << metrics.dump(2) << "\n";
    std::printf(
        "%s: %.1f s simulated in %.2f s (%.0fx real time); from %.1f s: position %.3f m, roll %.2f, pitch "
        "%.2f, legs %.2f deg RMS; %ld saturations\n",
        sc.name.c_str(), sc.duration_s, wall, sc.duration_s / std::max(wall, 1e-9), sc.metrics_from_s, pos.Value(),
        roll.Value(), pitch.Value(), leg.Value(), saturations);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fpr-sim: %s\n", e.what());
    return 2;
  }
  return 0;
}
