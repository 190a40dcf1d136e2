// The relative-pose measurement (eq. 14-15) and both forms of the filter
// (eq. 16-21 and the error-state form) on seeded synthetic flights: a body
// oscillating as under an attitude loop, its leg drifting, gyro at 250 Hz,
// vision at 20 Hz delivered 50 ms after exposure.
#include "fpr/estimation/relative_pose_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace fpr::estimation {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180;

Pose RandomPose(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0, 1);
  return PoseFromPositionQuaternion(scale * Eigen::Vector3d(n(rng), n(rng), n(rng)),
                                    Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)));
}

// [dp (P), dtheta (B)] of `X` against `X_ref`.
Eigen::Matrix<double, 6, 1> ErrorOf(const Pose& X, const Pose& X_ref) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = X.translation() - X_ref.translation();
  e.tail<3>() = QuaternionLog(Eigen::Quaterniond(X_ref.linear()).conjugate() * Eigen::Quaterniond(X.linear()));
  return e;
}

TEST(RelativePoseMeasurement, ComposesEquation14AndPropagatesTheCovariance) {
  std::mt19937 rng(3);
  const Pose X_BC = RandomPose(rng, 0.1), X_PM = RandomPose(rng, 0.05), X_CM = RandomPose(rng, 1.0);
  Matrix6d A = Matrix6d::Random();
  const Matrix6d cov_CM = 1e-6 * (A * A.transpose() + Matrix6d::Identity());
  const RelativePose m = RelativePoseFromMarker(X_CM, cov_CM, X_BC, X_PM);
  // X_PB = X_PM X_MC X_CB, i.e. ^iT_p = (^CT_i)^-1 ^CT_M (^pT_M)^-1 inverted (eq. 14-15).
  // The paper's ^{C_i}T_i is the body in the camera frame, X_CB = X_BC^-1.
  const Pose paper_iTp = Compose(Compose(X_BC, X_CM), Inverse(X_PM));
  EXPECT_LT((m.X_PB.matrix() - Inverse(paper_iTp).matrix()).norm(), 1e-12);
  // Covariance against sampling of the marker pose error [w (M), v (C)].
  const Eigen::LLT<Matrix6d> L(cov_CM);
  std::normal_distribution<double> n(0, 1);
  Matrix6d sample = Matrix6d::Zero();
  const int N = 20000;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, 6, 1> z;
    for (int k = 0; k < 6; ++k) z(k) = n(rng);
    const Eigen::Matrix<double, 6, 1> d = L.matrixL() * z;
    Pose X = X_CM;
    X.linear() = X_CM.linear() * QuaternionExp(d.head<3>()).toRotationMatrix();
    X.translation() += d.tail<3>();
    const Eigen::Matrix<double, 6, 1> e = ErrorOf(RelativePoseFromMarker(X, cov_CM, X_BC, X_PM).X_PB, m.X_PB);
    sample += e * e.transpose() / N;
  }
  EXPECT_LT((sample - m.covariance).norm() / m.covariance.norm(), 0.05);
}

