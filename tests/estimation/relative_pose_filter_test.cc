// Both forms of the relative-pose filter (eq. 16-21 and the error-state
// form) on seeded synthetic flights: a body
// oscillating as under an attitude loop, its leg drifting, gyro at 250 Hz,
// vision at 20 Hz delivered 50 ms after exposure.
#include "fpr/estimation/relative_pose_filter.h"

#include <gtest/gtest.h>

#include "fpr/estimation/consistency.h"

#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

namespace fpr::estimation {
namespace {

constexpr double kPi = std::numbers::pi;

// [dp (P), dtheta (B)] of `X` against `X_ref`.
Eigen::Matrix<double, 6, 1> ErrorOf(const Pose& X, const Pose& X_ref) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = X.translation() - X_ref.translation();
  e.tail<3>() = QuaternionLog(Eigen::Quaterniond(X_ref.linear()).conjugate() * Eigen::Quaterniond(X.linear()));
  return e;
}

// A flight: the body rocks as under a tuned attitude loop (1-3 Hz, 5-10
// degrees), the leg drifts slowly about its joint (B on a circle about the
// joint's axis), the platform stays level.
// How fast the leg swings: B moves on its circle at up to
// 0.8 m x amplitude x 2 pi f (0.05 m/s by default; the paper's
// teleoperation moved the legs at up to about 0.2 rad/s, 0.2 m/s).
struct LegMotion {
  double amplitude_deg = 6;
  double hz = 0.1;
};

struct Flight {
  double duration_s = 20;
  LegMotion leg;
  double gyro_sigma = 0.01;  // rad/s per sample at 250 Hz
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  double vision_position_sigma = 0.01;  // m
  double vision_rotation_sigma = 1.5 * kDeg;
  double latency_s = 0.05;
  double outlier_fraction = 0;
  double blackout_start_s = -1, blackout_s = 0;
  unsigned seed = 1;
};

model::JointDescription TestJoint() {
  model::JointDescription j;
  j.p_PA = Eigen::Vector3d(0.2, 0.1, 0);
  j.axis_P = Eigen::Vector3d::UnitY();
  return j;
}

Pose TruthAt(double t, const LegMotion& motion = {}) {
  const Eigen::Vector3d rpy(8 * kDeg * std::sin(2 * kPi * 1.3 * t), 6 * kDeg * std::sin(2 * kPi * 2.1 * t + 1),
                            0.4 + 5 * kDeg * std::sin(2 * kPi * 0.7 * t));
  // The leg of length 0.8 at 50 +- 6 degrees below the platform, about y_P.
  const double leg = (50 + motion.amplitude_deg * std::sin(2 * kPi * motion.hz * t)) * kDeg;
  return PoseFromPositionQuaternion(TestJoint().p_PA + 0.8 * Eigen::Vector3d(std::cos(leg), 0, -std::sin(leg)),
                                    Eigen::Quaterniond(RotationFromRollPitchYaw(rpy)));
}

Eigen::Vector3d BodyRateAt(double t, const LegMotion& motion = {}) {
  // w_PB_B = log(R(t)^T R(t + h)) / h, central.
  const double h = 1e-5;
  return QuaternionLog(Eigen::Quaterniond(TruthAt(t - h, motion).linear()).conjugate() *
                       Eigen::Quaterniond(TruthAt(t + h, motion).linear())) /
         (2 * h);
}

// The motion model written out independently of ErrorStateMotion: B turns
// about the joint's axis at the leg rate of v's tangential part.
RelativePoseFilter::State Propagate(RelativePoseFilter::State s, const Eigen::Vector3d& w, double dt,
                                    const model::JointDescription* joint) {
  s.q = s.q * QuaternionExp((w - s.bias) * dt);
  if (!joint) {
    s.p += s.v * dt;
    return s;
  }
  const Eigen::Vector3d a = joint->axis_P.normalized(), r = s.p - joint->p_PA;
  const Eigen::Vector3d r_perp = r - a.dot(r) * a;
  // The tangential speed over the distance from the axis.
  const double omega = s.v.dot(a.cross(r_perp).normalized()) / r_perp.norm();
  const Eigen::Quaterniond Q(Eigen::AngleAxisd(omega * dt, a));
  s.p = joint->p_PA + Q * r;
  s.v = Q * s.v;
  return s;
}

Eigen::Matrix<double, 12, 1> ErrorBetween(const RelativePoseFilter::State& a, const RelativePoseFilter::State& b) {
  Eigen::Matrix<double, 12, 1> e;  // a "-" b
  e << a.p - b.p, QuaternionLog(b.q.conjugate() * a.q), a.bias - b.bias, a.v - b.v;
  return e;
}

RelativePoseFilter::State Injected(RelativePoseFilter::State s, const Eigen::Matrix<double, 12, 1>& dx) {
  s.p += dx.head<3>();
  s.q = s.q * QuaternionExp(dx.segment<3>(3));
  s.bias += dx.segment<3>(6);
  s.v += dx.segment<3>(9);
  return s;
}

struct Result {
  Eigen::Matrix<double, 6, 1> raw_rmse = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> filtered_rmse = Eigen::Matrix<double, 6, 1>::Zero();
  FilterCounters counters;
  std::vector<FilterStatus> status;  // at each 50 Hz output
  int injected = 0;                  // wrong detections put in
  double max_error_m = 0;
  double velocity_rmse = 0, speed_rms = 0;               // of v_PB_P, and of its truth
  Eigen::Vector3d final_bias = Eigen::Vector3d::Zero();  // the filter's gyro bias at the end
  // Consistency and lag (after 2 s, while tracking):
  std::vector<TimeNs> t_out;           // the 50 Hz outputs' stamps
  std::vector<Eigen::Vector3d> p_out;  // ... and their p_PB
  std::vector<double> nees;            // ... and their NEES against the truth
  std::vector<double> nis;             // of each accepted measurement
  // At each exposure stamp: the real-time estimate there (what the filter
  // gave at that time, before the frame arrived) against the truth.
  Eigen::Matrix<double, 6, 1> realtime_at_raw_rmse = Eigen::Matrix<double, 6, 1>::Zero();
  // The filter's estimate at each accepted exposure, right after it (the
  // same data as raw vision there), against the truth; and raw vision's
  // error at those same exposures.
  Eigen::Matrix<double, 6, 1> posterior_rmse = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> raw_at_posterior_rmse = Eigen::Matrix<double, 6, 1>::Zero();
  // At the 50 Hz outputs: what a controller without the filter would use,
  // the newest raw measurement delivered (held), against the truth.
  Eigen::Matrix<double, 6, 1> raw_held_rmse = Eigen::Matrix<double, 6, 1>::Zero();
};

Result Fly(const Flight& f, RelativePoseFilterConfig config) {
  std::mt19937 rng(f.seed);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  RelativePoseFilter filter(config);
  Result r;
  struct Pending {
    TimeNs deliver, exposure;
    RelativePose m;
  };
  std::vector<Pending> pending;
  int raw_n = 0, out_n = 0;
  const TimeNs step = 4'000'000;  // 250 Hz
  TimeNs next_exposure = 50'000'000;
  int rt_n = 0;
  std::optional<Pose> raw_held;
  for (TimeNs t = step; SecondsFromNs(t) <= f.duration_s; t += step) {
    if (t >= next_exposure && SecondsFromNs(next_exposure) > 2) {
      // The estimate at the exposure, from what the filter has now (its
      // newest gyro sample is at most one step older).
      const FilterEstimate e = filter.Estimate(next_exposure);
      if (e.status == FilterStatus::kTracking) {
        r.realtime_at_raw_rmse.array() +=
            ErrorOf(e.X_PB, TruthAt(SecondsFromNs(next_exposure), f.leg)).array().square();
        ++rt_n;
      }
    }
    const Eigen::Vector3d noise(n(rng), n(rng), n(rng));
    filter.AddGyro(t, BodyRateAt(SecondsFromNs(t) - 0.002, f.leg) + f.gyro_bias + f.gyro_sigma * noise);
    if (t >= next_exposure) {  // 20 Hz exposures, not aligned with the gyro samples
      const TimeNs exposure = next_exposure;
      next_exposure += 50'000'000;
      const double ts = SecondsFromNs(exposure);
      const bool dark = f.blackout_start_s >= 0 && ts >= f.blackout_start_s && ts < f.blackout_start_s + f.blackout_s;
      if (!dark) {
        RelativePose m;
        const Pose X = TruthAt(ts, f.leg);
        Eigen::Matrix<double, 6, 1> e;
        for (int k = 0; k < 3; ++k) e(k) = f.vision_position_sigma * n(rng);
        for (int k = 3; k < 6; ++k) e(k) = f.vision_rotation_sigma * n(rng);
        if (u(rng) < f.outlier_fraction) {  // a wrong detection: 30 cm or 30 degrees off
          ++r.injected;
          if (u(rng) < 0.5)
            e.head<3>() += Eigen::Vector3d(0.3, 0, 0);
          else
            e.tail<3>() += Eigen::Vector3d(0, 0, 30 * kDeg);
        }
        m.X_PB = X;
        m.X_PB.translation() += e.head<3>();
        m.X_PB.linear() = X.linear() * QuaternionExp(e.tail<3>()).toRotationMatrix();
        m.covariance.setZero();
        m.covariance.diagonal() << Eigen::Vector3d::Constant(f.vision_position_sigma * f.vision_position_sigma),
            Eigen::Vector3d::Constant(f.vision_rotation_sigma * f.vision_rotation_sigma);
        pending.push_back({exposure + NsFromSeconds(f.latency_s), exposure, m});
        if (ts > 2) {
          r.raw_rmse.array() += ErrorOf(m.X_PB, X).array().square();
          ++raw_n;
        }
      }
    }
    for (auto it = pending.begin(); it != pending.end();) {
      if (it->deliver <= t) {
        const MeasurementOutcome o = filter.AddMeasurement(it->exposure, it->m);
        raw_held = it->m.X_PB;
        if (o == MeasurementOutcome::kAccepted && SecondsFromNs(it->exposure) > 2) {
          r.nis.push_back(filter.last_nis());
          const Pose X = TruthAt(SecondsFromNs(it->exposure), f.leg);
          r.posterior_rmse.array() += ErrorOf(filter.last_posterior().X_PB, X).array().square();
          r.raw_at_posterior_rmse.array() += ErrorOf(it->m.X_PB, X).array().square();
        }
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
    if (t % 20'000'000 == 0) {  // 50 Hz output
      const double ts = SecondsFromNs(t);
      const FilterEstimate e = filter.Estimate(t);
      r.status.push_back(e.status);
      EXPECT_TRUE(e.X_PB.matrix().allFinite());
      EXPECT_TRUE(e.covariance.allFinite());
      if (ts > 2 && e.status == FilterStatus::kTracking) {
        const auto err = ErrorOf(e.X_PB, TruthAt(ts, f.leg));
        r.filtered_rmse.array() += err.array().square();
        if (raw_held) r.raw_held_rmse.array() += ErrorOf(*raw_held, TruthAt(ts, f.leg)).array().square();
        r.t_out.push_back(t);
        r.p_out.push_back(e.X_PB.translation());
        r.nees.push_back(NormalizedErrorSquared(err, e.covariance));
        r.max_error_m = std::max(r.max_error_m, err.head<3>().norm());
        const Eigen::Vector3d v =
            (TruthAt(ts + 1e-5, f.leg).translation() - TruthAt(ts - 1e-5, f.leg).translation()) / 2e-5;
        r.velocity_rmse += (e.v_PB_P - v).squaredNorm();
        r.speed_rms += v.squaredNorm();
        ++out_n;
      }
    }
  }
  r.raw_rmse = (r.raw_rmse / std::max(1, raw_n)).cwiseSqrt();
  r.filtered_rmse = (r.filtered_rmse / std::max(1, out_n)).cwiseSqrt();
  r.raw_held_rmse = (r.raw_held_rmse / std::max(1, out_n)).cwiseSqrt();
  r.realtime_at_raw_rmse = (r.realtime_at_raw_rmse / std::max(1, rt_n)).cwiseSqrt();
  const int posterior_n = std::max<int>(1, static_cast<int>(r.nis.size()));
  r.posterior_rmse = (r.posterior_rmse / posterior_n).cwiseSqrt();
  r.raw_at_posterior_rmse = (r.raw_at_posterior_rmse / posterior_n).cwiseSqrt();
  r.velocity_rmse = std::sqrt(r.velocity_rmse / std::max(1, out_n));
  r.speed_rms = std::sqrt(r.speed_rms / std::max(1, out_n));
  r.counters = filter.counters();
  r.final_bias = filter.Estimate(NsFromSeconds(f.duration_s)).gyro_bias;
  return r;
}

void Print(const char* what, const Result& r) {
  std::printf("%-34s raw  x %.1f y %.1f z %.1f mm, rot %.2f %.2f %.2f deg\n", what, 1e3 * r.raw_rmse(0),
              1e3 * r.raw_rmse(1), 1e3 * r.raw_rmse(2), r.raw_rmse(3) / kDeg, r.raw_rmse(4) / kDeg,
              r.raw_rmse(5) / kDeg);
  std::printf("%-34s filt x %.1f y %.1f z %.1f mm, rot %.2f %.2f %.2f deg  (accepted %lld, outliers %lld, gate %lld)\n",
              "", 1e3 * r.filtered_rmse(0), 1e3 * r.filtered_rmse(1), 1e3 * r.filtered_rmse(2),
              r.filtered_rmse(3) / kDeg, r.filtered_rmse(4) / kDeg, r.filtered_rmse(5) / kDeg,
              static_cast<long long>(r.counters.accepted), static_cast<long long>(r.counters.rejected_outliers),
              static_cast<long long>(r.counters.rejected_gate));
}

RelativePoseFilterConfig Form(FilterForm form) {
  RelativePoseFilterConfig c;
  c.form = form;
  c.leg_joint = TestJoint();  // the paper form does not use it
  return c;
}

TEST(RelativePoseFilter, BothFormsBeatRawVisionOnEveryAxisAndErrorStateIsNoWorse) {
  const Flight flight;
  const Result paper = Fly(flight, Form(FilterForm::kPaper));
  // This flight's platform does not rotate and its gyro has no bias: the bias
  // state needs only a gyro's slow walk (the default also follows a rotating
  // platform, at the cost of some noise here).
  RelativePoseFilterConfig es_config = Form(FilterForm::kErrorState);
  es_config.gyro_bias_random_walk = 5e-4;
  const Result es = Fly(flight, es_config);
  Print("paper form", paper);
  Print("error-state form", es);
  for (int k = 0; k < 6; ++k) {
    EXPECT_LT(paper.filtered_rmse(k), paper.raw_rmse(k)) << "axis " << k;
    EXPECT_LT(es.filtered_rmse(k), es.raw_rmse(k)) << "axis " << k;
    EXPECT_LE(es.filtered_rmse(k), 1.05 * paper.filtered_rmse(k)) << "axis " << k;
  }
  EXPECT_EQ(es.counters.rejected_outliers + es.counters.rejected_gate, 0);
  // The velocity state (the paper form has none): at this noise, five times
  // the real one's, its error exceeds the slow leg's speed; it follows the
  // leg at the real noise (IsConsistentAndDoesNotLagAtSeveralSpeeds).
  std::printf("v_PB_P: RMSE %.1f mm/s, the truth's RMS %.1f mm/s\n", 1e3 * es.velocity_rmse, 1e3 * es.speed_rms);
  // Without the leg joint the error-state form keeps the paper's constant p.
  RelativePoseFilterConfig no_joint = es_config;
  no_joint.leg_joint.reset();
  const Result constant_p = Fly(flight, no_joint);
  EXPECT_EQ(constant_p.velocity_rmse, constant_p.speed_rms);  // v_PB_P stays zero
  for (int k = 0; k < 3; ++k) EXPECT_LT(es.filtered_rmse(k), constant_p.filtered_rmse(k)) << "axis " << k;
}

// The error-state covariance propagation (its F blocks: dp from dv, dtheta
// from dbias and the rotation's transport) against errors sampled from the
// initial covariance and propagated through the true dynamics, noise-free.
TEST(RelativePoseFilter, ErrorStatePropagationMatchesSampledErrors) {
  RelativePoseFilterConfig c = Form(FilterForm::kErrorState);
  c.measurement_position_sigma = c.measurement_rotation_sigma = 0;
  c.rotation_random_walk = c.velocity_random_walk = 1e-12;
  c.velocity_position_random_walk = c.gyro_bias_random_walk = 0;
  c.initial_velocity_sigma = 0.05;
  c.initial_gyro_bias_sigma = 0.05;
  RelativePoseFilter f(c);
  std::mt19937 rng(7);
  RelativePose m;
  m.X_PB = TruthAt(0);
  Matrix6d A = Matrix6d::Random();
  m.covariance = 1e-4 * (A * A.transpose() + 0.1 * Matrix6d::Identity());
  f.AddGyro(0, Eigen::Vector3d::Zero());
  ASSERT_EQ(f.AddMeasurement(0, m), MeasurementOutcome::kInitialized);
  const Eigen::Vector3d w(0.9, -0.6, 1.4);
  const TimeNs t1 = 400'000'000;
  for (TimeNs t = 4'000'000; t <= t1; t += 4'000'000) f.AddGyro(t, w);
  const FilterEstimate e = f.Estimate(t1);
  const double T = SecondsFromNs(t1);
  const model::JointDescription joint = TestJoint();
  const Eigen::Vector3d tangent = joint.axis_P.cross(m.X_PB.translation() - joint.p_PA).normalized();
  // Sampled: [dp, dtheta] ~ R, dbias, dv ~ their initial sigmas.
  const Eigen::LLT<Matrix6d> L(m.covariance);
  std::normal_distribution<double> n(0, 1);
  const auto randn3 = [&] { return Eigen::Vector3d(n(rng), n(rng), n(rng)); };
  Matrix6d sample = Matrix6d::Zero();
  const int N = 20000;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, 6, 1> z;
    z << randn3(), randn3();
    const Eigen::Matrix<double, 6, 1> d = L.matrixL() * z;
    // The truth: rate w - bias (the filter's bias is 0), B moving on its
    // circle at v, which a rigid leg keeps along the tangent.
    RelativePoseFilter::State truth;
    truth.p = m.X_PB.translation() + d.head<3>();
    truth.q = Eigen::Quaterniond(m.X_PB.linear()) * QuaternionExp(d.tail<3>());
    truth.bias = c.initial_gyro_bias_sigma * randn3();
    truth.v = c.initial_velocity_sigma * n(rng) * tangent;
    truth = Propagate(truth, w, T, &joint);
    const Pose X = PoseFromPositionQuaternion(truth.p, truth.q);
    const Eigen::Matrix<double, 6, 1> err = ErrorOf(X, e.X_PB);
    sample += err * err.transpose() / N;
  }
  const double rel = (sample - e.covariance).norm() / e.covariance.norm();
  std::printf("propagated covariance vs sampled errors: relative difference %.3f\n", rel);
  EXPECT_LT(rel, 0.05);
  // And the velocity state does couple: the position variance along the
  // tangent grew by about T^2 sigma_v^2.
  EXPECT_GT(tangent.dot(e.covariance.topLeftCorner<3, 3>() * tangent),
            tangent.dot(m.covariance.topLeftCorner<3, 3>() * tangent) +
                0.5 * T * T * c.initial_velocity_sigma * c.initial_velocity_sigma);
}

TEST(RelativePoseFilter, TheGyroBiasIsEstimatedWhenAsked) {
  Flight flight;
  flight.gyro_bias = Eigen::Vector3d(0.03, -0.02, 0.015);
  RelativePoseFilterConfig with_bias = Form(FilterForm::kErrorState);
  with_bias.estimate_gyro_bias = true;
  // This platform does not rotate: the bias walks as a gyro's does (the
  // default walk also follows a rotating platform, and is noisier for it).
  with_bias.gyro_bias_random_walk = 5e-4;
  RelativePoseFilterConfig no_bias = Form(FilterForm::kErrorState);
  no_bias.estimate_gyro_bias = false;
  const Result without = Fly(flight, no_bias);
  const Result with = Fly(flight, with_bias);
  Print("biased gyro, no bias state", without);
  Print("biased gyro, bias estimated", with);
  EXPECT_LT(with.filtered_rmse.tail<3>().norm(), without.filtered_rmse.tail<3>().norm());
  // The estimate is the injected bias (this platform does not rotate, so the
  // bias state has nothing else to absorb), each axis to 10 % of the bias.
  std::printf("gyro bias: injected %.4f %.4f %.4f, estimated %.4f %.4f %.4f rad/s\n", flight.gyro_bias.x(),
              flight.gyro_bias.y(), flight.gyro_bias.z(), with.final_bias.x(), with.final_bias.y(),
              with.final_bias.z());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(with.final_bias(k), flight.gyro_bias(k), 0.1 * flight.gyro_bias.norm()) << k;
  EXPECT_EQ(without.final_bias, Eigen::Vector3d::Zero());
}

// The error-state model's Jacobians (ErrorStateMotion, VisionResidualJacobian)
// and the paper form's eq. 19 against central differences of the models they
// linearize, at random states and rates.
TEST(RelativePoseFilterJacobians, MatchFiniteDifferences) {
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0, 1);
  const auto rand3 = [&](double scale) { return Eigen::Vector3d(scale * n(rng), scale * n(rng), scale * n(rng)); };
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    RelativePoseFilter::State s;
    s.p = TestJoint().p_PA + Eigen::Vector3d(0.5, 0, -0.6) + rand3(0.1);  // B about 0.8 m from its joint
    s.q = QuaternionExp(rand3(1.0));
    s.bias = rand3(0.05);
    s.v = rand3(0.3);
    const Eigen::Vector3d w = rand3(2.0);
    const double dt = trial % 2 ? 0.004 : 0.1;  // a gyro interval, and a long extrapolation
    // J_dx1_dx0, on the leg's circle and on the straight line.
    const model::JointDescription joint = TestJoint();
    for (const model::JointDescription* j : {&joint, static_cast<const model::JointDescription*>(nullptr)}) {
      RelativePoseFilter::State moved = s;
      const Eigen::Matrix<double, 12, 12> J = ErrorStateMotion(moved.p, moved.q, moved.v, moved.bias, w, dt, j).Dense();
      const RelativePoseFilter::State s1 = Propagate(s, w, dt, j);
      EXPECT_LT(ErrorBetween(moved, s1).norm(), 1e-12);  // the same motion
      Eigen::Matrix<double, 12, 12> J_fd;
      for (int c = 0; c < 12; ++c) {
        const Eigen::Matrix<double, 12, 1> d = h * Eigen::Matrix<double, 12, 1>::Unit(c);
        J_fd.col(c) = (ErrorBetween(Propagate(Injected(s, d), w, dt, j), s1) -
                       ErrorBetween(Propagate(Injected(s, -d), w, dt, j), s1)) /
                      (2 * h);
      }
      EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial << (j ? " circle" : " line");
    }
    // J_r_dx of the vision residual, at a measurement a few degrees and
    // centimetres off (where H = I would be off by half the angle).
    const Pose X_m = PoseFromPositionQuaternion(s.p + rand3(0.03), s.q * QuaternionExp(rand3(0.1)));
    const Eigen::Matrix<double, 6, 1> r0 = VisionResidual(X_m, s.p, s.q);
    Matrix6d Jr_fd;
    for (int c = 0; c < 6; ++c) {
      Eigen::Matrix<double, 12, 1> d = Eigen::Matrix<double, 12, 1>::Zero();
      d(c) = h;
      const RelativePoseFilter::State a = Injected(s, d), b = Injected(s, -d);
      Jr_fd.col(c) = (VisionResidual(X_m, a.p, a.q) - VisionResidual(X_m, b.p, b.q)) / (2 * h);
    }
    EXPECT_LT((VisionResidualJacobian(r0) - Jr_fd).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial;
    // Eq. 19: F = I + Omega(w) Ts, the Jacobian of eq. 18's step q + 1/2 q (x) [0, w] Ts.
    const auto step18 = [&](const Eigen::Vector4d& q) {
      const Eigen::Quaterniond qq(q(0), q(1), q(2), q(3));
      const Eigen::Quaterniond dq = qq * Eigen::Quaterniond(0, w.x(), w.y(), w.z());
      return Eigen::Vector4d(q + 0.5 * dt * Eigen::Vector4d(dq.w(), dq.x(), dq.y(), dq.z()));
    };
    const Eigen::Vector4d q0(s.q.w(), s.q.x(), s.q.y(), s.q.z());
    Eigen::Matrix4d F_fd;
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector4d d = h * Eigen::Vector4d::Unit(c);
      F_fd.col(c) = (step18(q0 + d) - step18(q0 - d)) / (2 * h);
    }
    EXPECT_LT((PaperTransition(w, dt) - F_fd).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
  }
}

TEST(RelativePoseFilter, WrongDetectionsAreRejectedNeverFused) {
  Flight flight;
  flight.outlier_fraction = 0.05;
  for (FilterForm form : {FilterForm::kPaper, FilterForm::kErrorState}) {
    const Result r = Fly(flight, Form(form));
    Print(form == FilterForm::kPaper ? "paper, 5 % wrong detections" : "error-state, 5 % wrong detections", r);
    EXPECT_GT(r.injected, 10);
    EXPECT_EQ(r.counters.rejected_outliers + r.counters.rejected_gate, r.injected);  // those, and only those
    EXPECT_LT(r.max_error_m, 0.05);
    for (int k = 0; k < 6; ++k) EXPECT_LT(r.filtered_rmse(k), r.raw_rmse(k));
  }
}

TEST(RelativePoseFilter, ABlackoutIsDeclaredLostAndRecovered) {
  Flight flight;
  flight.blackout_start_s = 10;
  flight.blackout_s = 1.0;
  const Result r = Fly(flight, Form(FilterForm::kErrorState));
  // 50 Hz outputs: lost 0.5 s after the last exposure before the blackout
  // (9.95 s), until two frames after it have been delivered.
  int lost = 0, first_lost = -1, last_lost = -1;
  for (std::size_t i = 0; i < r.status.size(); ++i) {
    if (r.status[i] == FilterStatus::kLost) {
      ++lost;
      if (first_lost < 0) first_lost = static_cast<int>(i);
      last_lost = static_cast<int>(i);
    }
  }
  std::printf("lost for %d outputs (%.2f s), from %.2f s to %.2f s\n", lost, lost / 50.0, (first_lost + 1) / 50.0,
              (last_lost + 1) / 50.0);
  EXPECT_NEAR((first_lost + 1) / 50.0, 10.46, 0.011);
  EXPECT_LT((last_lost + 1) / 50.0, 11.3);  // recovered within a few frames
  EXPECT_EQ(r.status.back(), FilterStatus::kTracking);
  EXPECT_EQ(r.counters.reacquisitions, 1);
  EXPECT_LT(r.max_error_m, 0.05);
}

TEST(RelativePoseFilter, LateMeasurementsEqualInOrderOnesAndStaleOnesAreDropped) {
  for (FilterForm form : {FilterForm::kPaper, FilterForm::kErrorState}) {
    RelativePoseFilter in_order(Form(form)), late(Form(form));
    RelativePose m0, m1;
    m0.X_PB = TruthAt(0.1);
    m0.covariance = 1e-4 * Matrix6d::Identity();
    m1.X_PB = TruthAt(0.3);
    m1.X_PB.translation().x() += 0.01;
    m1.covariance = 1e-4 * Matrix6d::Identity();
    const auto gyro = [](RelativePoseFilter& f, TimeNs from, TimeNs to) {
      for (TimeNs t = from; t <= to; t += 4'000'000) f.AddGyro(t, BodyRateAt(SecondsFromNs(t)));
    };
    const TimeNs t0 = 100'000'000, t1 = 302'000'000;
    // In order: gyro to t1, the measurement, gyro after it.
    gyro(in_order, 4'000'000, t0);
    in_order.AddMeasurement(t0, m0);
    gyro(in_order, t0 + 4'000'000, t1 - 2'000'000);
    EXPECT_EQ(in_order.AddMeasurement(t1, m1), MeasurementOutcome::kAccepted);
    gyro(in_order, t1 + 2'000'000, 400'000'000);
    // Late: every gyro sample first, then the measurement at its exposure time.
    gyro(late, 4'000'000, t0);
    late.AddMeasurement(t0, m0);
    gyro(late, t0 + 4'000'000, 400'000'000);
    EXPECT_EQ(late.AddMeasurement(t1, m1), MeasurementOutcome::kAccepted);
    const FilterEstimate a = in_order.Estimate(400'000'000), b = late.Estimate(400'000'000);
    EXPECT_LT((a.X_PB.matrix() - b.X_PB.matrix()).norm(), 1e-12) << ToString(form);
    EXPECT_LT((a.covariance - b.covariance).norm(), 1e-15) << ToString(form);
    // Older than the last applied one, or older than the history allows.
    EXPECT_EQ(late.AddMeasurement(t1 - 10'000'000, m1), MeasurementOutcome::kDroppedOutOfOrder);
    gyro(late, 404'000'000, 800'000'000);
    EXPECT_EQ(late.AddMeasurement(t1 + 4'000'000, m1), MeasurementOutcome::kDroppedTooOld);
    EXPECT_EQ(late.counters().dropped_out_of_order, 1);
    EXPECT_EQ(late.counters().dropped_too_old, 1);
  }
}

TEST(RelativePoseFilter, AFirstMeasurementDeliveredLateStillStartsFromItsOwnTime) {
  // Initialization is a measurement like the others: applied at its exposure
  // and the later gyro samples re-applied.
  RelativePoseFilter f;
  for (TimeNs t = 4'000'000; t <= 200'000'000; t += 4'000'000) f.AddGyro(t, BodyRateAt(SecondsFromNs(t)));
  RelativePose m;
  m.X_PB = TruthAt(0.1);
  m.covariance = 1e-6 * Matrix6d::Identity();
  EXPECT_EQ(f.AddMeasurement(100'000'000, m), MeasurementOutcome::kInitialized);
  const Pose truth = TruthAt(0.2);
  const Pose got = f.Estimate(200'000'000).X_PB;
  EXPECT_LT(RotationAngleBetween(Eigen::Quaterniond(got.linear()), Eigen::Quaterniond(truth.linear())), 0.2 * kDeg);
}

TEST(RelativePoseFilter, NonFiniteAndAbsurdInputsAreCountedAndTheStateStaysFinite) {
  RelativePoseFilter f;
  RelativePose m;
  m.X_PB = TruthAt(0);
  m.covariance = 1e-4 * Matrix6d::Identity();
  f.AddGyro(4'000'000, Eigen::Vector3d::Zero());
  EXPECT_EQ(f.AddMeasurement(4'000'000, m), MeasurementOutcome::kInitialized);
  f.AddGyro(8'000'000, Eigen::Vector3d(std::nan(""), 0, 0));
  f.AddGyro(12'000'000, Eigen::Vector3d(1e3, 0, 0));
  f.AddGyro(12'000'000, Eigen::Vector3d::Zero());
  f.AddGyro(12'000'000, Eigen::Vector3d::Zero());  // not after the previous one
  RelativePose bad = m;
  bad.X_PB.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(f.AddMeasurement(16'000'000, bad), MeasurementOutcome::kRejectedInvalid);
  bad = m;
  bad.covariance(0, 0) = std::nan("");
  EXPECT_EQ(f.AddMeasurement(16'000'000, bad), MeasurementOutcome::kRejectedInvalid);
  bad = m;
  bad.X_PB.translation() = Eigen::Vector3d(100, 0, 0);
  EXPECT_EQ(f.AddMeasurement(16'000'000, bad), MeasurementOutcome::kRejectedInvalid);
  EXPECT_EQ(f.counters().rejected_invalid, 5);
  EXPECT_EQ(f.counters().dropped_out_of_order, 1);
  const FilterEstimate e = f.Estimate(20'000'000);
  EXPECT_TRUE(e.X_PB.matrix().allFinite());
  EXPECT_TRUE(e.covariance.allFinite());
  EXPECT_EQ(e.status, FilterStatus::kTracking);
}

TEST(RelativePoseFilter, ThePaperFormPropagatesByEquation18) {
  RelativePoseFilterConfig c = Form(FilterForm::kPaper);
  RelativePoseFilter f(c);
  RelativePose m;
  m.X_PB = TruthAt(0.2);
  m.covariance = 1e-4 * Matrix6d::Identity();
  f.AddGyro(1'000'000, Eigen::Vector3d::Zero());
  f.AddMeasurement(1'000'000, m);
  const Eigen::Vector3d w(0.4, -0.3, 1.1);
  f.AddGyro(5'000'000, w);
  // q_k = q_k-1 + 1/2 q_k-1 (x) [0, w] Ts, normalized.
  const Eigen::Quaterniond q0(m.X_PB.linear());
  const Eigen::Quaterniond wq(0, w.x(), w.y(), w.z());
  const Eigen::Quaterniond dq = q0 * wq;
  const double Ts = 0.004;
  Eigen::Quaterniond q1(q0.w() + 0.5 * Ts * dq.w(), q0.x() + 0.5 * Ts * dq.x(), q0.y() + 0.5 * Ts * dq.y(),
                        q0.z() + 0.5 * Ts * dq.z());
  q1.normalize();
  const Eigen::Quaterniond got(f.Estimate(5'000'000).X_PB.linear());
  EXPECT_LT(RotationAngleBetween(got, q1), 1e-12);
  EXPECT_LT((f.Estimate(5'000'000).X_PB.translation() - m.X_PB.translation()).norm(), 1e-15);  // p constant
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

// At the paper's noise (vision 2 mm / 0.5 degree per frame, gyro 0.01 rad/s
// per sample, 50 ms latency) and three leg speeds, over several seeds, with
// the default motion model: the filter neither lags nor biases what vision
// measures, and says how sure it is. The noise the filter assumes is the
// flight's: the covariance floors (calibration errors this flight does not
// have) are off, the rotation walk is the gyro's white noise (the default
// also covers the platform's own rotation, which this flight does not have).
TEST(RelativePoseFilter, IsConsistentAndDoesNotLagAtSeveralSpeeds) {
  for (const LegMotion motion : {LegMotion{6, 0.1}, LegMotion{10, 0.3}, LegMotion{12, 0.4}}) {
    std::vector<double> nees, nis, lags;
    const auto zero = Eigen::Matrix<double, 6, 1>::Zero();
    Eigen::Matrix<double, 6, 1> raw = zero, posterior = zero, realtime = zero, held = zero, filtered = zero;
    double velocity_sq = 0, speed_sq = 0;
    const int seeds = 10;
    const Flight base;
    for (int seed = 1; seed <= seeds; ++seed) {
      Flight flight;
      flight.leg = motion;
      flight.vision_position_sigma = 0.002;
      flight.vision_rotation_sigma = 0.5 * kDeg;
      flight.seed = static_cast<unsigned>(seed);
      RelativePoseFilterConfig c = Form(FilterForm::kErrorState);
      c.measurement_position_sigma = c.measurement_rotation_sigma = 0;
      c.rotation_random_walk = base.gyro_sigma / std::sqrt(250.0);  // per sample at 250 Hz, as a density
      c.gyro_bias_random_walk = 5e-4;
      const Result r = Fly(flight, c);
      nees.insert(nees.end(), r.nees.begin(), r.nees.end());
      nis.insert(nis.end(), r.nis.begin(), r.nis.end());
      const auto truth = [&](TimeNs t) -> Eigen::Vector3d {
        const Pose X = TruthAt(SecondsFromNs(t), motion);
        return X.translation();
      };
      lags.push_back(BestTimeShift(r.t_out, r.p_out, truth));
      raw += r.raw_at_posterior_rmse.cwiseAbs2() / seeds;
      posterior += r.posterior_rmse.cwiseAbs2() / seeds;
      realtime += r.realtime_at_raw_rmse.cwiseAbs2() / seeds;
      held += r.raw_held_rmse.cwiseAbs2() / seeds;
      filtered += r.filtered_rmse.cwiseAbs2() / seeds;
      velocity_sq += r.velocity_rmse * r.velocity_rmse / seeds;
      speed_sq += r.speed_rms * r.speed_rms / seeds;
    }
    raw = raw.cwiseSqrt();
    posterior = posterior.cwiseSqrt();
    realtime = realtime.cwiseSqrt();
    held = held.cwiseSqrt();
    filtered = filtered.cwiseSqrt();
    const double speed = 0.8 * motion.amplitude_deg * kDeg * 2 * kPi * motion.hz;
    // NEES and NIS: the outputs of one flight are correlated, so the bounds
    // are those of the mean over the independent flights' means.
    const ChiSquareBounds b = MeanChiSquareBounds(6, seeds);
    std::printf(
        "leg speed up to %.2f m/s: NEES %.2f, NIS %.2f (95 %% bounds of a mean of %d: %.2f-%.2f), lag %.1f ms\n", speed,
        Mean(nees), Mean(nis), seeds, b.lower, b.upper, 1e3 * Mean(lags));
    const auto row = [](const char* what, const Eigen::Matrix<double, 6, 1>& e) {
      std::printf("  %-44s x %5.2f y %5.2f z %5.2f mm, %.2f %.2f %.2f deg\n", what, 1e3 * e(0), 1e3 * e(1), 1e3 * e(2),
                  e(3) / kDeg, e(4) / kDeg, e(5) / kDeg);
    };
    row("at the exposures: raw vision", raw);
    row("          the filter right after each", posterior);
    row("          the filter before each (real time)", realtime);
    row("at the outputs: newest raw measurement held", held);
    row("          the filter (real time)", filtered);
    std::printf("  v_PB_P: RMSE %.1f mm/s, the truth's RMS %.1f mm/s\n", 1e3 * std::sqrt(velocity_sq),
                1e3 * std::sqrt(speed_sq));
    // The velocity state follows the leg: its error below that of v = 0 (the
    // truth's RMS) by the margin the earlier constant-velocity model had.
    EXPECT_LT(std::sqrt(velocity_sq), 0.8 * std::sqrt(speed_sq));
    EXPECT_GT(Mean(nees), b.lower);
    EXPECT_LT(Mean(nees), b.upper);
    EXPECT_GT(Mean(nis), b.lower);
    EXPECT_LT(Mean(nis), b.upper);
    for (double lag : lags) EXPECT_LT(std::abs(lag), 0.010);
    for (int k = 0; k < 6; ++k) {
      EXPECT_LE(posterior(k), raw(k)) << "axis " << k;  // never worse than its input, at its input's stamps
      EXPECT_LE(filtered(k), held(k)) << "axis " << k;  // nor than that input held, in real time
    }
  }
}

}  // namespace
}  // namespace fpr::estimation
