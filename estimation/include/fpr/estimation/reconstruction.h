// Robot state reconstruction on board (paper section 3.3, eq. 22-26): what
// one quadrotor can know of the robot from its filtered X_PB, its own
// roll/pitch and body velocity, without any external localization. H is the
// platform's flat frame (the paper's F_Fp: z up, the platform's yaw), G_i the
// quadrotor's (F_Fi), as in docs/frames.md.
#pragma once

#include <Eigen/Core>

#include "fpr/common/pose.h"
#include "fpr/model/robot_description.h"
#include "fpr/model/robot_model.h"

namespace fpr::estimation {

// Eq. 22 as printed: theta = arccos(r_AB . p_PA / (|r_AB| |p_PA|)),
// r_AB = p_PB - p_PA. Equals the model's leg angle for the standard axis and
// theta in (0, pi).
double LegAngleEquation22(const Eigen::Vector3d& p_PA, const Eigen::Vector3d& p_PB);

// The model's leg angle for any revolute axis (docs/frames.md):
// theta = atan2(-r . (x0 x y), r . x0), r_AB projected on the leg's plane of
// motion first, so that an estimate slightly off that plane still gives the
// nearest angle.
double LegAngle(const model::JointDescription& joint, const Eigen::Vector3d& p_PB);

// Eq. 23-24: the platform's roll and pitch in its flat frame from the
// quadrotor's onboard roll and pitch (in G_i) and R_BP = R_PB^T:
// R_GP = Ry(pitch_B) Rx(roll_B) R_BP, roll_P = atan2(R_GP(3,2), R_GP(3,3)),
// pitch_P = -asin(R_GP(3,1)). Returns [roll_P, pitch_P].
Eigen::Vector2d PlatformRollPitch(double roll_B, double pitch_B, const Eigen::Matrix3d& R_PB);

// R_HP = Ry(pitch_P) Rx(roll_P).
Eigen::Matrix3d FlatFromPlatform(const Eigen::Vector2d& roll_pitch_P);

// Eq. 25: X_HB = X_HP X_PB with p_HP = 0.
Pose BodyInPlatformFlatFrame(const Eigen::Vector2d& roll_pitch_P, const Pose& X_PB);

// Eq. 26: v_WB_H = R_HB v_WB_B.
Eigen::Vector3d VelocityInPlatformFlatFrame(const Pose& X_HB, const Eigen::Vector3d& v_WB_B);

// The robot velocity by the FKM (eq. 6) in H: nu = [v_WP_H, w_WP_P, thetadot]
// from every quadrotor's v_WB_H (3n; the others' arrive through the
// information vector), at the configuration R_HP and leg angles `theta`.
// H differs from W by a yaw only, so eq. 6 holds in it unchanged. Owns its
// workspace: no allocation per call.
class FlatFrameVelocity {
 public:
  explicit FlatFrameVelocity(const model::RobotModel& model);
  model::FkmResult Compute(const Eigen::Matrix3d& R_HP, const Eigen::Ref<const Eigen::VectorXd>& theta,
                           const Eigen::Ref<const Eigen::VectorXd>& v_WB_H, Eigen::Ref<Eigen::VectorXd> nu);

 private:
  const model::RobotModel& model_;
  model::ModelWorkspace ws_;
  Eigen::VectorXd q_;
};

// ---- The velocity from the robot's own geometry (issue 30; docs/estimation.md).
// What a drone knows precisely is its motion relative to the platform: p_PB
// and, on its leg's circle about A, v_PB_P = thetadot (y x r_AB). Its world
// velocity v_WB_H drifts. The rigid platform links them:
//   v_WB_H = v_WP_H + R_HP (w_WP_P x p_PB + v_PB_P).                       (*)
// Eq. 6 solves (*) of all n drones for [v_WP_H, w_WP_P, thetadot]: for n = 3,
// 9 equations in 9 unknowns, so each drone's velocity error goes whole into
// the platform's rotation rate and the leg rates. Taking the leg rates from
// the relative motion instead leaves 6 unknowns for 3n equations.

// The leg's rate from B's velocity relative to P: its component along the
// circle's tangent y x r_AB, divided by |y x r_AB|^2 (what is off the circle,
// the filter's noise, is dropped). Independent of any world velocity.
double LegRate(const model::JointDescription& joint, const Eigen::Vector3d& p_PB, const Eigen::Vector3d& v_PB_P);

// (*) solved for v_WP_H: one drone's estimate of the platform's velocity
// given the platform's angular velocity. Its error is the drone's velocity
// error: the differences between drones' estimates are the differences of
// their errors; the part common to all is observable by no drone.
Eigen::Vector3d PlatformVelocityFromDrone(const Eigen::Matrix3d& R_HP, const Eigen::Vector3d& w_WP_P,
                                          const Eigen::Vector3d& p_PB, const Eigen::Vector3d& v_PB_P,
                                          const Eigen::Vector3d& v_WB_H);

// (*) of every drone in least squares for the platform's twist
// [v_WP_H, w_WP_P], the leg rates given: J is eq. 6's at the configuration
// in H (ModelWorkspace::J after ComputeKinematics with the platform at H's
// origin: 3n x (6 + n)), v_WB_H the 3n velocities, thetadot the n leg rates;
// u = v_WB_H - J_theta thetadot = J_P [v_WP_H; w_WP_P]. An error common to
// every drone's velocity goes to v_WP_H alone, never to w_WP_P. Returns
// false (twist untouched) when the drones' positions do not fix the rotation
// (fewer than 3, or collinear: the smallest eigenvalue of J_P^T J_P below
// 1e-9 of its largest). Fixed-size normal equations, drone by drone: no
// allocation (DroneAgent flies it with velocity_from_geometry).
bool PlatformTwistGivenLegRates(const Eigen::Ref<const Eigen::MatrixXd>& J,
                                const Eigen::Ref<const Eigen::VectorXd>& v_WB_H,
                                const Eigen::Ref<const Eigen::VectorXd>& thetadot, Eigen::Matrix<double, 6, 1>& twist);

}  // namespace fpr::estimation