// A flight: the body rocks as under a tuned attitude loop (1-3 Hz, 5-10
// degrees), the leg drifts slowly about its joint (B on a circle about the
// joint's axis), the platform stays level.
struct Flight {
  double duration_s = 20;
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

Pose TruthAt(double t) {
  const Eigen::Vector3d rpy(8 * kDeg * std::sin(2 * kPi * 1.3 * t), 6 * kDeg * std::sin(2 * kPi * 2.1 * t + 1),
                            0.4 + 5 * kDeg * std::sin(2 * kPi * 0.7 * t));
  // The leg of length 0.8 at 50 +- 6 degrees below the platform, about y_P.
  const double leg = (50 + 6 * std::sin(2 * kPi * 0.1 * t)) * kDeg;
  return PoseFromPositionQuaternion(TestJoint().p_PA + 0.8 * Eigen::Vector3d(std::cos(leg), 0, -std::sin(leg)),
                                    Eigen::Quaterniond(RotationFromRollPitchYaw(rpy)));
}

Eigen::Vector3d BodyRateAt(double t) {
  // w_PB_B = log(R(t)^T R(t + h)) / h, central.
  const double h = 1e-5;
  return QuaternionLog(Eigen::Quaterniond(TruthAt(t - h).linear()).conjugate() *
                       Eigen::Quaterniond(TruthAt(t + h).linear())) /
         (2 * h);
}

struct Result {
  Eigen::Matrix<double, 6, 1> raw_rmse = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> filtered_rmse = Eigen::Matrix<double, 6, 1>::Zero();
  FilterCounters counters;
  std::vector<FilterStatus> status;  // at each 50 Hz output
  int injected = 0;                  // wrong detections put in
  double max_error_m = 0;
  double velocity_rmse = 0, speed_rms = 0;  // of v_PB_P, and of its truth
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
  for (TimeNs t = step; SecondsFromNs(t) <= f.duration_s; t += step) {
    const Eigen::Vector3d noise(n(rng), n(rng), n(rng));
    filter.AddGyro(t, BodyRateAt(SecondsFromNs(t) - 0.002) + f.gyro_bias + f.gyro_sigma * noise);
    if (t >= next_exposure) {  // 20 Hz exposures, not aligned with the gyro samples
      const TimeNs exposure = next_exposure;
      next_exposure += 50'000'000;
      const double ts = SecondsFromNs(exposure);
      const bool dark = f.blackout_start_s >= 0 && ts >= f.blackout_start_s && ts < f.blackout_start_s + f.blackout_s;
      if (!dark) {
        RelativePose m;
        const Pose X = TruthAt(ts);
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
        filter.AddMeasurement(it->exposure, it->m);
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
        const auto err = ErrorOf(e.X_PB, TruthAt(ts));
        r.filtered_rmse.array() += err.array().square();
        r.max_error_m = std::max(r.max_error_m, err.head<3>().norm());
        const Eigen::Vector3d v = (TruthAt(ts + 1e-5).translation() - TruthAt(ts - 1e-5).translation()) / 2e-5;
        r.velocity_rmse += (e.v_PB_P - v).squaredNorm();
        r.speed_rms += v.squaredNorm();
        ++out_n;
      }
    }
  }
  r.raw_rmse = (r.raw_rmse / std::max(1, raw_n)).cwiseSqrt();
  r.filtered_rmse = (r.filtered_rmse / std::max(1, out_n)).cwiseSqrt();
  r.velocity_rmse = std::sqrt(r.velocity_rmse / std::max(1, out_n));
  r.speed_rms = std::sqrt(r.speed_rms / std::max(1, out_n));
  r.counters = filter.counters();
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
  // The velocity state follows the leg's motion (the paper form has none):
  // its error is well below that of v = 0 (the truth's RMS). 0.69 of it
  // here, where the vision noise (1 cm) is three times the real one's.
  std::printf("v_PB_P: RMSE %.1f mm/s, the truth's RMS %.1f mm/s\n", 1e3 * es.velocity_rmse, 1e3 * es.speed_rms);
  EXPECT_LT(es.velocity_rmse, 0.8 * es.speed_rms);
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
    const Eigen::Vector3d bias = c.initial_gyro_bias_sigma * randn3(), v = c.initial_velocity_sigma * randn3();
    // The truth: rate w - bias (the filter's bias is 0), p moving at v.
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(m.X_PB.linear()) * QuaternionExp(d.tail<3>()) * QuaternionExp((w - bias) * T);
    Pose X;
    X.linear() = q.toRotationMatrix();
    X.translation() = m.X_PB.translation() + d.head<3>() + v * T;
    const Eigen::Matrix<double, 6, 1> err = ErrorOf(X, e.X_PB);
    sample += err * err.transpose() / N;
  }
  const double rel = (sample - e.covariance).norm() / e.covariance.norm();
  std::printf("propagated covariance vs sampled errors: relative difference %.3f\n", rel);
  EXPECT_LT(rel, 0.05);
  // And the velocity state does couple: the position variance grew by T^2 sigma_v^2.
  EXPECT_GT(e.covariance(0, 0), m.covariance(0, 0) + 0.5 * T * T * c.initial_velocity_sigma * c.initial_velocity_sigma);
}

TEST(RelativePoseFilter, TheGyroBiasIsEstimatedWhenAsked) {
  Flight flight;
  flight.gyro_bias = Eigen::Vector3d(0.03, -0.02, 0.015);
  RelativePoseFilterConfig with_bias = Form(FilterForm::kErrorState);
  with_bias.estimate_gyro_bias = true;
  RelativePoseFilterConfig no_bias = Form(FilterForm::kErrorState);
  no_bias.estimate_gyro_bias = false;
  const Result without = Fly(flight, no_bias);
  const Result with = Fly(flight, with_bias);
  Print("biased gyro, no bias state", without);
  Print("biased gyro, bias estimated", with);
  EXPECT_LT(with.filtered_rmse.tail<3>().norm(), without.filtered_rmse.tail<3>().norm());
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

}  // namespace
}  // namespace fpr::estimation
