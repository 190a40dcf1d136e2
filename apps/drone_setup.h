// What fpr-drone builds from its configuration, shared with the tests that
// run the same node in process: the filter's and the agent's settings and
// the marker.
#pragma once

#include "filter_config.h"
#include "fpr/common/pose.h"
#include "fpr/control/drone_agent.h"
#include "fpr/io/drone_config.h"
#include "fpr/model/robot_description.h"
#include "fpr/vision/marker.h"

namespace fpr::apps {

// The filter file's settings (defaults without one), with the drone's leg
// joint unless the file says use_leg_joint: false.
inline estimation::RelativePoseFilterConfig DroneFilterConfig(const io::DroneConfig& c,
                                                              const model::RobotDescription& robot) {
  estimation::RelativePoseFilterConfig fc;
  bool use_leg_joint = true;
  if (!c.filter.empty()) fc = LoadFilterConfig(c.filter, fc, use_leg_joint);
  if (use_leg_joint) fc.leg_joint = robot.joints[static_cast<std::size_t>(c.drone)];
  return fc;
}

// fpr-sim's agent (control::AgentConfigFor) with the configuration's limits.
inline control::DroneAgentConfig DroneAgentConfigOf(const io::DroneConfig& c, const model::RobotDescription& robot) {
  control::DroneAgentConfig agent = control::AgentConfigFor(robot);
  agent.limits.max_tilt_rad = c.max_tilt_deg * kDeg;
  agent.peer_timeout_s = c.peer_timeout_s;
  agent.operator_timeout_s = c.operator_timeout_s;
  agent.camera_hold_s = c.camera_hold_s;
  return agent;
}

inline vision::MarkerSpec MarkerOf(const model::RobotDescription& robot) {
  vision::MarkerSpec m;
  m.family = robot.marker.family;
  m.id = robot.marker.id;
  m.size = robot.marker.size;
  return m;
}

}  // namespace fpr::apps
