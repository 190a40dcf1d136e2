#include "fpr/estimation/relative_pose_filter.h"

#include <cmath>

namespace fpr::estimation {

namespace {

using Matrix7d = Eigen::Matrix<double, 7, 7>;
using Matrix12d = Eigen::Matrix<double, 12, 12>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

double Seconds(TimeNs dt) { return static_cast<double>(dt) * 1e-9; }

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

bool AllFinite(const RelativePose& m) { return m.X_PB.matrix().allFinite() && m.covariance.allFinite(); }

}  // namespace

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
  const double dt = Seconds(t_to - s.t_ns);
  if (dt <= 0) return;
  s.t_ns = t_to;
  const double qp = config_.position_random_walk * config_.position_random_walk * dt;
  const double qr = config_.rotation_random_walk * config_.rotation_random_walk * dt;
  if (config_.form == FilterForm::kPaper) {
    // Eq. 18: q_k = q_k-1 + 1/2 q_k-1 (x) [0, w] Ts; eq. 19: F = I + Omega(w) Ts.
    const Eigen::Matrix4d F = Eigen::Matrix4d::Identity() + Omega(w) * dt;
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
  // Error state: R <- R exp([w - b]x dt); dtheta' = exp(-[w - b]x dt) dtheta - dt dbias;
  // p <- p + v dt; dp' = dp + dt dv.
  const Eigen::Vector3d phi = (w - s.bias) * dt;
  const Eigen::Quaterniond dq = QuaternionExp(phi);
  s.q = (s.q * dq).normalized();
  const bool vel = velocity_;
  if (vel) s.p += s.v * dt;
  // F is identity but for these blocks: P' = F P F^T by blocks costs a third
  // of the dense 12x12 product (measured in bench/).
  const Eigen::Matrix3d Fr = dq.toRotationMatrix().transpose();
  const double bdt = config_.estimate_gyro_bias ? -dt : 0.0, vdt = vel ? dt : 0.0;
  // Rows: dp' = dp + vdt dv; dtheta' = Fr dtheta + bdt dbias.
  Eigen::Matrix<double, 3, 12> Fp = s.P.middleRows<3>(0) + vdt * s.P.middleRows<3>(9);
  Eigen::Matrix<double, 3, 12> Ft = Fr * s.P.middleRows<3>(3) + bdt * s.P.middleRows<3>(6);
  s.P.middleRows<3>(0) = Fp;
  s.P.middleRows<3>(3) = Ft;
  // Columns likewise (P is symmetric).
  Eigen::Matrix<double, 12, 3> Cp = s.P.middleCols<3>(0) + vdt * s.P.middleCols<3>(9);
  Eigen::Matrix<double, 12, 3> Ct = s.P.middleCols<3>(3) * Fr.transpose() + bdt * s.P.middleCols<3>(6);
  s.P.middleCols<3>(0) = Cp;
  s.P.middleCols<3>(3) = Ct;
  if (vel) {
    // Continuous white acceleration: Q = qa [dt^3/3 I, dt^2/2 I; dt^2/2 I, dt I].
    const double qa = config_.velocity_random_walk * config_.velocity_random_walk;
    const double pw = config_.velocity_position_random_walk;
    // The acceleration noise acts along the tangent of B's circle about the leg joint.
    Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
    const Eigen::Vector3d t = config_.leg_joint->axis_P.cross(s.p - config_.leg_joint->p_PA);
    if (t.norm() > 1e-6) A = t.normalized() * t.normalized().transpose();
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
      s.P.block<3, 3>(9, 9).diagonal().setConstant(config_.initial_velocity_sigma * config_.initial_velocity_sigma);
    }
  }
  s.bias.setZero();
  s.v.setZero();
}

