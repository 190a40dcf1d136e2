#include "fpr/estimation/relative_pose_measurement.h"

namespace fpr::estimation {

RelativePose RelativePoseFromMarker(const Pose& X_CM, const Matrix6d& covariance_CM, const Pose& X_BC,
                                    const Pose& X_PM) {
  RelativePose out;
  // Eq. 14: X_PB = X_PM X_MC X_CB (the paper's ^iT_p is its inverse, eq. 15).
  const Pose X_MC = Inverse(X_CM);
  const Pose X_MB = Compose(X_MC, Inverse(X_BC));
  out.X_PB = Compose(X_PM, X_MB);
  // With R_MC = exp(-[w]x) R_MC_hat and p_CM = p_hat + v:
  //   p_MB = R_MC (p_CB - p_CM) ~ p_MB_hat + [p_MB_hat]x w - R_MC_hat v,
  //   R_PB = R_PM exp(-[w]x) R_MC_hat R_CB = R_PB_hat exp(-[R_BM w]x),
  // so dp = R_PM ([p_MB]x w - R_MC v) and dtheta = -R_BM w.
  const Eigen::Matrix3d R_PM = X_PM.linear();
  const Eigen::Matrix3d R_MC = X_MC.linear();
  const Eigen::Matrix3d R_BM = X_MB.linear().transpose();
  Matrix6d J = Matrix6d::Zero();  // [dp; dtheta] = J [w; v]
  J.block<3, 3>(0, 0) = R_PM * Skew(X_MB.translation());
  J.block<3, 3>(0, 3) = -R_PM * R_MC;
  J.block<3, 3>(3, 0) = -R_BM;
  out.covariance = J * covariance_CM * J.transpose();
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
  return out;
}

}  // namespace fpr::estimation
