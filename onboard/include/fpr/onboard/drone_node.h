// One quadrotor's onboard program as one object: its relative-pose estimator
// (camera frames and gyro, paper section 3), its share of the decentralized
// controller (control::DroneAgent, section 4) and its end of the network
// (control::Transport: zeta_i of eq. 28 out, the peers' zeta and the
// operator's command in). The simulator runs one per simulated drone over its
// in-process bus; the flight program runs one per quadrotor over the real
// links. Both call the same three things: AddGyro, AddFrame, Step.
//
// Without an estimator (noisy truth, or a motion-capture relative pose) the
// relative pose comes in with each step instead. Time comes in as stamps; a
// step allocates nothing beyond what the transport does.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>

#include "fpr/common/error.h"
#include "fpr/common/time.h"
#include "fpr/control/drone_agent.h"
#include "fpr/control/transport.h"
#include "fpr/model/robot_model.h"
#include "fpr/onboard/relative_pose_estimator.h"

namespace fpr::onboard {

// What the drone's autopilot reports at a control step.
struct AutopilotState {
  Eigen::Vector3d rpy_O = Eigen::Vector3d::Zero();   // roll, pitch, yaw in its level frame O_i
  Eigen::Vector3d v_WB_B = Eigen::Vector3d::Zero();  // body velocity
};

class DroneNode {
 public:
  // `transport` is this drone's end of the network: what it delivers is
  // addressed to `drone` (messages to others are not its to take) and it
  // outlives the node. `estimator` may be null: then Step takes the relative
  // pose from its caller.
  DroneNode(const model::RobotModel& model, int drone, const control::DroneAgentConfig& agent,
            control::Transport& transport, std::unique_ptr<RelativePoseEstimator> estimator = nullptr);

  // The gyro, w_WB_B at t_ns, to the estimator (ignored without one).
  void AddGyro(TimeNs t_ns, const Eigen::Vector3d& w_WB_B);
  // A camera frame exposed at t_exposure_ns (mid-exposure), delivered now.
  // Throws InvariantError without an estimator.
  FrameResult AddFrame(TimeNs t_exposure_ns, const cv::Mat& gray);

  // Takes what the transport has for this drone by t_ns: the peers' zeta and
  // the operator's commands. Step does it first unless Receive was called
  // for the same t_ns: a caller stepping several nodes at one instant
  // receives for all before stepping any, so that none sees (over a
  // zero-latency link) a zeta its peers published at that same instant.
  void Receive(TimeNs t_ns);

  // One control step at t_ns on the estimator's relative pose: receive, the
  // agent's step on the last operator command, zeta_i published. Throws
  // InvariantError without an estimator. Returns what the agent measured.
  const control::DroneMeasurement& Step(TimeNs t_ns, const AutopilotState& autopilot);
  // The same with the relative pose given (X_PB and its tracking flag in m).
  const control::DroneMeasurement& Step(TimeNs t_ns, const control::DroneMeasurement& m);

  // The operator's landing (control::DroneAgent::Land).
  void Land() { agent_.Land(); }

  const control::DroneAgent& agent() const { return agent_; }
  bool has_estimator() const { return estimator_ != nullptr; }
  // Requires has_estimator().
  const RelativePoseEstimator& estimator() const;
  int drone() const { return agent_.drone(); }

 private:
  control::DroneAgent agent_;
  control::Transport& transport_;
  std::unique_ptr<RelativePoseEstimator> estimator_;
  control::DroneMeasurement measured_;
  std::optional<TimeNs> received_ns_;  // the instant of the last Receive
};

}  // namespace fpr::onboard
