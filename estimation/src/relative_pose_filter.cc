#include "fpr/estimation/relative_pose_filter.h"

#include <cmath>

namespace fpr::estimation {

namespace {

using Matrix7d = Eigen::Matrix<double, 7, 7>;
using Matrix12d = Eigen::Matrix<double, 12, 12>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// d(q) for R = R_hat exp([dtheta]x): q = q_hat (x) [1, dtheta / 2], so
// dq = G dtheta with G = 1/2 [-v^T; w I + [v]x] (q_hat = [w, v]).
Eigen::Matrix<double, 4, 3> QuaternionFromTangent(const Eigen::Quaterniond& q) {
  Eigen::Matrix<double, 4, 3> G;
  G.row(0) = -0.5 * q.vec().transpose();
  G.bottomRows<3>() = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + Skew(q.vec()));
  return G;
}

// Its left inverse on unit quaternions: dtheta = 2 Im(q_hat^* (x) dq) =
// 2 [-v, w I - [v]x] dq.
Eigen::Matrix<double, 3, 4> TangentFromQuaternion(const Eigen::Quaterniond& q) {
  Eigen::Matrix<double, 3, 4> T;
  T.col(0) = -2.0 * q.vec();
  T.rightCols<3>() = 2.0 * (q.w() * Eigen::Matrix3d::Identity() - Skew(q.vec()));
  return T;
}

Eigen::Matrix<double, 7, 6> PaperFromTangent(const Eigen::Quaterniond& q) {
  Eigen::Matrix<double, 7, 6> T = Eigen::Matrix<double, 7, 6>::Zero();
  T.topLeftCorner<3, 3>().setIdentity();
  T.bottomRightCorner<4, 3>() = QuaternionFromTangent(q);
  return T;
}

// Eq. 20: Omega(w) = 1/2 [0, -w^T; w, -[w]x], so that q (x) [0, w] = 2 Omega(w) q.
Eigen::Matrix4d Omega(const Eigen::Vector3d& w) {
  Eigen::Matrix4d O;
  O(0, 0) = 0;
  O.block<1, 3>(0, 1) = -w.transpose();
  O.block<3, 1>(1, 0) = w;
  O.bottomRightCorner<3, 3>() = -Skew(w);
  return 0.5 * O;
}

// t t^T for the unit tangent t of B's circle about the leg joint at p (the
// only direction a rigid leg moves B in); the identity where B is on the axis.
Eigen::Matrix3d TangentProjector(const model::JointDescription& joint, const Eigen::Vector3d& p) {
  const Eigen::Vector3d t = joint.axis_P.cross(p - joint.p_PA);
  if (!(t.norm() > 1e-6)) return Eigen::Matrix3d::Identity();
  return t.normalized() * t.normalized().transpose();
}

bool AllFinite(const RelativePose& m) { return m.X_PB.matrix().allFinite() && m.covariance.allFinite(); }

}  // namespace

ErrorStateTransition ErrorStateMotion(Eigen::Vector3d& p, Eigen::Quaterniond& q, Eigen::Vector3d& v,
                                      const Eigen::Vector3d& bias, const Eigen::Vector3d& w, double dt,
                                      const model::JointDescription* joint) {
  ErrorStateTransition J;
  const Eigen::Vector3d phi = (w - bias) * dt;
  const Eigen::Quaterniond dq = QuaternionExp(phi);
  J.J_dtheta1_dtheta0 = dq.toRotationMatrix().transpose();
  J.J_dtheta1_dbias0 = -dt * SO3RightJacobian(phi);
  q = (q * dq).normalized();
  const Eigen::Vector3d r = joint ? Eigen::Vector3d(p - joint->p_PA) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d a = joint ? joint->axis_P.normalized() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d r_perp = r - a.dot(r) * a;
  const double rho2 = r_perp.squaredNorm();
  if (!joint || rho2 < 1e-6) {  // no joint, or B on its axis (no circle): a straight line
    J.J_dp1_dv0 = dt * Eigen::Matrix3d::Identity();
    p += v * dt;
    return J;
  }
  // omega = a . (r x v) / rho^2, so that
  // d omega = [(v x a) - 2 omega r_perp] . dr / rho^2 + (a x r) . dv / rho^2;
  // d(Q x) for an extra angle d omega dt about a is dt d omega (a x Q x).
  const double omega = a.dot(r.cross(v)) / rho2;
  const Eigen::Matrix3d Q = Eigen::AngleAxisd(omega * dt, a).toRotationMatrix();
  const Eigen::Vector3d g_r = (v.cross(a) - 2 * omega * r_perp) / rho2, g_v = a.cross(r) / rho2;
  const Eigen::Vector3d Qr = Q * r, Qv = Q * v;
  const Eigen::Vector3d dp_domega = dt * a.cross(Qr), dv_domega = dt * a.cross(Qv);
  J.J_dp1_dp0 = Q + dp_domega * g_r.transpose();
  J.J_dp1_dv0 = dp_domega * g_v.transpose();
  J.J_dv1_dp0 = dv_domega * g_r.transpose();
  J.J_dv1_dv0 = Q + dv_domega * g_v.transpose();
  p = joint->p_PA + Qr;
  v = Qv;
  return J;
}

