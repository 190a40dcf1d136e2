// fpr-sim: runs a scenario in the simulator (MuJoCo's robot, PX4-like
// autopilots, and the centralized interaction controller on ground truth or
// one decentralized agent per drone on its own camera or noisy truth) and
// writes log.csv (every control step), quadrotors.csv (per drone and control
// step) and metrics.json.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "data_path.h"
#include "exit_code.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/csv.h"
#include "fpr/io/output.h"
#include "fpr/sim/scenario.h"
#include "fpr/sim/scenario_run.h"
#include "fpr/sim/simulation.h"

namespace {

using namespace fpr;
using apps::ResolveData;

struct SimArgs {
  std::string scenario, out_dir, controller, estimation, camera, faults, realism, realism_only, pipeline = "ours";
  std::vector<std::string> realism_off, set;
  unsigned seed = 1;
  double duration = 0;
  bool quiet = false;
  bool velocity_from_geometry = false;
  bool force = false;
  bool allow_long = false;
};

void AddOptions(CLI::App& app, SimArgs& a) {
  app.add_option("--scenario", a.scenario,
                 "scenario file, or the name of one in data/scenarios: the paper's experiment1, experiment2, appendix; "
                 "comm-blackout, wide-legs, hover, teleop, contact, pickup, gusts, sitl-check (fpr-sitl's check)")
      ->required();
  app.add_option("--out", a.out_dir, "folder for log.csv and metrics.json (created)")->required();
  app.add_option("--seed", a.seed, "random seed (noise and disturbances; same seed, same run)");
  app.add_option("--duration", a.duration, "override the scenario's duration, s")
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  app.add_option("--controller", a.controller,
                 "centralized (one controller on the true state) or decentralized (one agent per drone on its "
                 "own measurements, zeta shared over the simulated network); default: the scenario's "
                 "(controller_mode), else centralized")
      ->check(CLI::IsMember({"centralized", "decentralized"}));
  app.add_option("--estimation", a.estimation,
                 "what the decentralized agents measure: vision (each drone's rendered camera, marker detection "
                 "and filter) or noisy-truth (the paper's appendix noise on X_PB: 4 cm, 4 degrees); default: the "
                 "scenario's, else noisy-truth")
      ->check(CLI::IsMember({"vision", "noisy-truth"}));
  app.add_option("--camera", a.camera,
                 "camera intrinsics (camera_info YAML, or a name in data/cameras) for vision; default: the "
                 "scenario's, else rpi-v2-640x480");
  app.add_option("--faults", a.faults,
                 "faults file (format fpr-faults/1: frame_drop, camera_blackouts, network latency/jitter/loss/"
                 "blackouts/silent peers), added to the scenario's");
  app.add_option("--realism", a.realism,
                 "a real robot's imperfections (format fpr-realism/1, or a name in data/realism: paper-prototype), "
                 "in place of the scenario's `realism:`; off: none (docs/realism.md)");
  app.add_option("--realism-off", a.realism_off,
                 "turn one imperfection off (repeatable): calibration, rolling_shutter, lighting, defocus, "
                 "frame_timing, vibration, gyro, velocity, plant, battery, weak_rotor, marker");
  app.add_option("--realism-only", a.realism_only, "keep only this imperfection of the realism set");
  app.add_option("--set", a.set,
                 "KEY=VALUE: set a scenario key over the file's (dotted, the value YAML): "
                 "estimation.camera_rate_hz=10, faults.network.loss=0.2, load.mass=0.6, wind.mean_force=[1,0,0] "
                 "(repeatable)");
  app.add_option("--pipeline", a.pipeline,
                 "the drones' vision pipeline: ours (corners refined on the edges, the error-state filter with the "
                 "leg's velocity, gyro bias and a chi^2 gate) or paper (the backend's corners, the paper's 7-state "
                 "EKF of eq. 16-21 and its 10 cm / 10 degree gate only)")
      ->check(CLI::IsMember({"ours", "paper"}));
  app.add_flag("--velocity-from-geometry", a.velocity_from_geometry,
               "experimental (issue 30): the agents take the leg rates from each drone's motion relative to the "
               "platform and the platform's twist in least squares, not eq. 6 (needs --pipeline ours, vision)");
  app.add_flag("--quiet", a.quiet, "no progress line on stderr");
  app.add_flag("--force", a.force, "replace the run already in --out");
  app.add_flag("--allow-long", a.allow_long, "a run longer than an hour of simulated time (its logs run to gigabytes)");
}

// The scenario with the options applied over it; `a.controller` and
// `a.estimation` end up naming what runs. Throws ConfigError.
sim::Scenario ConfigureScenario(SimArgs& a, const char* argv0) {
  std::vector<std::pair<std::string, std::string>> overrides;
  for (const std::string& kv : a.set) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError("--set " + kv + ": expected KEY=VALUE");
    overrides.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
  }
  sim::Scenario sc = sim::LoadScenario(ResolveData(a.scenario, "scenarios", "scenario", argv0), overrides);
  if (a.duration > 0) sc.duration_s = a.duration;
  sc.sim.seed = a.seed;
  if (!a.controller.empty()) {
    sc.sim.mode =
        a.controller == "decentralized" ? sim::ControllerMode::kDecentralized : sim::ControllerMode::kCentralized;
  }
  a.controller = sc.sim.mode == sim::ControllerMode::kDecentralized ? "decentralized" : "centralized";
  if (sc.sim.mode == sim::ControllerMode::kDecentralized) {
    // The scenario's settings, with no stiffness on what no drone observes
    // (the platform's position and yaw).
    sc.sim.agent = control::DroneAgentConfig::FromController(sc.sim.controller);
  }
  if (a.controller == "centralized" && a.estimation.empty()) {
    a.estimation = "noisy-truth";  // the baseline flies on the truth, whatever the scenario's agents measure
  }
  if (!a.estimation.empty()) {
    sc.sim.estimation = a.estimation == "vision" ? sim::EstimationMode::kVision : sim::EstimationMode::kNoisyTruth;
  }
  const bool vision = sc.sim.estimation == sim::EstimationMode::kVision;
  a.estimation = vision ? "vision" : "noisy-truth";
  // What the chosen run would ignore is refused, not dropped.
  if (!vision && !a.camera.empty()) {
    throw ConfigError("--camera does nothing without --estimation vision (no drone here looks through a camera)");
  }
  if (vision && sc.sim.mode != sim::ControllerMode::kDecentralized) {
    throw ConfigError(
        "--estimation vision needs --controller decentralized (the centralized controller flies on "
        "the truth)");
  }
  if (vision) {
    const std::string camera_file = !a.camera.empty() ? ResolveData(a.camera, "cameras", "camera", argv0)
                                    : !sc.camera_file.empty()
                                        ? sc.camera_file
                                        : ResolveData("rpi-v2-640x480", "cameras", "camera", argv0);
    sc.sim.cameras.camera = io::LoadCameraInfoYaml(camera_file);
  }
  if (!a.faults.empty()) sim::LoadFaults(a.faults, sc.robot.num_legs(), sc.duration_s, sc.sim);
  if (a.pipeline == "paper") {
    if (!vision) throw ConfigError("--pipeline paper is the vision pipeline's: it needs --estimation vision");
    // The paper's: ArUco's own corners (no edge refinement; found at full
    // resolution, as a decimated search's corners would be coarse), the
    // additive EKF with its gate and no chi^2 test.
    sc.sim.cameras.detector.refine_corners = false;
    sc.sim.cameras.detector.decimation = 1;
    sc.sim.filter.form = estimation::FilterForm::kPaper;
    sc.sim.filter.gate_chi2 = std::numeric_limits<double>::infinity();
  }
  if (a.velocity_from_geometry) {
    // The leg rates come from the error-state filter's v_PB_P: the paper's
    // filter and the noisy truth have none.
    if (!vision || a.pipeline != "ours") {
      throw ConfigError(
          "--velocity-from-geometry needs --estimation vision and --pipeline ours (the filter's "
          "relative velocity)");
    }
    sc.sim.agent.velocity_from_geometry = true;
  }
  if (a.realism == "off") {
    sc.sim.realism = {};
  } else if (!a.realism.empty()) {
    sc.sim.realism = sim::LoadRealism(ResolveData(a.realism, "realism", "realism set", argv0));
  }
  // Options that would do nothing are refused, not ignored: turning off an
  // imperfection no realism set turns on, or the same one kept and removed.
  for (const std::string& key : a.realism_off) {
    const std::vector<std::string> active = sc.sim.realism.Active();
    if (std::find(active.begin(), active.end(), key) == active.end()) {
      throw ConfigError("--realism-off " + key + ": no imperfection '" + key + "' is on" +
                        (active.empty() ? std::string(" (no realism set: give --realism NAME)") : " (on: " + [&] {
                          std::string on;
                          for (const std::string& k : active) on += (on.empty() ? "" : ", ") + k;
                          return on;
                        }() + ")"));
    }
    if (a.realism_only == key) {
      throw ConfigError("--realism-only " + key + " and --realism-off " + key + " contradict each other");
    }
  }
  if (!a.realism_only.empty() && sc.sim.realism.Active().empty()) {
    throw ConfigError("--realism-only: no realism set is on (give --realism NAME)");
  }
  for (const std::string& key : a.realism_off) sim::SetRealismOff(sc.sim.realism, key);
  if (!a.realism_only.empty()) sc.sim.realism = sim::RealismOnly(sc.sim.realism, a.realism_only);
  const std::vector<std::string> camera_only = {"calibration", "rolling_shutter", "lighting",
                                                "defocus",     "frame_timing",    "marker"};
  for (const std::string& key : sc.sim.realism.Active()) {
    if (!vision && std::find(camera_only.begin(), camera_only.end(), key) != camera_only.end()) {
      throw ConfigError("the imperfection '" + key + "' (" + sc.sim.realism.source +
                        ") is the camera's: it does nothing without --estimation vision (turn it off with "
                        "--realism-off " +
                        key + ")");
    }
  }
  if (!vision && (sc.sim.faults.frame_drop > 0 || !sc.sim.faults.camera_blackouts.empty())) {
    throw ConfigError("camera faults (frame_drop, camera_blackouts) do nothing without --estimation vision" +
                      std::string(a.faults.empty() ? " (they come from the scenario)" : " (" + a.faults + ")"));
  }
  constexpr double kHour = 3600;
  if (sc.duration_s > kHour && !a.allow_long) {
    throw ConfigError(
        "a duration of " + io::CsvWriter::Num(sc.duration_s) + " s is over an hour: its logs would take about " +
        io::CsvWriter::Num(std::round(sc.duration_s * 2e-4 * 10) / 10) + " GB; --allow-long runs it anyway");
  }
  if (!(sc.duration_s > sc.metrics_from_s)) {
    throw ConfigError("the duration (" + std::to_string(sc.duration_s) +
                      " s) must be longer than the scenario's metrics_from_s (" + std::to_string(sc.metrics_from_s) +
                      " s)");
  }
  return sc;
}

