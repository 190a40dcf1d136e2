// Impedance control with wrench tracking (paper section 2.3, eq. 10-12; Liu
// et al. 2022). The desired behaviour
//   M_d (nudot_d - nudot) + B_d (nu_d - nu) + K_d eps_q(q_d, q) = eps_tau,   (10)
//   eps_tau = -tau_e_hat - tau_e_d,
// gives the auxiliary acceleration
//   u = nudot_d + M_d^-1 (B_d (nu_d - nu) + K_d eps_q - eps_tau)           (11)
// and, through the dynamics (7), the stacked thrust forces
//   f = [J^T]^+ (M u + C nu + g - tau_e_hat).                              (12)
//
// Sign convention (docs/control.md): tau_e is the wrench the environment
// applies to the robot, tau_e_d the one the robot should apply to the
// environment, so eps_tau vanishes when pushing with the desired wrench.
//
// The law does not know where its inputs come from: ground truth in the
// centralized controller, each drone's estimates in the decentralized one.
// No allocation after construction.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "fpr/model/robot_model.h"

namespace fpr::control {

// Diagonals of M_d, B_d, K_d by group. Defaults: the authors' values
// (docs/control.md). A zero stiffness makes that coordinate
// velocity-level (no pose feedback): the decentralized controller does so
// for the platform's position and yaw, which no drone observes.
struct ImpedanceGains {
  Eigen::Vector3d position_mass = Eigen::Vector3d::Constant(5);
  Eigen::Vector3d position_damping = Eigen::Vector3d::Constant(10);
  Eigen::Vector3d position_stiffness = Eigen::Vector3d::Constant(25);
  Eigen::Vector3d orientation_mass = Eigen::Vector3d::Constant(8);
  Eigen::Vector3d orientation_damping = Eigen::Vector3d::Constant(25);
  Eigen::Vector3d orientation_stiffness = Eigen::Vector3d::Constant(25);
  double leg_mass = 5, leg_damping = 20, leg_stiffness = 15;
};

// eps_q(q_d, q) (6 + n), "desired minus current" on every coordinate:
//   position     p_d - p (W, as v_WP_W),
//   orientation  log(R_WP^T R_WPd) (in P, as w_WP_P): the rotation vector
//                taking R_WP to R_WPd, on SO(3), so that it is defined for
//                every pair of attitudes (up to the angle pi),
//   legs         theta_d - theta.
// For small errors this is the q_d - q of Liu, Erskine, Chriette and Fantoni
// (2021), whose rotation part the paper leaves implicit. docs/control.md.
void PoseError(const Eigen::Ref<const Eigen::VectorXd>& q_d, const Eigen::Ref<const Eigen::VectorXd>& q,
               Eigen::Ref<Eigen::VectorXd> eps_q);

enum class ControlStatus { kOk, kSingular };

class ImpedanceController {
 public:
  ImpedanceController(const model::RobotModel& model, const ImpedanceGains& gains);

  // Eq. 10-12 at the state (q, nu) with ws holding its kinematics and
  // dynamics (ComputeKinematics, ComputeDynamics). nu_d and nudot_d have their
  // angular part in the desired platform frame P_d; they are rotated into P.
  // The result is in thrust_forces() (3n, stacked f_i in W). kSingular when
  // J^T J cannot be factored (then the forces are those of the last step).
  ControlStatus Compute(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& nu,
                        const model::ModelWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& q_d,
                        const Eigen::Ref<const Eigen::VectorXd>& nu_d, const Eigen::Ref<const Eigen::VectorXd>& nudot_d,
                        const Eigen::Ref<const Eigen::VectorXd>& tau_e_hat,
                        const Eigen::Ref<const Eigen::VectorXd>& tau_e_d);

  const Eigen::VectorXd& thrust_forces() const { return f_; }
  const Eigen::VectorXd& pose_error() const { return eps_q_; }
  const Eigen::VectorXd& acceleration() const { return u_; }  // u of eq. 11
  const Eigen::VectorXd& wrench() const { return w_; }        // M u + C nu + g - tau_e_hat

 private:
  int n_;
  Eigen::VectorXd m_, b_, k_;  // diagonals of M_d, B_d, K_d
  Eigen::VectorXd eps_q_, nu_d_, nudot_d_, u_, w_, f_, y_;
  Eigen::MatrixXd JtJ_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace fpr::control
