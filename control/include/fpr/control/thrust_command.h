// From each quadrotor's thrust force f_i (eq. 12) to what its autopilot takes
// (paper section 4.2-4.3): a thrust magnitude and an attitude (eq. 29), the
// yaw corrected into the autopilot's own level frame O_i (eq. 30), and the
// thrust normalized by the motors' curve (what MAVLink's SET_ATTITUDE_TARGET
// carries).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace fpr::control {

// Limits on one quadrotor's thrust, and the saturation policy:
//   1. tilt: a force tilted more than max_tilt_rad from the vertical keeps its
//      vertical component (the robot's weight comes first) and loses
//      horizontal magnitude until it is at max_tilt_rad; a force pointing
//      down (or horizontal) becomes min_thrust_n straight up;
//   2. magnitude: clamped to [min_thrust_n, max_thrust_n], direction kept.
// Every saturation is flagged; nothing is clipped silently.
struct ThrustLimits {
  double min_thrust_n = 0.5;
  double max_thrust_n = 26.0;
  double max_tilt_rad = 0.7853981633974483;  // 45 degrees (PX4's MPC_TILTMAX_AIR default)
};

struct AttitudeThrust {
  Eigen::Quaterniond q_FB = Eigen::Quaterniond::Identity();  // desired attitude of B in the frame of f
  double thrust_n = 0;                                       // along z_B
  bool tilt_limited = false;
  bool thrust_limited = false;
  bool saturated() const { return tilt_limited || thrust_limited; }
};

// Eq. 29: the attitude whose z axis is along f (after the limits) with yaw
// `yaw_d` (ZYX yaw, eq. 24's convention, in the same frame as f, which must
// be gravity-aligned: W, or H), and the thrust magnitude.
AttitudeThrust AttitudeThrustFromForce(const Eigen::Vector3d& f, double yaw_d, const ThrustLimits& limits);

// The desired yaw of a quadrotor at p_B facing the platform's centre p_P
// (the nominal camera mount looks at the marker under it), in their frame.
double FacingYaw(const Eigen::Vector3d& p_B, const Eigen::Vector3d& p_P);

// Eq. 30: an attitude expressed in the gravity-aligned frame F into the
// autopilot's frame O_i, which shares F's roll and pitch but has another yaw.
// yaw_O and yaw_F are the quadrotor's measured yaw in O_i and in F; the
// desired yaw in O_i is yaw_O + (yaw_d_F - yaw_F), roll and pitch unchanged.
Eigen::Quaterniond AttitudeInOnboardFrame(const Eigen::Quaterniond& q_FB_d, double yaw_O, double yaw_F);

// What a PX4 autopilot takes in offboard attitude mode (SET_ATTITUDE_TARGET):
// an attitude in its own level frame O_i and a normalized thrust.
struct AutopilotCommand {
  Eigen::Quaterniond q_OB = Eigen::Quaterniond::Identity();
  double thrust = 0;  // normalized, [0, 1]
};

// The motors' static thrust curve, PX4's THR_MDL_FAC model: thrust =
// max_thrust_n ((1 - k) u + k u^2) for the normalized command u in [0, 1].
struct ThrustCurve {
  double max_thrust_n = 26.0;
  double model_factor = 0.0;  // k in [0, 1]; 0: linear
  double Newtons(double u) const;
  // The inverse, clamped to [0, 1].
  double Normalized(double thrust_n) const;
};

// What the autopilot gets for eq. 29's result: the attitude into O_i (eq.
// 30, the quadrotor's measured yaw yaw_O in O_i and yaw_F in F) and the
// thrust through the curve.
AutopilotCommand OnboardCommand(const AttitudeThrust& a, double yaw_O, double yaw_F, const ThrustCurve& curve);

}  // namespace fpr::control
