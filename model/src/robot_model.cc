#include "fpr/model/robot_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fpr::model {

namespace {

using Mat77 = Eigen::Matrix<double, 7, 7>;

// Every body of leg i moves with the platform's 6 velocities and theta_i only, so
// its Jacobians are stored compressed over the columns [v_WP_W, w_WP_P, thetadot_i].
// Translational Jacobians all read Jv = [I_3 | K] with K 3x4, and their time
// derivatives [0 | K_dot]; rotational ones [0 | W] and [0 | W_dot]. Only the
// 3x4 parts are formed.
using Mat34 = Eigen::Matrix<double, 3, 4>;

// Translational Jacobian of the point at distance d along leg i (its centre of
// mass, or B_i for d = l) and its time derivative. With u = p_PA + d x_L the
// point's position in P:
//   p = p_WP + R u,  pdot = v - R [u]x w - d R z_L thetadot        (dx_L/dtheta = -z_L)
//   K = [-R [u]x | -d R z_L]
//   K_dot = [-R [w]x [u]x - R [udot]x | -d R ([w]x z_L + x_L thetadot)]
// with Rdot = R [w]x (w in P) and dz_L/dtheta = x_L.
void LegPointJacobians(const Eigen::Matrix3d& R, const Eigen::Vector3d& w, double thetadot, const Eigen::Vector3d& p_PA,
                       const Eigen::Vector3d& x_L, const Eigen::Vector3d& z_L, double d, Mat34& K, Mat34& K_dot) {
  const Eigen::Vector3d u = p_PA + d * x_L;
  const Eigen::Vector3d udot = (-d * thetadot) * z_L;
  K.leftCols<3>().noalias() = -R * Skew(u);
  K.col(3).noalias() = (-d) * (R * z_L);
  K_dot.leftCols<3>().noalias() = -R * (Skew(w) * Skew(u) + Skew(udot));
  K_dot.col(3).noalias() = (-d) * (R * (w.cross(z_L) + thetadot * x_L));
}

// Adds the contribution of one point mass m with Jv = [I | K], Jv_dot = [0 | K_dot]
// to the compressed 7x7 blocks: M += m Jv^T Jv, C += m Jv^T Jv_dot, g += m g0 Jv^T e_z.
void AddPointMass(double m, const Mat34& K, const Mat34& K_dot, Mat77& Mb, Mat77& Cb, Eigen::Matrix<double, 7, 1>& gb) {
  Mb.topLeftCorner<3, 3>().diagonal().array() += m;
  Mb.topRightCorner<3, 4>() += m * K;
  Mb.bottomLeftCorner<4, 3>() += m * K.transpose();
  Mb.bottomRightCorner<4, 4>().noalias() += m * (K.transpose() * K);
  Cb.topRightCorner<3, 4>() += m * K_dot;
  Cb.bottomRightCorner<4, 4>().noalias() += m * (K.transpose() * K_dot);
  gb(2) += m * kGravity;
  gb.tail<4>() += (m * kGravity) * K.row(2).transpose();
}

// Christoffel-consistent rotational Coriolis term of one rigid body (Echeandia
// and Wensing 2021): B(w) w = w x (I w) with B skew-symmetric,
//   B = 1/2 ([w]x I + I [w]x - [I w]x).
Eigen::Matrix3d RotationalCoriolis(const Eigen::Matrix3d& I, const Eigen::Vector3d& w) {
  const Eigen::Matrix3d W = Skew(w);
  return 0.5 * (W * I + I * W - Skew(I * w));
}

// Adds a compressed 7x7 block of leg i into the full (6+n) x (6+n) matrix.
template <typename Dst>
void ScatterLegBlock(const Mat77& B, int leg, Eigen::Matrix<double, 6, 6>& base, Dst& full) {
  const int k = 6 + leg;
  base += B.topLeftCorner<6, 6>();
  full.col(k).template head<6>() += B.col(6).head<6>();
  full.row(k).template head<6>() += B.row(6).head<6>();
  full(k, k) += B(6, 6);
}

}  // namespace

