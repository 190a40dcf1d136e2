#include "fpr/sim/px4_vehicle.h"

#include <algorithm>
#include <cmath>

namespace fpr::sim {

Px4LikeVehicle::Px4LikeVehicle(const VehicleParams& params, double min_thrust_n, double max_thrust_n,
                               double thrust_model_factor)
    : p_(params),
      min_rotor_(min_thrust_n / 4),
      max_rotor_(max_thrust_n / 4),
      curve_{max_thrust_n, thrust_model_factor} {
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d r = RotorPosition(k);
    // Thrust along z_B at r: torque r x (0, 0, f) = (y f, -x f, 0), plus the drag.
    allocation_.col(k) << 1.0, r.y(), -r.x(), -RotorSpin(k) * p_.drag_coefficient;
  }
  mixer_ = allocation_.inverse();
}

Eigen::Vector3d Px4LikeVehicle::RotorPosition(int k) const {
  const double a = p_.arm_length / std::sqrt(2.0);
  static constexpr double kSigns[4][2] = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
  return {kSigns[k][0] * a, kSigns[k][1] * a, 0};
}

void Px4LikeVehicle::Reset() {
  integral_.setZero();
  started_ = false;
}

const Eigen::Vector4d& Px4LikeVehicle::Step(double dt, const VehicleCommand& command, const Eigen::Quaterniond& q_in,
                                            const Eigen::Vector3d& w) {
  // Attitude: the tilt error first (the shortest rotation taking the current
  // thrust axis to the desired one), then the yaw about the desired axis,
  // scaled by yaw_weight (PX4 AttitudeControl::update).
  const Eigen::Quaterniond q = q_in.normalized();
  Eigen::Quaterniond qd = command.q_OB.normalized();
  const Eigen::Vector3d e_z = q * Eigen::Vector3d::UnitZ(), e_z_d = qd * Eigen::Vector3d::UnitZ();
  const Eigen::Quaterniond qd_red = Eigen::Quaterniond::FromTwoVectors(e_z, e_z_d) * q;
  Eigen::Quaterniond q_mix = qd_red.conjugate() * qd;
  if (q_mix.w() < 0) q_mix.coeffs() = -q_mix.coeffs();
  const double w_mix = std::clamp(q_mix.w(), -1.0, 1.0), z_mix = std::clamp(q_mix.z(), -1.0, 1.0);
  qd = qd_red *
       Eigen::Quaterniond(std::cos(p_.yaw_weight * std::acos(w_mix)), 0, 0, std::sin(p_.yaw_weight * std::asin(z_mix)));
  Eigen::Quaterniond qe = q.conjugate() * qd;
  if (qe.w() < 0) qe.coeffs() = -qe.coeffs();
  const Eigen::Vector3d e = 2.0 * qe.vec();
  const double yaw_gain = p_.yaw_weight > 1e-6 ? p_.attitude_gain_yaw / p_.yaw_weight : 0.0;
  rate_sp_ =
      Eigen::Vector3d(p_.attitude_gain_roll_pitch * e.x(), p_.attitude_gain_roll_pitch * e.y(), yaw_gain * e.z());
  rate_sp_.x() = std::clamp(rate_sp_.x(), -p_.max_rate_roll_pitch, p_.max_rate_roll_pitch);
  rate_sp_.y() = std::clamp(rate_sp_.y(), -p_.max_rate_roll_pitch, p_.max_rate_roll_pitch);
  rate_sp_.z() = std::clamp(rate_sp_.z(), -p_.max_rate_yaw, p_.max_rate_yaw);

  // Rates: PID as angular acceleration, derivative on the measurement.
  const Eigen::Vector3d err = rate_sp_ - w;
  const Eigen::Vector3d w_dot = started_ && dt > 0 ? Eigen::Vector3d((w - last_w_) / dt) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d alpha =
      p_.rate_p.cwiseProduct(err) + p_.rate_i.cwiseProduct(integral_) - p_.rate_d.cwiseProduct(w_dot);
  const Eigen::Vector3d Iw = p_.inertia.cwiseProduct(w);
  const Eigen::Vector3d torque = p_.inertia.cwiseProduct(alpha) + w.cross(Iw);
  last_w_ = w;
  started_ = true;

  // Mixer with desaturation: the collective thrust gives way first.
  const double thrust = curve_.Newtons(command.thrust);
  Eigen::Vector4d wrench(thrust, torque.x(), torque.y(), torque.z());
  rotors_ = mixer_ * wrench;
  bool saturated = false;
  const double hi = rotors_.maxCoeff(), lo = rotors_.minCoeff();
  if (hi - lo > max_rotor_ - min_rotor_) {
    // Not even the torques fit: scale them down about the middle.
    const double mid = 0.5 * (max_rotor_ + min_rotor_);
    const double s = (max_rotor_ - min_rotor_) / (hi - lo);
    rotors_ = (rotors_.array() - 0.5 * (hi + lo)) * s + mid;
    saturated = true;
  } else if (hi > max_rotor_) {
    rotors_.array() -= hi - max_rotor_;
    saturated = true;
  } else if (lo < min_rotor_) {
    rotors_.array() += min_rotor_ - lo;
    saturated = true;
  }
  rotors_ = rotors_.cwiseMax(min_rotor_).cwiseMin(max_rotor_);
  if (saturated) {
    ++saturations_;
  } else {
    // Anti-windup: integrate only while the torques are delivered.
    integral_ += err * dt;
    integral_ = integral_.cwiseMax(-p_.rate_integral_limit).cwiseMin(p_.rate_integral_limit);
  }
  return rotors_;
}

}  // namespace fpr::sim
