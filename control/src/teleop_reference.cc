#include "fpr/control/teleop_reference.h"

#include <algorithm>
#include <cmath>

#include "fpr/common/pose.h"

namespace fpr::control {

namespace {

// Body angular velocity (in P) of the ZYX attitude (roll, pitch, yaw) for the
// Euler rates.
Eigen::Vector3d BodyRate(double roll, double pitch, double roll_rate, double pitch_rate, double yaw_rate) {
  const double sr = std::sin(roll), cr = std::cos(roll), sp = std::sin(pitch), cp = std::cos(pitch);
  return {roll_rate - yaw_rate * sp, pitch_rate * cr + yaw_rate * sr * cp, -pitch_rate * sr + yaw_rate * cr * cp};
}

}  // namespace

TeleopReference::TeleopReference(const model::RobotModel& model, double cutoff_hz)
    : n_(model.num_legs()),
      w_(2 * M_PI * cutoff_hz),
      leg_min_(model.description().leg_angle_min),
      leg_max_(model.description().leg_angle_max),
      x_(Eigen::VectorXd::Zero(12 + n_)),
      xd_(Eigen::VectorXd::Zero(12 + n_)),
      xdd_(Eigen::VectorXd::Zero(12 + n_)) {}

void TeleopReference::Reset(const Eigen::Ref<const Eigen::VectorXd>& q) {
  const Eigen::Vector3d rpy = RollPitchYawFromRotation(model::PlatformQuaternion(q).toRotationMatrix());
  p_ = q.head<3>();
  yaw_ = rpy.z();
  x_.setZero();
  x_(4) = rpy.x();
  x_(5) = rpy.y();
  x_.segment(6, n_) = q.tail(n_);
  xd_.setZero();
  xdd_.setZero();
  w_prev_.setZero();
  w_dot_.setZero();
  started_ = false;
}

void TeleopReference::Step(double dt, const TeleopInput& in) {
  // Semi-implicit Euler on each filter (stable for w dt < 2; at 50 Hz and
  // 1 Hz, w dt = 0.13).
  legs_limited_ = false;
  for (int k = 0; k < 12 + n_; ++k) {
    double u;
    if (k < 3) {
      u = in.v_H(k);
    } else if (k == 3) {
      u = in.yaw_rate;
    } else if (k == 4) {
      u = in.roll;
    } else if (k == 5) {
      u = in.pitch;
    } else if (k < 6 + n_) {
      u = in.legs.size() == n_ ? in.legs(k - 6) : x_(k);
      if (u < leg_min_ || u > leg_max_) {
        legs_limited_ = true;
        u = std::clamp(u, leg_min_, leg_max_);
      }
    } else {
      u = in.wrench_d(k - 6 - n_);
    }
    xdd_(k) = w_ * w_ * (u - x_(k)) - 2 * w_ * xd_(k);
    xd_(k) += xdd_(k) * dt;
    x_(k) += xd_(k) * dt;
  }
  // Position and yaw: the filtered velocities integrated, H turned by the yaw.
  const Eigen::Matrix3d R_WH = Eigen::AngleAxisd(yaw_, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p_ += R_WH * x_.head<3>() * dt;
  yaw_ = std::remainder(yaw_ + x_(3) * dt, 2 * M_PI);
  const Eigen::Vector3d w = BodyRate(x_(4), x_(5), xd_(4), xd_(5), x_(3));
  w_dot_ = started_ && dt > 0 ? Eigen::Vector3d((w - w_prev_) / dt) : Eigen::Vector3d::Zero();
  w_prev_ = w;
  started_ = true;
  if (legs_limited_) ++limited_steps_;
}

void TeleopReference::Fill(ControlReference& r) const {
  const Eigen::Quaterniond q_WP(RotationFromRollPitchYaw(Eigen::Vector3d(x_(4), x_(5), yaw_)));
  r.q_d.head<3>() = p_;
  r.q_d.segment<4>(3) << q_WP.w(), q_WP.x(), q_WP.y(), q_WP.z();
  r.q_d.tail(n_) = x_.segment(6, n_);
  const Eigen::Matrix3d R_WH = Eigen::AngleAxisd(yaw_, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  r.nu_d.head<3>() = R_WH * x_.head<3>();
  r.nu_d.segment<3>(3) = BodyRate(x_(4), x_(5), xd_(4), xd_(5), x_(3));
  r.nu_d.tail(n_) = xd_.segment(6, n_);
  // d/dt (R_WH v_H) = R_WH (v_H' + yaw_rate e_z x v_H).
  r.nudot_d.head<3>() = R_WH * (xd_.head<3>() + x_(3) * Eigen::Vector3d::UnitZ().cross(x_.head<3>()));
  r.nudot_d.segment<3>(3) = w_dot_;
  r.nudot_d.tail(n_) = xdd_.segment(6, n_);
  r.tau_e_d.head<6>() = x_.tail<6>();
  r.tau_e_d.tail(n_).setZero();
}

Eigen::Vector3d SimulatedOperator::Correction(double dt, const Eigen::Vector3d& p_target_W, const Eigen::Vector3d& p_W,
                                              double yaw) {
  const Eigen::Matrix3d R_HW = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Vector3d e = R_HW * (p_target_W - p_W);
  if (!model_.correct_z) e.z() = 0;
  integral_ += e * dt;
  Eigen::Vector3d v = model_.gain * e + model_.integral_gain * integral_;
  if (v.norm() > model_.max_speed) {
    v *= model_.max_speed / v.norm();
    integral_ -= e * dt;  // no wind-up while limited
  }
  return v;
}

}  // namespace fpr::control