Eigen::Matrix<double, 12, 12> ErrorStateTransition::Dense() const {
  Eigen::Matrix<double, 12, 12> F = Eigen::Matrix<double, 12, 12>::Identity();
  F.block<3, 3>(0, 0) = J_dp1_dp0;
  F.block<3, 3>(0, 9) = J_dp1_dv0;
  F.block<3, 3>(9, 0) = J_dv1_dp0;
  F.block<3, 3>(9, 9) = J_dv1_dv0;
  F.block<3, 3>(3, 3) = J_dtheta1_dtheta0;
  F.block<3, 3>(3, 6) = J_dtheta1_dbias0;
  return F;
}

Eigen::Matrix<double, 6, 1> VisionResidual(const Pose& X_PB_measured, const Eigen::Vector3d& p_PB,
                                           const Eigen::Quaterniond& q_PB) {
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = X_PB_measured.translation() - p_PB;
  r.tail<3>() = QuaternionLog(q_PB.conjugate() * Eigen::Quaterniond(X_PB_measured.linear()).normalized());
  return r;
}

Matrix6d VisionResidualJacobian(const Eigen::Matrix<double, 6, 1>& r) {
  Matrix6d J = Matrix6d::Zero();
  J.topLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();
  J.bottomRightCorner<3, 3>() = -SO3LeftJacobianInverse(r.tail<3>());
  return J;
}

Eigen::Matrix4d PaperTransition(const Eigen::Vector3d& w, double dt) {
  return Eigen::Matrix4d::Identity() + Omega(w) * dt;
}

const char* ToString(FilterStatus status) {
  switch (status) {
    case FilterStatus::kUninitialized:
      return "uninitialized";
    case FilterStatus::kTracking:
      return "tracking";
    case FilterStatus::kLost:
      return "lost";
  }
  return "?";
}

const char* ToString(FilterForm form) { return form == FilterForm::kPaper ? "paper" : "error_state"; }

RelativePoseFilter::RelativePoseFilter(const RelativePoseFilterConfig& config)
    : config_(config),
      velocity_(config.form == FilterForm::kErrorState && config.estimate_velocity && config.leg_joint) {}

const RelativePoseFilter::GyroRecord& RelativePoseFilter::Record(int age) const {
  return history_[static_cast<std::size_t>((history_head_ - age + kHistory) % kHistory)];
}
RelativePoseFilter::GyroRecord& RelativePoseFilter::Record(int age) {
  return history_[static_cast<std::size_t>((history_head_ - age + kHistory) % kHistory)];
}

