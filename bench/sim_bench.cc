// Simulation speed on one core (targets: >= 200 times real time with
// ground-truth feedback; >= 5 with three rendered cameras and >= 100 on
// noisy truth): one simulated second of the hover and of the
// contact scenario's world per iteration, the whole closed loop (MuJoCo at
// 4 ms, three PX4-like autopilots at 250 Hz with sensor noise, the
// centralized controller at 50 Hz, or the three decentralized agents). Baseline in the same run: MuJoCo alone stepping
// the same world (without the ground) for a second with the rotors held.
//
// Run: build/release/bin/fpr-bench-sim --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// realtime_factor is simulated seconds per wall-clock second.
#include <benchmark/benchmark.h>

#include "fpr/io/camera_io.h"
#include "fpr/model/statics.h"
#include "fpr/sim/simulation.h"
#include "fpr/synth/flight_sequence.h"
#include "fpr/synth/marker_renderer.h"

namespace {

using namespace fpr;

model::RobotDescription Robot() { return model::LoadRobotDescription(FPR_SOURCE_DIR "/data/robots/ls2n-fpr.yaml"); }

Eigen::VectorXd Hover(const model::RobotModel& m) {
  return m.NominalConfiguration(PoseFromPositionQuaternion(Eigen::Vector3d(0, 0, 1.5), Eigen::Quaterniond::Identity()));
}

void RunClosedLoop(benchmark::State& st, bool board) {
  const model::RobotDescription robot = Robot();
  sim::SimulationConfig config;
  config.controller = sim::ControllerConfigFor(robot);
  if (board) {
    config.world.tool = true;
    config.world.boards.push_back(sim::ContactBoard{});
  }
  sim::Simulation simulation(robot, config);
  const Eigen::VectorXd q_d = Hover(simulation.model());
  simulation.Reset(q_d);
  const auto reference = [&](double, control::ControlReference& r) { r.q_d = q_d; };
  for (auto _ : st) simulation.Run(1.0, reference, nullptr);
  st.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}

// The decentralized loop: three agents sharing zeta over the bus,
// each on noisy truth or on its own rendered 640x480 camera at 20 Hz (the
// marker detected and tracked, the filter on the gyro). One simulated second
// of hover per iteration, after a second of settling.
void RunDecentralized(benchmark::State& st, bool vision) {
  const model::RobotDescription robot = Robot();
  sim::SimulationConfig config;
  config.controller = sim::ControllerConfigFor(robot);
  config.agent = sim::AgentConfigFor(robot);
  config.mode = sim::ControllerMode::kDecentralized;
  if (vision) {
    config.estimation = sim::EstimationMode::kVision;
    config.cameras.camera = io::LoadCameraInfoYaml(FPR_SOURCE_DIR "/data/cameras/rpi-v2-640x480.yaml");
  }
  sim::Simulation simulation(robot, config);
  const Eigen::VectorXd q_d = Hover(simulation.model());
  simulation.Reset(q_d);
  const auto reference = [&](double, control::ControlReference& r) { r.q_d = q_d; };
  simulation.Run(1.0, reference, nullptr);
  for (auto _ : st) simulation.Run(1.0, reference, nullptr);
  st.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
void BM_DecentralizedVisionHover(benchmark::State& st) { RunDecentralized(st, true); }
void BM_DecentralizedNoisyTruthHover(benchmark::State& st) { RunDecentralized(st, false); }
BENCHMARK(BM_DecentralizedVisionHover)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DecentralizedNoisyTruthHover)->Unit(benchmark::kMillisecond);

void BM_ClosedLoopHover(benchmark::State& st) { RunClosedLoop(st, false); }
void BM_ClosedLoopWithBoard(benchmark::State& st) { RunClosedLoop(st, true); }

void BM_BaselineMujocoOnly(benchmark::State& st) {
  const model::RobotDescription robot = Robot();
  // Without the ground: held rotors do not hold the robot, and contacts with
  // the ground would time something else than the free flight.
  sim::FlightWorldOptions options;
  options.ground = false;
  sim::FlightWorld world(robot, options);
  const model::RobotModel model(robot);
  const Eigen::VectorXd q = Hover(model);
  world.Reset(q, {0, 0, 0}, model::ComputeStaticThrusts(model, q).magnitude.mean() / 4);
  const int steps = static_cast<int>(1.0 / options.timestep);
  for (auto _ : st) {
    for (int k = 0; k < steps; ++k) world.Step();
  }
  st.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}

// One camera frame of a quadrotor of the paper's robot at the nominal
// configuration, ARUCO_MIP_36h12 at 0.109 m, an 8 ms exposure during which
// the drone turns at 0.5 rad/s: as the vision-in-the-loop simulation renders
// it (region around the marker, blur poses by image motion, OpenCV's noise),
// and as the image-sequence tools do (every pixel, 8 blur poses, per-pixel
// std::normal_distribution), the baseline.
void RenderFrame(benchmark::State& st, bool in_loop) {
  const model::RobotDescription robot = Robot();
  const io::Extrinsics ext = synth::FlightExtrinsics(robot, 0);
  const vision::MarkerSpec marker{"aruco:ARUCO_MIP_36h12", 0, 0.109, ""};
  const synth::MarkerRenderer renderer(io::LoadCameraInfoYaml(FPR_SOURCE_DIR "/data/cameras/rpi-v2-640x480.yaml"),
                                       vision::MakeMarkerBitmap(marker), marker.size);
  const model::RobotModel model(robot);
  model::ModelWorkspace ws(model);
  model.ComputeIgm(model.NominalConfiguration(), ws);
  Pose X_PB = Pose::Identity();
  X_PB.translation() = ws.p_WB.segment<3>(0);
  const Eigen::Vector3d r = robot.joints[0].p_PA;
  X_PB.linear() = Eigen::AngleAxisd(std::atan2(-r.y(), -r.x()), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Pose X_CM = Compose(Inverse(Compose(X_PB, ext.X_BC)), ext.X_PM);
  Pose X_CM_end = X_CM;
  X_CM_end.linear() = Eigen::AngleAxisd(0.004, Eigen::Vector3d::UnitY()).toRotationMatrix() * X_CM.linear();
  synth::RenderOptions o;
  o.noise_sigma = 4;
  if (in_loop) {
    o.blur_step_px = 0.5;
    o.fast_noise = true;
  } else {
    o.skip_background = false;
  }
  for (auto _ : st) benchmark::DoNotOptimize(renderer.Render(X_CM, X_CM_end, o));
}
void BM_RenderFrameInLoop(benchmark::State& st) { RenderFrame(st, true); }
void BM_BaselineRenderFrameForSequences(benchmark::State& st) { RenderFrame(st, false); }

BENCHMARK(BM_RenderFrameInLoop)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineRenderFrameForSequences)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopHover)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopWithBoard)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineMujocoOnly)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
