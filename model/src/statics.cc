#include "fpr/model/statics.h"

#include <Eigen/SVD>
#include <cmath>

namespace fpr::model {

StaticThrusts ComputeStaticThrusts(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q) {
  ModelWorkspace ws(model);
  model.ComputeKinematics(q, ws);
  const Eigen::VectorXd nu = Eigen::VectorXd::Zero(model.nv());
  model.ComputeDynamics(q, nu, ws);
  const Eigen::MatrixXd Jt = ws.J.transpose();
  StaticThrusts out;
  // Minimum-norm least-squares solution of J^T f = g.
  out.f = Jt.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(ws.g);
  out.residual = (Jt * out.f - ws.g).norm();
  const int n = model.num_legs();
  out.magnitude.resize(n);
  out.tilt.resize(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d fi = out.f.segment<3>(3 * i);
    out.magnitude(i) = fi.norm();
    out.tilt(i) = std::atan2(fi.head<2>().norm(), fi.z());
  }
  return out;
}

}  // namespace fpr::model
