// The operator's input chi_d (eq. 27: the platform's velocity in its flat
// frame H, its yaw rate, its roll and pitch, the leg angles) turned into the
// references q_d, nu_d, nudot_d of the impedance law (paper section 4.1).
// Each channel goes through a critically damped second-order low-pass filter,
// which gives the filtered value and its derivative; the velocity channels
// are integrated into the desired position and yaw. Time comes in as dt; no
// allocation after construction.
#pragma once

#include <Eigen/Core>

#include "fpr/control/reference.h"
#include "fpr/model/robot_model.h"

namespace fpr::control {

struct TeleopInput {
  Eigen::Vector3d v_H = Eigen::Vector3d::Zero();  // platform velocity in H, m/s
  double yaw_rate = 0;                            // rad/s
  double roll = 0, pitch = 0;                     // rad
  Eigen::VectorXd legs;                           // rad, n (empty: keep the current)
  // The desired interaction wrench on the platform (what the robot should
  // apply to the environment): force in W, moment in P.
  Eigen::Matrix<double, 6, 1> wrench_d = Eigen::Matrix<double, 6, 1>::Zero();
};

class TeleopReference {
 public:
  // cutoff_hz: the filters' natural frequency.
  TeleopReference(const model::RobotModel& model, double cutoff_hz = 1.0);

  // Starts at rest at q (the platform's yaw, roll, pitch and the legs taken from it).
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& q);
  // Advances the filters by dt with the operator's input held. Leg angles
  // asked outside the robot file's limits are clamped to them and counted
  // (legs_limited, limited_steps): the filters, critically damped, then keep
  // the desired legs inside.
  void Step(double dt, const TeleopInput& input);
  bool legs_limited() const { return legs_limited_; }  // at the last Step
  long limited_steps() const { return limited_steps_; }
  // q_d, nu_d, nudot_d, and tau_e_d's platform part (its leg part zero).
  void Fill(ControlReference& reference) const;

 private:
  // x'' = w^2 (u - x) - 2 w x' for each channel: [vx, vy, vz, yaw rate, roll,
  // pitch, legs..., desired wrench (6)].
  int n_;
  double w_;
  double leg_min_, leg_max_;
  bool legs_limited_ = false;
  long limited_steps_ = 0;
  Eigen::VectorXd x_, xd_, xdd_;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  double yaw_ = 0;
  Eigen::Vector3d w_prev_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_dot_ = Eigen::Vector3d::Zero();
  bool started_ = false;
};

// A simulated operator who watches the platform, as the paper's does, and
// adds to the scripted velocity command what keeps the platform at the
// position the script leads to: a PI on that position error (in H), limited
// in speed. On board nothing observes the position (its stiffness is zero in
// the decentralized controller); the operator closes that loop by eye.
struct OperatorModel {
  double gain = 1.0;           // 1/s
  double integral_gain = 0.3;  // 1/s^2
  double max_speed = 0.3;      // m/s, of the correction
  // false: the operator leaves the height to the script (experiment 2: the
  // contact's height is the board's, the force is commanded).
  bool correct_z = true;
};

class SimulatedOperator {
 public:
  explicit SimulatedOperator(const OperatorModel& model) : model_(model) {}
  // The velocity correction in H for the platform at p_W with yaw `yaw`,
  // the script's position p_target_W.
  Eigen::Vector3d Correction(double dt, const Eigen::Vector3d& p_target_W, const Eigen::Vector3d& p_W, double yaw);

 private:
  OperatorModel model_;
  Eigen::Vector3d integral_ = Eigen::Vector3d::Zero();
};

}  // namespace fpr::control