bool RelativePoseFilter::Update(State& s, const RelativePose& m, MeasurementOutcome& outcome) const {
  const Eigen::Quaterniond q_m = Eigen::Quaterniond(m.X_PB.linear()).normalized();
  Vector6d r;
  r.head<3>() = m.X_PB.translation() - s.p;
  r.tail<3>() = QuaternionLog(s.q.conjugate() * q_m);  // in B, right perturbation
  // The paper's rule: more than 10 cm or 10 degrees from the prediction.
  if (r.head<3>().norm() > config_.outlier_position_m || r.tail<3>().norm() > config_.outlier_rotation_rad) {
    outcome = MeasurementOutcome::kRejectedOutlier;
    return false;
  }
  const Matrix6d R = MeasurementCovariance(m);
  // Innovation gate, on the 6-D tangent for both forms.
  const Matrix6d S6 = Covariance6(s) + R;
  const Eigen::LDLT<Matrix6d> S6_ldlt(S6);
  if (S6_ldlt.info() != Eigen::Success || !(r.dot(S6_ldlt.solve(r)) <= config_.gate_chi2)) {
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
    // H = [I6 0]: K = P H^T S^-1, dx = K r, injected; Joseph form.
    const Eigen::Matrix<double, 12, 6> PHt = s.P.leftCols<6>();
    const Eigen::Matrix<double, 12, 6> K = S6_ldlt.solve(PHt.transpose()).transpose();
    const Eigen::Matrix<double, 12, 1> dx = K * r;
    s.p += dx.head<3>();
    s.q = (s.q * QuaternionExp(dx.segment<3>(3))).normalized();
    if (config_.estimate_gyro_bias) s.bias += dx.segment<3>(6);
    if (velocity_) s.v += dx.segment<3>(9);
    Matrix12d IKH = Matrix12d::Identity();
    IKH.leftCols<6>() -= K;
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
  if (any_gyro_ && Seconds(last_gyro_t_ - t_ns) > config_.max_measurement_age_s) {
    return done(MeasurementOutcome::kDroppedTooOld);
  }

  // The state just before t_ns, and how many newer gyro records follow it.
  State s;
  int newer = 0;                             // records after t_ns, to re-apply
  if (!any_gyro_ || t_ns >= last_gyro_t_) {  // no gyro sample after the exposure
    s = state_;
  } else {
    while (newer < history_size_ && Record(newer).t_ns > t_ns) ++newer;
    if (newer == history_size_) return done(MeasurementOutcome::kDroppedTooOld);
    s = Record(newer).after;
  }
  // Up to t_ns, the rate of the newest sample at or before it is held, as it
  // would have been had the measurement arrived in time (the next sample then
  // covers the rest of its interval): the result does not depend on how late
  // the frame is delivered.
  const Eigen::Vector3d w_at = (any_gyro_ && newer < history_size_) ? Record(newer).w : last_gyro_;

  MeasurementOutcome outcome = MeasurementOutcome::kAccepted;
  bool reset = false;
  if (!initialized_) {
    outcome = MeasurementOutcome::kInitialized;
    reset = true;
  } else if (Status(t_ns) == FilterStatus::kLost) {
    // Re-acquisition: two consecutive measurements that agree with each other.
    const bool agree =
        has_candidate_ && Seconds(t_ns - candidate_t_) < config_.lost_after_s &&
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

FilterStatus RelativePoseFilter::Status(TimeNs t_ns) const {
  if (!initialized_) return FilterStatus::kUninitialized;
  return Seconds(t_ns - last_accepted_t_) > config_.lost_after_s ? FilterStatus::kLost : FilterStatus::kTracking;
}

FilterEstimate RelativePoseFilter::Estimate(TimeNs t_ns) const {
  FilterEstimate e;
  e.t_ns = t_ns;
  e.status = Status(t_ns);
  if (!initialized_) return e;
  State s = state_;
  Predict(s, last_gyro_, t_ns);  // holds the last rate past the newest sample
  e.X_PB = PoseFromPositionQuaternion(s.p, s.q);
  e.covariance = Covariance6(s);
  e.gyro_bias = s.bias;
  e.v_PB_P = s.v;
  return e;
}

}  // namespace fpr::estimation