void RelativePoseFilter::Predict(State& s, const Eigen::Vector3d& w, TimeNs t_to) const {
  const double dt = SecondsFromNs(t_to - s.t_ns);
  if (dt <= 0) return;
  s.t_ns = t_to;
  const double qp = config_.position_random_walk * config_.position_random_walk * dt;
  const double qr = config_.rotation_random_walk * config_.rotation_random_walk * dt;
  if (config_.form == FilterForm::kPaper) {
    // Eq. 18: q_k = q_k-1 + 1/2 q_k-1 (x) [0, w] Ts; eq. 19: F = I + Omega(w) Ts.
    const Eigen::Matrix4d F = PaperTransition(w, dt);
    Eigen::Vector4d q(s.q.w(), s.q.x(), s.q.y(), s.q.z());
    q = F * q;
    s.q = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
    auto P = s.P.topLeftCorner<7, 7>();
    Matrix7d Fx = Matrix7d::Identity();
    Fx.bottomRightCorner<4, 4>() = F;
    Matrix7d Q = Matrix7d::Zero();
    Q.topLeftCorner<3, 3>().diagonal().setConstant(qp);
    Q.bottomRightCorner<4, 4>().diagonal().setConstant(0.25 * qr);  // dq = dtheta / 2
    P = (Fx * P * Fx.transpose() + Q).eval();
    return;
  }
  // Error state: the motion on the leg's circle and its Jacobian J_dx1_dx0
  // (ErrorStateMotion). Without the velocity state v stays zero and its
  // covariance block too: the v columns of J then act on zeros.
  const bool vel = velocity_;
  const ErrorStateTransition J = ErrorStateMotion(s.p, s.q, s.v, s.bias, w, dt, vel ? &*config_.leg_joint : nullptr);
  // J is identity but for these blocks: P' = J P J^T by blocks costs a third
  // of the dense 12x12 product (measured in bench/).
  const Eigen::Matrix3d& Fr = J.J_dtheta1_dtheta0;
  const Eigen::Matrix3d Fb = config_.estimate_gyro_bias ? J.J_dtheta1_dbias0 : Eigen::Matrix3d::Zero();
  // Rows: dp' = Jpp dp + Jpv dv; dtheta' = Fr dtheta + Fb dbias; dv' = Jvp dp + Jvv dv.
  Eigen::Matrix<double, 3, 12> Fp = J.J_dp1_dp0 * s.P.middleRows<3>(0) + J.J_dp1_dv0 * s.P.middleRows<3>(9);
  Eigen::Matrix<double, 3, 12> Fv = J.J_dv1_dp0 * s.P.middleRows<3>(0) + J.J_dv1_dv0 * s.P.middleRows<3>(9);
  Eigen::Matrix<double, 3, 12> Ft = Fr * s.P.middleRows<3>(3) + Fb * s.P.middleRows<3>(6);
  s.P.middleRows<3>(0) = Fp;
  s.P.middleRows<3>(3) = Ft;
  s.P.middleRows<3>(9) = Fv;
  // Columns likewise (P is symmetric).
  Eigen::Matrix<double, 12, 3> Cp =
      s.P.middleCols<3>(0) * J.J_dp1_dp0.transpose() + s.P.middleCols<3>(9) * J.J_dp1_dv0.transpose();
  Eigen::Matrix<double, 12, 3> Cv =
      s.P.middleCols<3>(0) * J.J_dv1_dp0.transpose() + s.P.middleCols<3>(9) * J.J_dv1_dv0.transpose();
  Eigen::Matrix<double, 12, 3> Ct = s.P.middleCols<3>(3) * Fr.transpose() + s.P.middleCols<3>(6) * Fb.transpose();
  s.P.middleCols<3>(0) = Cp;
  s.P.middleCols<3>(3) = Ct;
  s.P.middleCols<3>(9) = Cv;
  if (vel) {
    // Continuous white acceleration: Q = qa [dt^3/3 I, dt^2/2 I; dt^2/2 I, dt I].
    const double qa = config_.velocity_random_walk * config_.velocity_random_walk;
    const double pw = config_.velocity_position_random_walk;
    // The acceleration noise acts along the tangent of B's circle about the leg joint.
    const Eigen::Matrix3d A = TangentProjector(*config_.leg_joint, s.p);
    s.P.block<3, 3>(0, 0) += qa * dt * dt * dt / 3 * A;
    s.P.block<3, 3>(0, 0).diagonal().array() += pw * pw * dt;
    s.P.block<3, 3>(0, 9) += qa * dt * dt / 2 * A;
    s.P.block<3, 3>(9, 0) += qa * dt * dt / 2 * A;
    s.P.block<3, 3>(9, 9) += qa * dt * A;
  } else {
    s.P.block<3, 3>(0, 0).diagonal().array() += qp;
  }
  s.P.block<3, 3>(3, 3).diagonal().array() += qr;
  if (config_.estimate_gyro_bias) {
    s.P.block<3, 3>(6, 6).diagonal().array() += config_.gyro_bias_random_walk * config_.gyro_bias_random_walk * dt;
  }
}

