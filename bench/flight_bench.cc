// fpr-drone's path from a camera frame to the setpoint it causes (target:
// <= 3 ms at 640x480 here): the frame into the node (marker tracking, eq.
// 14-15, the filter's update), the control step (reconstruction, observer,
// impedance law, eq. 22-30) and the SET_ATTITUDE_TARGET encoded by the PX4
// client, with each part alone as the baselines in the same run. Frames are
// rendered once, at the nominal configuration with a slow wobble, as drone
// 0's camera sees the marker.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "fpr/common/pose.h"
#include "fpr/comms/px4_client.h"
#include "fpr/control/drone_agent.h"
#include "fpr/io/camera_io.h"
#include "fpr/model/robot_description.h"
#include "fpr/model/robot_model.h"
#include "fpr/onboard/drone_node.h"
#include "fpr/synth/flight_sequence.h"
#include "fpr/synth/marker_renderer.h"

namespace {

using namespace fpr;

class NoNetwork final : public control::Transport {
 public:
  void Publish(TimeNs, const control::InformationVector&) override {}
  void PublishOperator(TimeNs, const control::OperatorCommand&) override {}
  void DeliverUntil(TimeNs, const std::function<void(int, const control::InformationVector&)>&,
                    const std::function<void(int, const control::OperatorCommand&)>&) override {}
};

struct Scene {
  model::RobotDescription robot =
      model::LoadRobotDescription(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml");
  model::RobotModel model{robot};
  vision::CameraModel camera = io::LoadCamera(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
  io::Extrinsics mount = synth::FlightExtrinsics(robot, 0);
  vision::MarkerSpec marker = synth::MarkerSpecOf(robot);
  std::vector<cv::Mat> frames;
  Pose X_PB = Pose::Identity();

  Scene() {
    model::ModelWorkspace ws(model);
    const Eigen::VectorXd q = model.NominalConfiguration();
    model.ComputeIgm(q, ws);
    const Eigen::Vector3d p_WB = ws.p_WB.segment<3>(0);
    const Eigen::Vector3d p_WP = q.head<3>();
    Pose X_WB = Pose::Identity();
    X_WB.translation() = p_WB;
    X_WB.linear() = Eigen::AngleAxisd(control::FacingYaw(p_WB, p_WP), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Pose X_WP = Pose::Identity();
    X_WP.translation() = p_WP;
    X_PB = Compose(Inverse(X_WP), X_WB);
    const synth::MarkerRenderer renderer(camera, vision::MakeMarkerBitmap(marker), marker.size);
    for (int k = 0; k < 40; ++k) {
      // A wobble of a few centimetres and degrees, as in a hover.
      Pose X = X_PB;
      X.translation() += 0.02 * Eigen::Vector3d(std::sin(0.3 * k), std::cos(0.2 * k), 0.5 * std::sin(0.1 * k));
      X.linear() =
          X.linear() * Eigen::AngleAxisd(0.03 * std::sin(0.25 * k), Eigen::Vector3d::UnitX()).toRotationMatrix();
      const Pose X_CM = Compose(Compose(Inverse(mount.X_BC), Inverse(X)), mount.X_PM);
      synth::RenderOptions r;
      r.seed = static_cast<std::uint64_t>(k) + 1;
      frames.push_back(renderer.Render(X_CM, r));
    }
  }

  std::unique_ptr<onboard::DroneNode> Node(control::Transport& t) const {
    estimation::RelativePoseFilterConfig fc;
    fc.leg_joint = robot.joints[0];
    return std::make_unique<onboard::DroneNode>(
        model, 0, control::AgentConfigFor(robot), t,
        std::make_unique<onboard::RelativePoseEstimator>(camera, marker, mount.X_BC, mount.X_PM, fc));
  }
};

const Scene& TheScene() {
  static const Scene scene;
  return scene;
}

constexpr TimeNs kFrame = 50'000'000;  // 20 Hz
constexpr TimeNs kGyro = 4'000'000;    // 250 Hz

// The frame, the step on it and the setpoint's bytes, with the gyro samples
// of the frame period before it (what fpr-drone does between two frames,
// but for the other 1.5 control steps).
void BM_FrameToSetpoint(benchmark::State& state) {
  const Scene& s = TheScene();
  NoNetwork net;
  auto node = s.Node(net);
  std::size_t bytes = 0;
  comms::Px4Client px4({}, [&](std::span<const std::uint8_t> b) { bytes += b.size(); });
  TimeNs t = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    for (int g = 0; g < kFrame / kGyro; ++g) node->AddGyro(t + g * kGyro, Eigen::Vector3d::Zero());
    t += kFrame;
    node->AddFrame(t - 10'000'000, s.frames[k++ % s.frames.size()]);
    const control::DroneMeasurement& m = node->Step(t, onboard::AutopilotState{});
    px4.SendSetpoint(t, node->agent().command().q_OB, node->agent().command().thrust);
    benchmark::DoNotOptimize(m.X_PB);
  }
  state.counters["tracking"] = node->estimator().Estimate(t).status == estimation::FilterStatus::kTracking;
  benchmark::DoNotOptimize(bytes);
}
BENCHMARK(BM_FrameToSetpoint)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Baseline: the frame alone into the node (vision and the filter's update).
void BM_FrameIntoTheNode(benchmark::State& state) {
  const Scene& s = TheScene();
  NoNetwork net;
  auto node = s.Node(net);
  TimeNs t = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    for (int g = 0; g < kFrame / kGyro; ++g) node->AddGyro(t + g * kGyro, Eigen::Vector3d::Zero());
    t += kFrame;
    benchmark::DoNotOptimize(node->AddFrame(t - 10'000'000, s.frames[k++ % s.frames.size()]));
  }
}
BENCHMARK(BM_FrameIntoTheNode)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Baseline: a control step and its setpoint, no frame.
void BM_StepAndSetpoint(benchmark::State& state) {
  const Scene& s = TheScene();
  NoNetwork net;
  auto node = s.Node(net);
  comms::Px4Client px4({}, [](std::span<const std::uint8_t>) {});
  control::DroneMeasurement m;
  m.X_PB = s.X_PB;
  TimeNs t = 0;
  for (auto _ : state) {
    t += 20'000'000;
    node->Step(t, m);
    px4.SendSetpoint(t, node->agent().command().q_OB, node->agent().command().thrust);
  }
}
BENCHMARK(BM_StepAndSetpoint)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