double SmallestEigenvalueOfTridiagonal(const Eigen::Ref<const Eigen::VectorXd>& diagonal,
                                       const Eigen::Ref<const Eigen::VectorXd>& sub_diagonal) {
  const Eigen::Index n = diagonal.size();
  // Gershgorin lower bound, and the smallest diagonal entry as an upper bound
  // (Rayleigh quotient of a unit vector).
  double lo = diagonal(0) - (n > 1 ? std::abs(sub_diagonal(0)) : 0.0);
  double hi = diagonal(0);
  double scale = std::abs(diagonal(0));
  for (Eigen::Index k = 1; k < n; ++k) {
    const double radius = std::abs(sub_diagonal(k - 1)) + (k + 1 < n ? std::abs(sub_diagonal(k)) : 0.0);
    lo = std::min(lo, diagonal(k) - radius);
    hi = std::min(hi, diagonal(k));
    scale = std::max(scale, std::abs(diagonal(k)) + radius);
  }
  // Number of eigenvalues below x: negative pivots of the LDL^T factorization
  // of T - x I (Sylvester's law of inertia).
  const double tiny = std::numeric_limits<double>::min();
  auto count_below = [&](double x) {
    int count = 0;
    double d = 1.0;
    for (Eigen::Index k = 0; k < n; ++k) {
      const double b2 = k > 0 ? sub_diagonal(k - 1) * sub_diagonal(k - 1) : 0.0;
      d = diagonal(k) - x - b2 / d;
      if (d == 0.0) d = -tiny;  // treat an exact zero pivot as just below
      if (d < 0.0) ++count;
    }
    return count;
  };
  // Coarse bisection, then Newton on det(T - x I) from the left end. Left of
  // the smallest eigenvalue every pivot is positive and Newton's iterates rise
  // monotonically to it without overshooting (all roots are real), converging
  // quadratically; the bisection only keeps the first steps short.
  const double tolerance = 1e-15 * std::max(scale, tiny);
  for (int it = 0; it < 100 && hi - lo > 1e-2 * scale; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (count_below(mid) >= 1) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  double x = lo;
  for (int it = 0; it < 50; ++it) {
    // d_k = a_k - x - b_k^2 / d_(k-1) and its derivative in x; det = prod d_k,
    // so f'/f = sum d_k' / d_k and the Newton step is -f/f' = -1 / sum.
    double d = 1.0;
    double d_prime = 0.0;
    double log_derivative = 0.0;
    bool positive = true;
    for (Eigen::Index k = 0; k < n; ++k) {
      const double b2 = k > 0 ? sub_diagonal(k - 1) * sub_diagonal(k - 1) : 0.0;
      const double d_new = diagonal(k) - x - b2 / d;
      d_prime = -1.0 + b2 * d_prime / (d * d);
      d = d_new;
      if (!(d > 0.0)) {
        positive = false;
        break;
      }
      log_derivative += d_prime / d;
    }
    if (!positive) break;  // reached the eigenvalue to rounding
    const double step = -1.0 / log_derivative;
    if (!(step > 0.0)) break;
    x = std::min(x + step, hi);
    if (step < tolerance) break;
  }
  return x;
}

Eigen::Quaterniond PlatformQuaternion(const Eigen::Ref<const Eigen::VectorXd>& q) {
  return Eigen::Quaterniond(q(3), q(4), q(5), q(6)).normalized();
}

ModelWorkspace::ModelWorkspace(const RobotModel& model)
    : p_WB(3 * model.num_legs()),
      J(3 * model.num_legs(), model.nv()),
      M(model.nv(), model.nv()),
      C(model.nv(), model.nv()),
      g(model.nv()),
      JtJ(model.nv(), model.nv()),
      tridiagonal(model.nv()),
      tri_diagonal(model.nv()),
      tri_sub_diagonal(model.nv() - 1),
      llt(model.nv()),
      Jtv(model.nv()),
      svd(3 * model.num_legs(), model.nv(), Eigen::ComputeThinU | Eigen::ComputeThinV),
      utv(model.nv()) {
  JtJ.setZero();
  Jtv.setZero();
  p_WB.setZero();
  J.setZero();
  M.setZero();
  C.setZero();
  g.setZero();
  utv.setZero();
}

RobotModel::RobotModel(RobotDescription description)
    : description_(std::move(description)), n_(description_.num_legs()) {
  legs_.reserve(static_cast<std::size_t>(n_));
  for (const JointDescription& j : description_.joints) {
    Leg leg;
    leg.p_PA = j.p_PA;
    leg.y = j.axis_P.normalized();
    leg.x0 = LegZeroDirection(j);
    leg.z0 = leg.x0.cross(leg.y);
    legs_.push_back(leg);
  }
}

Eigen::Matrix3d RobotModel::LegRotation(int leg, double theta) const {
  const Leg& L = legs_[static_cast<std::size_t>(leg)];
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  // R_PL(theta) = [x0 y z0] * Ry(theta): positive theta turns x down, away from z0.
  Eigen::Matrix3d R;
  R.col(0) = c * L.x0 - s * L.z0;
  R.col(1) = L.y;
  R.col(2) = s * L.x0 + c * L.z0;
  return R;
}

Pose RobotModel::LegPose(const Eigen::Ref<const Eigen::VectorXd>& q, int leg) const {
  const Eigen::Matrix3d R_WP = PlatformQuaternion(q).toRotationMatrix();
  Pose X_WL = Pose::Identity();
  X_WL.linear() = R_WP * LegRotation(leg, q(7 + leg));
  X_WL.translation() = q.head<3>() + R_WP * legs_[static_cast<std::size_t>(leg)].p_PA;
  return X_WL;
}

void RobotModel::ComputeIgm(const Eigen::Ref<const Eigen::VectorXd>& q, ModelWorkspace& ws) const {
  const Eigen::Matrix3d R = PlatformQuaternion(q).toRotationMatrix();
  const Eigen::Vector3d p = q.head<3>();
  const double l = description_.leg_length;
  for (int i = 0; i < n_; ++i) {
    const Leg& L = legs_[static_cast<std::size_t>(i)];
    const double th = q(7 + i);
    const Eigen::Vector3d x_L = std::cos(th) * L.x0 - std::sin(th) * L.z0;
    ws.p_WB.segment<3>(3 * i).noalias() = p + R * (L.p_PA + l * x_L);
  }
}

void RobotModel::ComputeKinematics(const Eigen::Ref<const Eigen::VectorXd>& q, ModelWorkspace& ws) const {
  const Eigen::Matrix3d R = PlatformQuaternion(q).toRotationMatrix();
  const Eigen::Vector3d p = q.head<3>();
  const double l = description_.leg_length;
  ws.J.setZero();
  for (int i = 0; i < n_; ++i) {
    const Leg& L = legs_[static_cast<std::size_t>(i)];
    const double th = q(7 + i);
    const double c = std::cos(th);
    const double s = std::sin(th);
    const Eigen::Vector3d x_L = c * L.x0 - s * L.z0;
    const Eigen::Vector3d z_L = s * L.x0 + c * L.z0;
    const Eigen::Vector3d u = L.p_PA + l * x_L;  // B_i in P
    const Eigen::Vector3d Ru = R * u;
    ws.p_WB.segment<3>(3 * i) = p + Ru;
    // Eq. (4), row block i: v_WB_i = v_WP_W + R (w x u) - l R z_L thetadot_i,
    // and R (w x u) = -[R u]x R w, so the w block is -R [u]x = -[R u]x R.
    ws.J.block<3, 3>(3 * i, 0).setIdentity();
    ws.J.block<3, 3>(3 * i, 3).noalias() = -Skew(Ru) * R;
    ws.J.block<3, 1>(3 * i, 6 + i).noalias() = (-l) * (R * z_L);
  }
}

FkmResult RobotModel::ComputeFkm(const Eigen::Ref<const Eigen::VectorXd>& v_WB, ModelWorkspace& ws,
                                 Eigen::Ref<Eigen::VectorXd> nu) const {
  const double margin = description_.singularity_margin;
  FkmResult result;
  // sigma_min(J)^2 = lambda_min(J^T J). Eigen computes all eigenvalues or none;
  // we need one, so: Householder tridiagonalization (Eigen), then Sturm-sequence
  // bisection for the smallest eigenvalue only (SmallestEigenvalueOfTridiagonal).
  // lazyProduct: Eigen's coefficient-based kernel, which beats its blocked GEMM
  // at these sizes (bench/model_bench.cc).
  ws.JtJ.noalias() = ws.J.transpose().lazyProduct(ws.J);
  ws.tridiagonal.compute(ws.JtJ);
  ws.tri_diagonal = ws.tridiagonal.diagonal();
  ws.tri_sub_diagonal = ws.tridiagonal.subDiagonal();
  const double lambda_min = SmallestEigenvalueOfTridiagonal(ws.tri_diagonal, ws.tri_sub_diagonal);
  result.sigma_min = std::sqrt(std::max(lambda_min, 0.0));

  // Margins far below sqrt(machine epsilon) * |J| would not be resolved by the
  // eigenvalue route; the SVD below then decides.
  if (result.sigma_min >= margin && result.sigma_min > 1e-6) {
    ws.llt.compute(ws.JtJ);
    if (ws.llt.info() == Eigen::Success) {
      ws.Jtv.noalias() = ws.J.transpose() * v_WB;
      nu = ws.Jtv;
      ws.llt.solveInPlace(nu);
      result.status = FkmResult::Status::kOk;
      return result;
    }
  }

  // At or near a singularity (rare; not on the fast path): the SVD gives an
  // accurate sigma_min and the truncated pseudo-inverse, eq. (6) with the
  // directions below the margin dropped.
  ws.svd.compute(ws.J);
  const Eigen::VectorXd& sigma = ws.svd.singularValues();  // descending
  result.sigma_min = sigma(sigma.size() - 1);
  result.status =
      (result.sigma_min >= margin && result.sigma_min > 0.0) ? FkmResult::Status::kOk : FkmResult::Status::kSingular;
  ws.utv.noalias() = ws.svd.matrixU().transpose() * v_WB;
  for (Eigen::Index k = 0; k < sigma.size(); ++k) {
    ws.utv(k) = (sigma(k) >= margin && sigma(k) > 0.0) ? ws.utv(k) / sigma(k) : 0.0;
  }
  nu.noalias() = ws.svd.matrixV() * ws.utv;
  return result;
}

void RobotModel::ComputeDynamics(const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Eigen::VectorXd>& nu, ModelWorkspace& ws) const {
  const Eigen::Matrix3d R = PlatformQuaternion(q).toRotationMatrix();
  const Eigen::Vector3d w = nu.segment<3>(3);
  const RobotDescription& d = description_;

  ws.M.setZero();
  ws.C.setZero();
  ws.g.setZero();
  Eigen::Matrix<double, 6, 6> M_base = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> C_base = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g_base = Eigen::Matrix<double, 6, 1>::Zero();

  // Platform: a rigid body with its centre of mass at P, so translation and
  // rotation decouple: T = 1/2 m |v|^2 + 1/2 w^T I w.
  M_base.topLeftCorner<3, 3>().diagonal().setConstant(d.platform_mass);
  M_base.bottomRightCorner<3, 3>() = d.platform_inertia_P;
  C_base.bottomRightCorner<3, 3>() = RotationalCoriolis(d.platform_inertia_P, w);
  g_base(2) = d.platform_mass * kGravity;

  Mat34 K;
  Mat34 K_dot;
  Mat34 W;
  Mat34 W_dot;
  Mat77 Mb;
  Mat77 Cb;
  Eigen::Matrix<double, 7, 1> gb;
  const Eigen::Matrix3d& Ic = d.leg_inertia_L;
  const Eigen::Matrix3d Sy = Skew(Eigen::Vector3d::UnitY());
  for (int i = 0; i < n_; ++i) {
    const Leg& L = legs_[static_cast<std::size_t>(i)];
    const double th = q(7 + i);
    const double thd = nu(6 + i);
    const double c = std::cos(th);
    const double s = std::sin(th);
    const Eigen::Vector3d x_L = c * L.x0 - s * L.z0;
    const Eigen::Vector3d z_L = s * L.x0 + c * L.z0;
    Eigen::Matrix3d R_LP;  // R_PL^T
    R_LP << x_L.transpose(), L.y.transpose(), z_L.transpose();
    Mb.setZero();
    Cb.setZero();
    gb.setZero();

    // Leg: rigid body about its own centre of mass, T = 1/2 m |v_c|^2 + 1/2 w_L^T I_c w_L,
    // with w_L = R_PL^T w + thetadot e_y (in L): W = [R_PL^T | e_y] and
    // W_dot = [-thetadot [e_y]x R_PL^T | 0] since d/dt R_PL = R_PL [e_y]x thetadot.
    LegPointJacobians(R, w, thd, L.p_PA, x_L, z_L, d.leg_com_distance, K, K_dot);
    AddPointMass(d.leg_mass, K, K_dot, Mb, Cb, gb);
    W.leftCols<3>() = R_LP;
    W.col(3) = Eigen::Vector3d::UnitY();
    W_dot.leftCols<3>().noalias() = -thd * (Sy * R_LP);
    W_dot.col(3).setZero();
    const Eigen::Vector3d w_L = R_LP * w + thd * Eigen::Vector3d::UnitY();
    const Mat34 IcW = Ic * W;
    Mb.bottomRightCorner<4, 4>().noalias() += W.transpose() * IcW;
    Cb.bottomRightCorner<4, 4>().noalias() += W.transpose() * (Ic * W_dot + RotationalCoriolis(Ic, w_L) * W);

    // Quadrotor i: a point mass at B_i (d = l). T = 1/2 m |v_B|^2, so
    // M = m Jv^T Jv and C = m Jv^T Jv_dot (then Mdot - 2C = m (Jv_dot^T Jv - Jv^T Jv_dot)).
    LegPointJacobians(R, w, thd, L.p_PA, x_L, z_L, d.leg_length, K, K_dot);
    AddPointMass(d.quadrotor_mass[static_cast<std::size_t>(i)], K, K_dot, Mb, Cb, gb);

    ScatterLegBlock(Mb, i, M_base, ws.M);
    ScatterLegBlock(Cb, i, C_base, ws.C);
    g_base += gb.head<6>();
    ws.g(6 + i) += gb(6);
  }
  ws.M.topLeftCorner<6, 6>() = M_base;
  ws.C.topLeftCorner<6, 6>() = C_base;
  ws.g.head<6>() = g_base;
}

void RobotModel::ActuationWrench(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& f,
                                 Eigen::Ref<Eigen::VectorXd> tau) {
  tau.noalias() = J.transpose() * f;
}

Eigen::VectorXd RobotModel::NominalConfiguration(const Pose& X_WP) const {
  Eigen::VectorXd q(nq());
  const PositionQuaternion pq = ToPositionQuaternion(X_WP);
  q.head<3>() = pq.p;
  q.segment<4>(3) << pq.q.w(), pq.q.x(), pq.q.y(), pq.q.z();
  for (int i = 0; i < n_; ++i) q(7 + i) = description_.nominal_leg_angles[static_cast<std::size_t>(i)];
  return q;
}

void RobotModel::Integrate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& nu,
                           double dt, Eigen::Ref<Eigen::VectorXd> q_out) const {
  const Eigen::Quaterniond q_WP = PlatformQuaternion(q) * QuaternionExp(nu.segment<3>(3) * dt);
  const Eigen::Vector3d p = q.head<3>() + nu.head<3>() * dt;
  for (int i = 0; i < n_; ++i) q_out(7 + i) = q(7 + i) + nu(6 + i) * dt;
  q_out.head<3>() = p;
  q_out.segment<4>(3) << q_WP.w(), q_WP.x(), q_WP.y(), q_WP.z();
}

double RobotModel::KineticEnergy(const Eigen::Ref<const Eigen::VectorXd>& nu, const ModelWorkspace& ws) {
  // lazyProduct: evaluated coefficient by coefficient inside the dot, no temporary.
  return 0.5 * nu.dot(ws.M.lazyProduct(nu));
}

}  // namespace fpr::model
