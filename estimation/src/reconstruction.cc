#include "fpr/estimation/reconstruction.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace fpr::estimation {

double LegAngleEquation22(const Eigen::Vector3d& p_PA, const Eigen::Vector3d& p_PB) {
  const Eigen::Vector3d r_AB = p_PB - p_PA;
  const double c = r_AB.dot(p_PA) / (r_AB.norm() * p_PA.norm());
  return std::acos(std::clamp(c, -1.0, 1.0));
}

double LegAngle(const model::JointDescription& joint, const Eigen::Vector3d& p_PB) {
  const Eigen::Vector3d x0 = model::LegZeroDirection(joint);
  const Eigen::Vector3d y = joint.axis_P.normalized();
  const Eigen::Vector3d r = p_PB - joint.p_PA;
  return std::atan2(-r.dot(x0.cross(y)), r.dot(x0));
}

Eigen::Vector2d PlatformRollPitch(double roll_B, double pitch_B, const Eigen::Matrix3d& R_PB) {
  const Eigen::Matrix3d R_GB =
      (Eigen::AngleAxisd(pitch_B, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(roll_B, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Matrix3d R_GP = R_GB * R_PB.transpose();  // eq. 23
  // Eq. 24 (1-based indices in the paper).
  return {std::atan2(R_GP(2, 1), R_GP(2, 2)), -std::asin(std::clamp(R_GP(2, 0), -1.0, 1.0))};
}

Eigen::Matrix3d FlatFromPlatform(const Eigen::Vector2d& rp) {
  return (Eigen::AngleAxisd(rp.y(), Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(rp.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Pose BodyInPlatformFlatFrame(const Eigen::Vector2d& roll_pitch_P, const Pose& X_PB) {
  Pose X_HP = Pose::Identity();
  X_HP.linear() = FlatFromPlatform(roll_pitch_P);
  return Compose(X_HP, X_PB);  // eq. 25
}

Eigen::Vector3d VelocityInPlatformFlatFrame(const Pose& X_HB, const Eigen::Vector3d& v_WB_B) {
  return X_HB.linear() * v_WB_B;  // eq. 26
}

double LegRate(const model::JointDescription& joint, const Eigen::Vector3d& p_PB, const Eigen::Vector3d& v_PB_P) {
  // d r_AB / d theta = y x r_AB for the model's angle (LegAngle): r rotates
  // about the axis y as theta grows.
  const Eigen::Vector3d tangent = joint.axis_P.normalized().cross(p_PB - joint.p_PA);
  const double t2 = tangent.squaredNorm();
  return t2 > 0 ? tangent.dot(v_PB_P) / t2 : 0.0;
}

Eigen::Vector3d PlatformVelocityFromDrone(const Eigen::Matrix3d& R_HP, const Eigen::Vector3d& w_WP_P,
                                          const Eigen::Vector3d& p_PB, const Eigen::Vector3d& v_PB_P,
                                          const Eigen::Vector3d& v_WB_H) {
  return v_WB_H - R_HP * (w_WP_P.cross(p_PB) + v_PB_P);
}

bool PlatformTwistGivenLegRates(const Eigen::Ref<const Eigen::MatrixXd>& J,
                                const Eigen::Ref<const Eigen::VectorXd>& v_WB_H,
                                const Eigen::Ref<const Eigen::VectorXd>& thetadot, Eigen::Matrix<double, 6, 1>& twist) {
  // Drone i's rows: u_i = v_i - J_theta,i thetadot = J_P,i [v; w], with
  // J_P,i = [I, -R_HP [p_PB]x] (docs/estimation.md).
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  const Eigen::Index n = thetadot.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Matrix<double, 3, 6> G = J.block<3, 6>(3 * i, 0);
    Eigen::Vector3d u = v_WB_H.segment<3>(3 * i);
    u.noalias() -= J.middleRows<3>(3 * i).rightCols(n) * thetadot;
    A.noalias() += G.transpose() * G;
    b.noalias() += G.transpose() * u;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(A, Eigen::EigenvaluesOnly);
  if (n < 3 || !(eig.eigenvalues()(0) > 1e-9 * eig.eigenvalues()(5))) return false;
  twist = A.ldlt().solve(b);
  return true;
}

FlatFrameVelocity::FlatFrameVelocity(const model::RobotModel& model)
    : model_(model), ws_(model), q_(Eigen::VectorXd::Zero(model.nq())) {}

model::FkmResult FlatFrameVelocity::Compute(const Eigen::Matrix3d& R_HP, const Eigen::Ref<const Eigen::VectorXd>& theta,
                                            const Eigen::Ref<const Eigen::VectorXd>& v_WB_H,
                                            Eigen::Ref<Eigen::VectorXd> nu) {
  const Eigen::Quaterniond q_HP(R_HP);
  q_.head<3>().setZero();
  q_.segment<4>(3) << q_HP.w(), q_HP.x(), q_HP.y(), q_HP.z();
  q_.tail(model_.num_legs()) = theta;
  model_.ComputeKinematics(q_, ws_);
  return model_.ComputeFkm(v_WB_H, ws_, nu);
}

}  // namespace fpr::estimation