Matrix6d RelativePoseFilter::Covariance6(const State& s) const {
  if (config_.form == FilterForm::kErrorState) return s.P.topLeftCorner<6, 6>();
  Eigen::Matrix<double, 6, 7> T = Eigen::Matrix<double, 6, 7>::Zero();
  T.topLeftCorner<3, 3>().setIdentity();
  T.bottomRightCorner<3, 4>() = TangentFromQuaternion(s.q);
  return T * s.P.topLeftCorner<7, 7>() * T.transpose();
}

Matrix6d RelativePoseFilter::MeasurementCovariance(const RelativePose& m) const {
  Matrix6d R = m.covariance;
  const double sp = config_.measurement_position_sigma, sr = config_.measurement_rotation_sigma;
  R.topLeftCorner<3, 3>().diagonal().array() += sp * sp;
  R.bottomRightCorner<3, 3>().diagonal().array() += sr * sr;
  return R;
}

void RelativePoseFilter::ResetTo(State& s, TimeNs t_ns, const RelativePose& m) const {
  s.t_ns = t_ns;
  s.p = m.X_PB.translation();
  s.q = Eigen::Quaterniond(m.X_PB.linear()).normalized();
  const Matrix6d R = MeasurementCovariance(m);
  s.P.setZero();
  if (config_.form == FilterForm::kPaper) {
    const Eigen::Matrix<double, 7, 6> T = PaperFromTangent(s.q);
    s.P.topLeftCorner<7, 7>() = T * R * T.transpose();
    // The norm direction of q, which the tangent does not reach.
    s.P.block<4, 4>(3, 3).diagonal().array() += 1e-12;
  } else {
    s.P.topLeftCorner<6, 6>() = R;
    if (config_.estimate_gyro_bias) {
      s.P.block<3, 3>(6, 6).diagonal().setConstant(config_.initial_gyro_bias_sigma * config_.initial_gyro_bias_sigma);
    }
    if (velocity_) {
      // A rigid leg moves B along the tangent of its circle only.
      const double sv = config_.initial_velocity_sigma;
      s.P.block<3, 3>(9, 9) = sv * sv * TangentProjector(*config_.leg_joint, s.p);
    }
  }
  s.bias.setZero();
  s.v.setZero();
}

bool RelativePoseFilter::Update(State& s, const RelativePose& m, MeasurementOutcome& outcome) {
  const Eigen::Quaterniond q_m = Eigen::Quaterniond(m.X_PB.linear()).normalized();
  const Vector6d r = VisionResidual(m.X_PB, s.p, s.q);  // rotation in B, right perturbation
  // The paper's rule: more than 10 cm or 10 degrees from the prediction.
  if (r.head<3>().norm() > config_.outlier_position_m || r.tail<3>().norm() > config_.outlier_rotation_rad) {
    outcome = MeasurementOutcome::kRejectedOutlier;
    return false;
  }
  const Matrix6d R = MeasurementCovariance(m);
  // Innovation gate, on the 6-D tangent for both forms: H = -J_r_dx.
  const Matrix6d H6 = -VisionResidualJacobian(r);
  const Matrix6d S6 = H6 * Covariance6(s) * H6.transpose() + R;
  const Eigen::LDLT<Matrix6d> S6_ldlt(S6);
  last_nis_ = S6_ldlt.info() == Eigen::Success ? r.dot(S6_ldlt.solve(r)) : std::numeric_limits<double>::infinity();
  if (!(last_nis_ <= config_.gate_chi2)) {
    outcome = MeasurementOutcome::kRejectedGate;
    return false;
  }
  if (config_.form == FilterForm::kPaper) {
    // Eq. 21: z = x, H = I (7x7); the measured quaternion on the state's
    // hemisphere so that z - x is small.
    Eigen::Matrix<double, 7, 1> x, z;
    x << s.p, s.q.w(), s.q.x(), s.q.y(), s.q.z();
    const double sign = s.q.dot(q_m) < 0 ? -1.0 : 1.0;
    z << m.X_PB.translation(), sign * q_m.w(), sign * q_m.x(), sign * q_m.y(), sign * q_m.z();
    const Eigen::Matrix<double, 7, 6> T = PaperFromTangent(s.q);
    Matrix7d R7 = T * R * T.transpose();
    R7.bottomRightCorner<4, 4>().diagonal().array() += 1e-12;
    const auto P = s.P.topLeftCorner<7, 7>();
    const Matrix7d S = P + R7;
    const Matrix7d K = S.ldlt().solve(Matrix7d(P)).transpose();  // P S^-1 (both symmetric)
    x += K * (z - x);
    const Matrix7d IK = Matrix7d::Identity() - K;
    const Matrix7d P_new = IK * P * IK.transpose() + K * R7 * K.transpose();
    s.P.topLeftCorner<7, 7>() = P_new;
    s.p = x.head<3>();
    s.q = Eigen::Quaterniond(x(3), x(4), x(5), x(6)).normalized();
  } else {
    // H = [H6 0]: K = P H^T S^-1, dx = K r, injected; Joseph form.
    const Eigen::Matrix<double, 12, 6> PHt = s.P.leftCols<6>() * H6.transpose();
    const Eigen::Matrix<double, 12, 6> K = S6_ldlt.solve(PHt.transpose()).transpose();
    const Eigen::Matrix<double, 12, 1> dx = K * r;
    s.p += dx.head<3>();
    s.q = (s.q * QuaternionExp(dx.segment<3>(3))).normalized();
    if (config_.estimate_gyro_bias) s.bias += dx.segment<3>(6);
    if (velocity_) s.v += dx.segment<3>(9);
    Matrix12d IKH = Matrix12d::Identity();
    IKH.leftCols<6>() -= K * H6;
    s.P = (IKH * s.P * IKH.transpose() + K * R * K.transpose()).eval();
  }
  s.P = (0.5 * (s.P + s.P.transpose())).eval();
  outcome = MeasurementOutcome::kAccepted;
  return true;
}

