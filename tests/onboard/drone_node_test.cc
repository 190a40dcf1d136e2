// The onboard program as one object: it is the agent it wraps (same inputs,
// same f_i and command), it publishes its zeta every step, takes from its
// transport only what is addressed to it, receives once per instant (so a
// peer's zeta of the same instant waits for the next step), and refuses a
// vision step or a frame without an estimator.
#include "fpr/onboard/drone_node.h"

#include <gtest/gtest.h>

#include <deque>
#include <stdexcept>

#include "../support/marker_scenes.h"
#include "fpr/common/error.h"
#include "fpr/model/robot_description.h"
#include "fpr/synth/marker_renderer.h"

namespace fpr::onboard {
namespace {

constexpr TimeNs kStep = 20'000'000;  // 50 Hz

// A network with zero latency that records what is published and hands out
// whatever is queued, addressed to anyone: a node must keep only its own.
class RecordingTransport : public control::Transport {
 public:
  struct Mail {
    int to;
    bool is_operator;
    control::InformationVector zeta;
    control::OperatorCommand command;
  };
  void Publish(TimeNs, const control::InformationVector& zeta) override { published.push_back(zeta); }
  void PublishOperator(TimeNs, const control::OperatorCommand& command) override {
    queue.push_back(Mail{0, true, {}, command});
  }
  void DeliverUntil(TimeNs, const std::function<void(int, const control::InformationVector&)>& zeta,
                    const std::function<void(int, const control::OperatorCommand&)>& command) override {
    ++deliveries;
    for (const Mail& m : queue) {
      if (m.is_operator) {
        command(m.to, m.command);
      } else {
        zeta(m.to, m.zeta);
      }
    }
    queue.clear();
  }
  std::vector<control::InformationVector> published;
  std::deque<Mail> queue;
  int deliveries = 0;
};

struct Fixture {
  model::RobotModel model{model::LoadRobotDescription(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml")};
  control::DroneMeasurement m;
  Fixture() {
    model::ModelWorkspace ws(model);
    model.ComputeIgm(model.NominalConfiguration(), ws);
    m.X_PB.translation() = ws.p_WB.segment<3>(0);
    m.X_PB.translation().y() += 0.02;  // off the reference: a non-trivial f_i
  }
  control::InformationVector Peer(int j, TimeNs t) const {
    control::InformationVector z;
    z.drone = j;
    z.t_ns = t;
    z.theta = model.description().nominal_leg_angles[static_cast<std::size_t>(j)] + 0.05 * j;
    z.thrust_n = 5 + j;
    return z;
  }
};

TEST(DroneNode, IsItsAgentAndPublishesItsZetaEachStep) {
  Fixture f;
  const control::DroneAgentConfig config;
  RecordingTransport net;
  DroneNode node(f.model, 0, config, net);
  control::DroneAgent bare(f.model, 0, config);
  for (int k = 0; k < 6; ++k) {
    const TimeNs t = k * kStep;
    for (int j : {1, 2}) {
      net.queue.push_back(RecordingTransport::Mail{0, false, f.Peer(j, t), {}});
      bare.Receive(f.Peer(j, t));
    }
    node.Step(t, f.m);
    bare.Step(t, f.m);
    ASSERT_EQ(net.published.size(), static_cast<std::size_t>(k + 1));
    EXPECT_EQ(net.published.back().t_ns, t);
    EXPECT_EQ(net.published.back().drone, 0);
    EXPECT_EQ(net.published.back().thrust_n, bare.zeta().thrust_n);
    EXPECT_EQ((node.agent().thrust_forces() - bare.thrust_forces()).norm(), 0.0);
    EXPECT_EQ(node.agent().command().thrust, bare.command().thrust);
    EXPECT_TRUE(node.agent().peer_fresh(1) && node.agent().peer_fresh(2));
  }
  EXPECT_NE(bare.zeta().thrust_n, 0.0);
}

TEST(DroneNode, TakesOnlyWhatIsAddressedToIt) {
  Fixture f;
  RecordingTransport net;
  DroneNode node(f.model, 0, control::DroneAgentConfig{}, net);
  // Peer 1's zeta addressed to drone 2, and an operator command to drone 1.
  net.queue.push_back(RecordingTransport::Mail{2, false, f.Peer(1, 0), {}});
  control::OperatorCommand c;
  c.t_ns = 0;
  c.reference.q_d = f.model.NominalConfiguration();
  c.reference.q_d(2) += 0.3;
  c.reference.nu_d = c.reference.nudot_d = c.reference.tau_e_d = Eigen::VectorXd::Zero(f.model.nv());
  net.queue.push_back(RecordingTransport::Mail{1, true, {}, c});
  node.Step(0, f.m);
  EXPECT_FALSE(node.agent().peer_fresh(1));
  EXPECT_TRUE(node.agent().mode().operator_stale);  // no command of its own
  // The same mail addressed to it is taken.
  net.queue.push_back(RecordingTransport::Mail{0, false, f.Peer(1, kStep), {}});
  net.queue.push_back(RecordingTransport::Mail{0, true, {}, c});
  c.t_ns = kStep;
  net.queue.back().command.t_ns = kStep;
  node.Step(kStep, f.m);
  EXPECT_TRUE(node.agent().peer_fresh(1));
  EXPECT_FALSE(node.agent().mode().operator_stale);
}

TEST(DroneNode, ReceivesOncePerInstant) {
  Fixture f;
  RecordingTransport net;
  DroneNode node(f.model, 0, control::DroneAgentConfig{}, net);
  node.Receive(0);
  // A peer publishes at the same instant over a zero-latency link: not seen
  // in this step (the centralized law's peers are of the same step too).
  net.queue.push_back(RecordingTransport::Mail{0, false, f.Peer(1, 0), {}});
  node.Step(0, f.m);
  EXPECT_EQ(net.deliveries, 1);
  EXPECT_FALSE(node.agent().peer_fresh(1));
  // Stepping without an explicit Receive receives first.
  node.Step(kStep, f.m);
  EXPECT_EQ(net.deliveries, 2);
  EXPECT_TRUE(node.agent().peer_fresh(1));
}

TEST(DroneNode, WithoutAnEstimatorAVisionStepOrAFrameIsAProgrammingError) {
  Fixture f;
  RecordingTransport net;
  DroneNode node(f.model, 0, control::DroneAgentConfig{}, net);
  EXPECT_FALSE(node.has_estimator());
  EXPECT_THROW(node.Step(0, AutopilotState{}), InvariantError);
  EXPECT_THROW(node.AddFrame(0, cv::Mat(10, 10, CV_8UC1)), InvariantError);
  EXPECT_THROW(node.estimator(), InvariantError);
  node.AddGyro(0, Eigen::Vector3d::Zero());  // nothing to feed: ignored
  EXPECT_TRUE(net.published.empty());
}

// With an estimator the step flies on the filter's relative pose: after one
// still frame, X_PB is the filter's.
TEST(DroneNode, AVisionStepFliesOnItsFiltersRelativePose) {
  Fixture f;
  const vision::CameraModel camera = test::ShippedCamera();
  const vision::MarkerSpec marker{"aruco:ARUCO_MIP_36h12", 0, 0.109, ""};
  const synth::MarkerRenderer renderer(camera, vision::MakeMarkerBitmap(marker), marker.size);
  // Camera = body, marker = platform: X_PB = X_CM^-1.
  Pose X_CM = Pose::Identity();
  X_CM.linear() = Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_CM.translation() = Eigen::Vector3d(0.05, 0.1, 1.2);
  RecordingTransport net;
  DroneNode node(f.model, 0, control::DroneAgentConfig{}, net,
                 std::make_unique<RelativePoseEstimator>(camera, marker, Pose::Identity(), Pose::Identity()));
  ASSERT_TRUE(node.has_estimator());
  node.AddGyro(0, Eigen::Vector3d::Zero());
  const FrameResult seen = node.AddFrame(0, renderer.Render(X_CM, synth::RenderOptions{}));
  ASSERT_TRUE(seen.measured);
  node.AddGyro(kStep, Eigen::Vector3d::Zero());
  AutopilotState autopilot;
  autopilot.rpy_O = Eigen::Vector3d(0.01, -0.02, 0.7);
  autopilot.v_WB_B = Eigen::Vector3d(0.1, 0, 0);
  const control::DroneMeasurement& used = node.Step(kStep, autopilot);
  const estimation::FilterEstimate e = node.estimator().Estimate(kStep);
  EXPECT_TRUE(used.relative_pose_tracking);
  EXPECT_EQ((used.X_PB.matrix() - e.X_PB.matrix()).norm(), 0.0);
  // The filter starts on its one measurement (a single frame at 1.2 m: a few
  // cm in depth), not on the identity the agent would otherwise get.
  EXPECT_LT((used.X_PB.translation() - seen.measured->X_PB.translation()).norm(), 1e-3);
  EXPECT_LT((used.X_PB.translation() - Inverse(X_CM).translation()).norm(), 0.05);
  EXPECT_EQ(used.rpy_O, autopilot.rpy_O);
  EXPECT_EQ(used.v_WB_B, autopilot.v_WB_B);
  EXPECT_EQ(net.published.size(), 1u);
}

}  // namespace
}  // namespace fpr::onboard
