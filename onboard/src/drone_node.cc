#include "fpr/onboard/drone_node.h"

#include <string>
#include "fpr/common/error.h"

namespace fpr::onboard {

DroneNode::DroneNode(const model::RobotModel& model, int drone, const control::DroneAgentConfig& agent,
                     control::Transport& transport, std::unique_ptr<RelativePoseEstimator> estimator)
    : agent_(model, drone, agent), transport_(transport), estimator_(std::move(estimator)) {}

const RelativePoseEstimator& DroneNode::estimator() const {
  FPR_INVARIANT(estimator_, "DroneNode " + std::to_string(drone()) + " has no estimator");
  return *estimator_;
}

void DroneNode::AddGyro(TimeNs t_ns, const Eigen::Vector3d& w_WB_B) {
  if (estimator_) estimator_->AddGyro(t_ns, w_WB_B);
}

FrameResult DroneNode::AddFrame(TimeNs t_exposure_ns, const cv::Mat& gray) {
  FPR_INVARIANT(estimator_, "DroneNode " + std::to_string(drone()) + ": a frame without an estimator");
  return estimator_->AddFrame(t_exposure_ns, gray);
}

void DroneNode::Receive(TimeNs t_ns) {
  received_ns_ = t_ns;
  const int self = drone();
  // A transport end delivers only what is addressed to its drone; the check
  // keeps a shared bus handed in by mistake from feeding one drone the
  // others' mail.
  transport_.DeliverUntil(
      t_ns,
      [&](int to, const control::InformationVector& z) {
        if (to == self) agent_.Receive(z);
      },
      [&](int to, const control::OperatorCommand& c) {
        if (to == self) agent_.ReceiveOperator(c);
      });
}

const control::DroneMeasurement& DroneNode::Step(TimeNs t_ns, const AutopilotState& autopilot) {
  FPR_INVARIANT(estimator_, "DroneNode " + std::to_string(drone()) + ": Step needs a relative pose");
  const estimation::FilterEstimate e = estimator_->Estimate(t_ns);
  control::DroneMeasurement m;
  m.X_PB = e.X_PB;
  m.relative_pose_tracking = e.status == estimation::FilterStatus::kTracking;
  m.v_PB_P = e.v_PB_P;
  m.rpy_O = autopilot.rpy_O;
  m.v_WB_B = autopilot.v_WB_B;
  return Step(t_ns, m);
}

const control::DroneMeasurement& DroneNode::Step(TimeNs t_ns, const control::DroneMeasurement& m) {
  if (received_ns_ != t_ns) Receive(t_ns);
  measured_ = m;
  agent_.Step(t_ns, measured_);
  transport_.Publish(t_ns, agent_.zeta());
  return measured_;
}

}  // namespace fpr::onboard