void RelativePoseFilter::AddGyro(TimeNs t_ns, const Eigen::Vector3d& w_WB_B) {
  if (!w_WB_B.allFinite() || w_WB_B.norm() > config_.max_gyro_rad_s) {
    ++counters_.rejected_invalid;
    return;
  }
  if (any_gyro_ && t_ns <= last_gyro_t_) {
    ++counters_.dropped_out_of_order;
    return;
  }
  ++counters_.gyro_samples;
  // The paper's hypothesis: the platform does not rotate, so w_PB_B = w_WB_B.
  if (initialized_) Predict(state_, w_WB_B, t_ns);
  history_head_ = (history_head_ + 1) % kHistory;
  if (history_size_ < kHistory) ++history_size_;
  GyroRecord& rec = Record(0);
  rec.t_ns = t_ns;
  rec.w = w_WB_B;
  rec.after = state_;
  last_gyro_t_ = t_ns;
  last_gyro_ = w_WB_B;
  any_gyro_ = true;
}

MeasurementOutcome RelativePoseFilter::AddMeasurement(TimeNs t_ns, const RelativePose& m) {
  ++counters_.measurements;
  const auto done = [&](MeasurementOutcome o) {
    switch (o) {
      case MeasurementOutcome::kAccepted:
      case MeasurementOutcome::kInitialized:
      case MeasurementOutcome::kReacquired:
        ++counters_.accepted;
        break;
      case MeasurementOutcome::kRejectedOutlier:
        ++counters_.rejected_outliers;
        break;
      case MeasurementOutcome::kRejectedGate:
        ++counters_.rejected_gate;
        break;
      case MeasurementOutcome::kRejectedInvalid:
        ++counters_.rejected_invalid;
        break;
      case MeasurementOutcome::kDroppedOutOfOrder:
        ++counters_.dropped_out_of_order;
        break;
      case MeasurementOutcome::kDroppedTooOld:
        ++counters_.dropped_too_old;
        break;
      case MeasurementOutcome::kPendingReacquisition:
        break;
    }
    return o;
  };
  const Eigen::Vector3d d = m.covariance.diagonal().head<3>();
  if (!AllFinite(m) || m.X_PB.translation().norm() > config_.max_distance_m ||
      (m.covariance.diagonal().array() <= 0).any() || !(d.array() < 1e6).all()) {
    return done(MeasurementOutcome::kRejectedInvalid);
  }
  if (initialized_ && t_ns <= last_accepted_t_) return done(MeasurementOutcome::kDroppedOutOfOrder);
  if (any_gyro_ && SecondsFromNs(last_gyro_t_ - t_ns) > config_.max_measurement_age_s) {
    return done(MeasurementOutcome::kDroppedTooOld);
  }

  State s;
  int newer = 0;  // records after t_ns, to re-apply
  Eigen::Vector3d w_at;
  if (!StateBefore(t_ns, s, newer, w_at)) return done(MeasurementOutcome::kDroppedTooOld);

  MeasurementOutcome outcome = MeasurementOutcome::kAccepted;
  bool reset = false;
  if (!initialized_) {
    outcome = MeasurementOutcome::kInitialized;
    reset = true;
  } else if (Status(t_ns) == FilterStatus::kLost) {
    // Re-acquisition: two consecutive measurements that agree with each other.
    const bool agree =
        has_candidate_ && SecondsFromNs(t_ns - candidate_t_) < config_.lost_after_s &&
        (m.X_PB.translation() - candidate_.X_PB.translation()).norm() <= config_.outlier_position_m &&
        RotationAngleBetween(Eigen::Quaterniond(m.X_PB.linear()), Eigen::Quaterniond(candidate_.X_PB.linear())) <=
            config_.outlier_rotation_rad;
    if (!agree) {
      has_candidate_ = true;
      candidate_t_ = t_ns;
      candidate_ = m;
      return done(MeasurementOutcome::kPendingReacquisition);
    }
    outcome = MeasurementOutcome::kReacquired;
    ++counters_.reacquisitions;
    reset = true;
  }
  if (reset) {
    ResetTo(s, t_ns, m);
  } else {
    Predict(s, w_at, t_ns);
    if (!Update(s, m, outcome)) return done(outcome);
  }
  last_posterior_ = EstimateOf(s, t_ns, FilterStatus::kTracking);
  // Re-apply the gyro samples that came after the exposure.
  for (int age = newer - 1; age >= 0; --age) {
    GyroRecord& rec = Record(age);
    Predict(s, rec.w, rec.t_ns);
    rec.after = s;
  }
  state_ = s;
  initialized_ = true;
  last_accepted_t_ = t_ns;
  has_candidate_ = false;
  return done(outcome);
}