// The run in one-second pieces (a whole number of control periods), with a
// progress line for runs longer than a few seconds. Returns the wall time;
// a divergence ends the run and is reported in `metrics` and `diverged`.
double RunScenario(const sim::Scenario& sc, sim::Simulation& simulation, sim::ScenarioDriver& driver, sim::RunLog& log,
                   sim::RunMetrics& metrics, bool quiet, std::string& diverged) {
  const auto record = [&](const sim::SimulationSample& s) {
    log.Add(s);
    metrics.Add(s, driver.ScoredPosition(s));
  };
  const auto wall_start = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  };
  const bool progress = !quiet && sc.duration_s > 5;
  double done = 0, last_report = 0;
  while (done < sc.duration_s - 1e-9 && diverged.empty()) {
    const double piece = std::min(1.0, sc.duration_s - done);
    try {
      simulation.Run(piece, std::ref(driver), record);
    } catch (const sim::SimulationDiverged& e) {
      // The robot went out of control: the run ends here, reported as a crash.
      diverged = e.what();
      metrics.Diverged(diverged, simulation.time());
    }
    done += piece;
    if (progress && (elapsed() - last_report > 2 || done >= sc.duration_s - 1e-9)) {
      last_report = elapsed();
      std::fprintf(stderr, "fpr-sim: %s %.0f/%.0f s simulated, %.1fx real time%s\n", sc.name.c_str(), done,
                   sc.duration_s, done / std::max(elapsed(), 1e-9), metrics.crashed() ? ", CRASHED" : "");
    }
  }
  return elapsed();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Run a scenario in the simulator and write log.csv and metrics.json.", "fpr-sim"};
  SimArgs a;
  AddOptions(app, a);
  FPR_PARSE(app, argc, argv);

  try {
    const sim::Scenario sc = ConfigureScenario(a, argv[0]);
    io::PrepareRunFolder(a.out_dir, {"metrics.json", "log.csv", "quadrotors.csv"}, a.force);
    const bool vision = sc.sim.estimation == sim::EstimationMode::kVision;
    sim::Simulation simulation(sc.robot, sc.sim);
    const model::RobotModel& model = simulation.model();
    const int n = model.num_legs();
    const Eigen::VectorXd q_start = model.NominalConfiguration(PoseFromPositionQuaternion(
        sc.start_position, Eigen::Quaterniond(Eigen::AngleAxisd(sc.start_yaw, Eigen::Vector3d::UnitZ()))));
    Eigen::VectorXd q0 = q_start;
    q0.head<3>() += sc.start_offset;
    simulation.Reset(q0);

    const bool decentralized = sc.sim.mode == sim::ControllerMode::kDecentralized;
    sim::ScenarioDriver driver(sc, simulation, q_start, a.seed);
    sim::RunLog log(a.out_dir, n, decentralized);
    sim::RunMetrics metrics(sc, n, decentralized);
    std::string diverged;
    const double wall = RunScenario(sc, simulation, driver, log, metrics, a.quiet, diverged);

    nlohmann::json m = metrics.Json(simulation);
    m["scenario"] = sc.name;
    m["controller"] = a.controller;
    m["estimation"] = decentralized ? a.estimation : "truth";
    m["scenario_file"] = sc.source;
    m["seed"] = a.seed;
    m["duration_s"] = sc.duration_s;
    m["metrics_from_s"] = sc.metrics_from_s;
    m["realism"] = sim::RealismJson(sc.sim.realism, simulation);
    m["pipeline"] = a.pipeline;
    m["velocity_from_geometry"] = a.velocity_from_geometry;
    m["set"] = a.set;
    m["realtime_factor"] = sc.duration_s / std::max(wall, 1e-9);
    m["wall_s"] = wall;
    // The logs complete first, metrics.json last: its presence marks a
    // complete run.
    log.Close();
    io::WriteFileAtomically(a.out_dir + "/metrics.json", m.dump(2) + "\n");
    if (!diverged.empty()) std::fprintf(stderr, "fpr-sim: %s\n", diverged.c_str());
    std::printf(
        "%s (%s, %s): %.1f s simulated in %.2f s (%.1fx real time); from %.1f s: position %.3f m, roll %.2f, "
        "pitch %.2f, legs %.2f deg RMS; %ld saturations%s\n",
        sc.name.c_str(), a.controller.c_str(), decentralized ? a.estimation.c_str() : "truth", sc.duration_s, wall,
        sc.duration_s / std::max(wall, 1e-9), sc.metrics_from_s, metrics.position_rmse_m(), metrics.roll_rmse_deg(),
        metrics.pitch_rmse_deg(), metrics.leg_rmse_deg(), metrics.saturations(), metrics.crashed() ? "; CRASHED" : "");
    if (vision) {
      for (int i = 0; i < n; ++i) {
        const sim::CameraCounters& c = simulation.camera_counters(i);
        std::printf("  drone %d: marker in %.1f %% of %ld frames\n", i,
                    c.delivered > 0 ? 100.0 * static_cast<double>(c.detected) / static_cast<double>(c.delivered) : 0.0,
                    c.delivered);
      }
    }
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-sim", e);
  }
  return 0;
}
