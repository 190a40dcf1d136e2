// A PX4-like multicopter autopilot for the simulator: what the real vehicle
// does with a SET_ATTITUDE_TARGET (attitude quaternion in its own level frame
// O_i and a normalized thrust), at 250 Hz:
//   attitude controller  tilt-prioritized quaternion error (Brescianini, Hehn
//                        and D'Andrea 2013; PX4's AttitudeControl): the tilt
//                        error is corrected first, the yaw error weighted by
//                        yaw_weight, then P gains to a body-rate setpoint;
//   rate controller      PID on the body rates (derivative on the
//                        measurement), as angular accelerations times the
//                        inertia plus the gyroscopic term;
//   mixer                quad X: collective thrust and three torques to four
//                        rotor thrusts, with PX4's "airmode"-like priority:
//                        when a rotor would exceed a limit the collective
//                        thrust gives way first, the torques second; every
//                        such step is counted.
// B is forward-left-up. Our own code, since PX4's controllers are not a
// library we can link; the structure and the defaults follow PX4 v1.13
// (MC_ROLL_P 6.5, MC_YAW_P 2.8, MC_YAW_WEIGHT 0.4, rate limits 220 / 200
// deg/s). No allocation; time comes in as dt.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "fpr/control/thrust_command.h"

namespace fpr::sim {

struct VehicleParams {
  // Airframe (ASSUMPTION: a 1.2 kg quadrotor of about 0.35 m diagonal; not published).
  Eigen::Vector3d inertia = Eigen::Vector3d(0.012, 0.012, 0.021);  // kg m^2 about B
  double arm_length = 0.175;                                       // m, centre to rotor
  double drag_coefficient = 0.016;                                 // m, rotor drag torque / thrust
  double motor_time_constant = 0.03;                               // s, first-order thrust lag
  // Attitude loop (rad/s per rad) and rate limits.
  double attitude_gain_roll_pitch = 6.5;
  double attitude_gain_yaw = 2.8;
  double yaw_weight = 0.4;
  double max_rate_roll_pitch = 3.84;  // 220 deg/s
  double max_rate_yaw = 3.49;         // 200 deg/s
  // Rate loop, as angular accelerations (1/s, 1/s^2, 1).
  Eigen::Vector3d rate_p = Eigen::Vector3d(20, 20, 8);
  Eigen::Vector3d rate_i = Eigen::Vector3d(10, 10, 4);
  Eigen::Vector3d rate_d = Eigen::Vector3d(0.25, 0.25, 0);
  double rate_integral_limit = 3.0;  // rad/s^2
};

using VehicleCommand = control::AutopilotCommand;

class Px4LikeVehicle {
 public:
  // min/max: one quadrotor's collective thrust limits (the robot file's).
  // thrust_model_factor: the robot file's THR_MDL_FAC (RobotDescription::thrust_model_factor).
  Px4LikeVehicle(const VehicleParams& params, double min_thrust_n, double max_thrust_n, double thrust_model_factor);

  // One autopilot step of dt seconds with the onboard attitude estimate q_OB
  // and the gyro w_B. Returns the four rotor thrust setpoints (N), rotor k at
  // RotorPosition(k); their lag is the motors' (the simulator's).
  const Eigen::Vector4d& Step(double dt, const VehicleCommand& command, const Eigen::Quaterniond& q_OB,
                              const Eigen::Vector3d& w_B);
  void Reset();

  // Rotor k in B (X configuration: front-left, rear-left, rear-right,
  // front-right) and its spin: +1 turns counter-clockwise seen from above,
  // so that its drag torque on B is -drag_coefficient * thrust about z_B.
  Eigen::Vector3d RotorPosition(int k) const;
  static double RotorSpin(int k) { return (k % 2 == 0) ? 1.0 : -1.0; }

  const control::ThrustCurve& thrust_curve() const { return curve_; }
  const Eigen::Vector3d& rate_setpoint() const { return rate_sp_; }
  long saturation_count() const { return saturations_; }

 private:
  VehicleParams p_;
  double min_rotor_, max_rotor_;
  control::ThrustCurve curve_;
  Eigen::Matrix4d allocation_;  // [T, tau_x, tau_y, tau_z] = A f
  Eigen::Matrix4d mixer_;       // A^-1
  Eigen::Vector3d integral_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_w_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_sp_ = Eigen::Vector3d::Zero();
  Eigen::Vector4d rotors_ = Eigen::Vector4d::Zero();
  bool started_ = false;
  long saturations_ = 0;
};

}  // namespace fpr::sim