bool RelativePoseFilter::StateBefore(TimeNs t_ns, State& s, int& newer, Eigen::Vector3d& w_at) const {
  newer = 0;
  if (!any_gyro_ || t_ns >= last_gyro_t_) {  // no gyro sample after t_ns
    s = state_;
  } else {
    while (newer < history_size_ && Record(newer).t_ns > t_ns) ++newer;
    if (newer == history_size_) return false;
    s = Record(newer).after;
  }
  // Up to t_ns, the rate of the newest sample at or before it is held, as it
  // would have been had the measurement arrived in time (the next sample then
  // covers the rest of its interval): the result does not depend on how late
  // the frame is delivered.
  w_at = (any_gyro_ && newer < history_size_) ? Record(newer).w : last_gyro_;
  return true;
}

std::optional<Pose> RelativePoseFilter::PredictionAt(TimeNs t_ns) const {
  if (!initialized_) return std::nullopt;
  State s;
  int newer = 0;
  Eigen::Vector3d w_at;
  if (!StateBefore(t_ns, s, newer, w_at)) return std::nullopt;
  Predict(s, w_at, t_ns);
  return PoseFromPositionQuaternion(s.p, s.q);
}

FilterStatus RelativePoseFilter::Status(TimeNs t_ns) const {
  if (!initialized_) return FilterStatus::kUninitialized;
  return SecondsFromNs(t_ns - last_accepted_t_) > config_.lost_after_s ? FilterStatus::kLost : FilterStatus::kTracking;
}

FilterEstimate RelativePoseFilter::Estimate(TimeNs t_ns) const {
  if (!initialized_) {
    FilterEstimate e;
    e.t_ns = t_ns;
    e.status = FilterStatus::kUninitialized;
    return e;
  }
  State s = state_;
  Predict(s, last_gyro_, t_ns);  // holds the last rate past the newest sample
  return EstimateOf(s, t_ns, Status(t_ns));
}

FilterEstimate RelativePoseFilter::EstimateOf(const State& s, TimeNs t_ns, FilterStatus status) const {
  FilterEstimate e;
  e.t_ns = t_ns;
  e.status = status;
  e.X_PB = PoseFromPositionQuaternion(s.p, s.q);
  e.covariance = Covariance6(s);
  e.gyro_bias = s.bias;
  e.v_PB_P = s.v;
  return e;
}

}  // namespace fpr::estimation
