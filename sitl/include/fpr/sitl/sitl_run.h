// The parts of a SITL run (fpr-sitl) that are not operating-system I/O:
// its timeline, the scenario's operator track as fpr-teleop's script, the
// checks of the drones' configurations against each other and the
// scenario, the vehicles' sensor readings, and the statistics it reports.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fpr/io/drone_config.h"
#include "fpr/sim/scenario.h"
#include "fpr/sim/simulation.h"
#include "fpr/sitl/simulated_px4.h"
#include "fpr/vision/camera_model.h"

namespace fpr::sitl {

// When things happen, in seconds on fpr-teleop's script clock (from its
// start). The robot rests on the launch stand (sim::FlightWorld::Hold)
// until every vehicle is armed and in OFFBOARD, then lets go over
// release_s (sim::FlightWorld::Release); the scenario's time zero is
// ScenarioStart(), by which it must have begun to let go.
struct Timeline {
  double arm_at_s = 8.0;  // the drones need 2-3 s to be ready here, more on a loaded machine
  // Arm -> OFFBOARD (about 0.1 s: the drones stream before they arm) -> the
  // stand lets go over release_s -> the scenario starts.
  double takeoff_s = 5.0;
  double release_s = 3.0;
  double duration_s = 30;   // the scenario's
  double land_after_s = 0;  // after the scenario's end, the operator's land
  double landing_s = 12.0;  // from the land to the script's end (the drones disarm before)
  double ScenarioStart() const { return arm_at_s + takeoff_s; }
  double LandAt() const { return ScenarioStart() + duration_s + land_after_s; }
  double End() const { return LandAt() + landing_s; }
};

// An operator's action at a scenario time (e.g. an arm sent to a drone just
// restarted, which it must refuse while the robot flies).
struct ScriptAction {
  double t = 0;
  std::string action;  // fpr-teleop's: arm, land, kill, hold, allow-rejoin
  int drone = -1;      // -1: all
};

// The scenario's operator track as a script (format fpr-teleop-script/1):
// the arm, the track's inputs at each segment's start and end (as
// sim::TeleopAt has them, nominal legs between segments), `actions`, the
// land, the end; in time order.
std::string TeleopScript(const sim::Scenario& scenario, const Timeline& timeline,
                         const std::vector<ScriptAction>& actions = {});

// A run's configuration refused before anything starts. Throws ConfigError
// naming the drone's file and the key when: a drone index is not i for the
// i-th file, or is taken twice; the robot file differs from the scenario's
// (by content); the camera calibration is not the one the simulator
// renders with (size or intrinsics); the camera source is not
// dds:/fpr/drone<i>/camera; the autopilot URL is not a UDP port of its own;
// the DDS domains differ.
void CheckDroneConfigs(const std::vector<io::DroneConfig>& drones, const sim::Scenario& scenario,
                       const vision::CameraModel& rendered);

// What vehicle i's sensors read at this step, from the simulation's sample;
// the accelerometer from the velocity's change over dt (the previous
// velocity in W).
VehicleReading ReadingOf(const sim::QuadrotorSample& q, const Eigen::Vector3d& v_prev_W, double dt);

// What the robot does after a fault (a program killed, the operator gone),
// from the world's truth at each control step from the fault on: its worst
// tilt, its lowest height, when and how fast the platform reached the
// ground, where it came to rest. The paper does not say; SITL measures it.
class Aftermath {
 public:
  explicit Aftermath(double from_s) : from_s_(from_s) {}
  // The platform's state (q, nu as fpr::model has them) at scenario time
  // s, and the height of the robot's lowest body centre (the quadrotors
  // hang under the platform: they reach the ground first).
  void Add(double s, const Eigen::VectorXd& q, const Eigen::VectorXd& nu, double lowest_z);
  // Crashed: tilted past 60 degrees (as fpr-sim's metrics), or touched
  // down faster than hard_landing_m_s.
  nlohmann::json Json(double hard_landing_m_s = 1.0) const;
  bool landed() const { return touchdown_s_ >= 0; }
  double from_s() const { return from_s_; }
  double touchdown_s() const { return touchdown_s_; }        // -1 before
  bool tipped_over() const { return max_tilt_deg_ > 60.0; }  // crashed, whatever comes after

 private:
  double from_s_;
  double max_tilt_deg_ = 0, min_height_ = 1e9;
  double touchdown_s_ = -1, touchdown_speed_ = 0, descent_speed_ = 0;
  Eigen::Vector3d final_ = Eigen::Vector3d::Zero();
  double last_s_ = 0;
  long samples_ = 0;
};

// Median, 99th percentile and maximum of a sample (nearest rank).
struct Spread {
  long n = 0;
  double p50 = 0, p99 = 0, max = 0;
};
Spread SpreadOf(std::vector<double> values);

}  // namespace fpr::sitl
