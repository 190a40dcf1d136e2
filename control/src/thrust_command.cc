#include "fpr/control/thrust_command.h"

#include <algorithm>
#include <cmath>

#include "fpr/common/pose.h"

namespace fpr::control {

AttitudeThrust AttitudeThrustFromForce(const Eigen::Vector3d& f_in, double yaw_d, const ThrustLimits& limits) {
  AttitudeThrust out;
  Eigen::Vector3d f = f_in;
  const double horizontal = f.head<2>().norm();
  if (!(f.z() > 0)) {
    f = Eigen::Vector3d(0, 0, limits.min_thrust_n);
    out.tilt_limited = true;
  } else if (horizontal > std::tan(limits.max_tilt_rad) * f.z()) {
    f.head<2>() *= std::tan(limits.max_tilt_rad) * f.z() / horizontal;
    out.tilt_limited = true;
  }
  double thrust = f.norm();
  if (thrust > limits.max_thrust_n || thrust < limits.min_thrust_n) {
    thrust = std::clamp(thrust, limits.min_thrust_n, limits.max_thrust_n);
    out.thrust_limited = true;
  }
  out.thrust_n = thrust;
  // z_B along f; x_B perpendicular to the horizontal y_c = Rz(yaw_d) e_y, so
  // that x_B's horizontal projection points at yaw_d and the attitude's ZYX
  // yaw (eq. 24) is exactly yaw_d (PX4's bodyzToAttitude; building x_B from
  // x_c instead, as Mellinger and Kumar do, shifts the ZYX yaw once tilted).
  // Well defined while the tilt is below 90 degrees.
  const Eigen::Vector3d z = f.normalized();
  const Eigen::Vector3d y_c(-std::sin(yaw_d), std::cos(yaw_d), 0);
  const Eigen::Vector3d x = y_c.cross(z).normalized();
  Eigen::Matrix3d R;
  R << x, z.cross(x), z;
  out.q_FB = Eigen::Quaterniond(R).normalized();
  return out;
}

double FacingYaw(const Eigen::Vector3d& p_B, const Eigen::Vector3d& p_P) {
  const Eigen::Vector3d d = p_P - p_B;
  return std::atan2(d.y(), d.x());
}

AutopilotCommand OnboardCommand(const AttitudeThrust& a, double yaw_O, double yaw_F, const ThrustCurve& curve) {
  return {AttitudeInOnboardFrame(a.q_FB, yaw_O, yaw_F), curve.Normalized(a.thrust_n)};
}

Eigen::Quaterniond AttitudeInOnboardFrame(const Eigen::Quaterniond& q_FB_d, double yaw_O, double yaw_F) {
  // R_OF = Rz(yaw_O - yaw_F): F and O_i differ by a rotation about the
  // vertical, so R_OB_d = R_OF R_FB_d keeps roll and pitch (ZYX) and shifts
  // the yaw by yaw_O - yaw_F, which is eq. 30.
  const Eigen::Quaterniond q_OF(Eigen::AngleAxisd(std::remainder(yaw_O - yaw_F, 2 * M_PI), Eigen::Vector3d::UnitZ()));
  return (q_OF * q_FB_d).normalized();
}

double ThrustCurve::Newtons(double u) const {
  u = std::clamp(u, 0.0, 1.0);
  return max_thrust_n * ((1 - model_factor) * u + model_factor * u * u);
}

double ThrustCurve::Normalized(double thrust_n) const {
  const double t = std::clamp(thrust_n / max_thrust_n, 0.0, 1.0);
  const double k = model_factor;
  if (k < 1e-12) return t;
  // k u^2 + (1 - k) u - t = 0, the positive root.
  return std::clamp((-(1 - k) + std::sqrt((1 - k) * (1 - k) + 4 * k * t)) / (2 * k), 0.0, 1.0);
}

}  // namespace fpr::control
