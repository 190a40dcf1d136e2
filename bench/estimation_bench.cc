// Cost of the relative-pose filter's steps (targets: predict 2 us, update
// 10 us), both forms, with plain Eigen covariance propagations F P F^T of the
// filter's sizes (9: bias, 12: bias and velocity) as baselines in the same run.
//   predict:           AddGyro (one 250 Hz sample, history record included)
//   predict + update:  AddGyro then AddMeasurement at the same stamp
//   late update:       AddMeasurement 48 ms after its exposure (12 gyro samples re-applied)
// Update = (predict + update) - predict.
//
// Run: build/release/bin/fpr-bench-estimation --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>

#include "fpr/estimation/relative_pose_filter.h"

namespace {

using namespace fpr;
using namespace fpr::estimation;

// kOnboard: what fpr-replay runs (error-state, gyro bias, and the velocity
// state that the leg joint enables).
enum class Variant { kPaper, kErrorState, kErrorStateBias, kOnboard };

RelativePoseFilterConfig Config(Variant v) {
  RelativePoseFilterConfig c;
  c.form = v == Variant::kPaper ? FilterForm::kPaper : FilterForm::kErrorState;
  c.estimate_gyro_bias = v == Variant::kErrorStateBias || v == Variant::kOnboard;
  if (v == Variant::kOnboard) {
    model::JointDescription j;
    j.p_PA = Eigen::Vector3d(0.1, 0.1, 0);
    c.leg_joint = j;
  }
  return c;
}

RelativePose Measurement(double t) {
  RelativePose m;
  m.X_PB =
      PoseFromPositionQuaternion(Eigen::Vector3d(0.6, 0.1, -0.9),
                                 Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * std::sin(t), Eigen::Vector3d::UnitX())));
  m.covariance = 1e-4 * Matrix6d::Identity();
  return m;
}

Eigen::Vector3d Rate(double t) { return Eigen::Vector3d(0.1 * std::cos(t), 0.05, -0.02); }

void Run(benchmark::State& st, Variant v, int mode) {
  RelativePoseFilter f(Config(v));
  TimeNs t = 4'000'000;
  f.AddGyro(t, Rate(0));
  f.AddMeasurement(t, Measurement(0));
  for (auto _ : st) {
    t += 4'000'000;
    const double ts = SecondsFromNs(t);
    f.AddGyro(t, Rate(ts));
    if (mode == 1) {
      benchmark::DoNotOptimize(f.AddMeasurement(t, Measurement(ts)));
    } else if (mode == 2) {
      benchmark::DoNotOptimize(f.AddMeasurement(t - 48'000'000 + 1, Measurement(ts)));
    }
  }
  const FilterCounters& c = f.counters();
  if (mode > 0)
    st.counters["accepted_fraction"] = static_cast<double>(c.accepted) / static_cast<double>(c.measurements);
}

void BM_PaperPredict(benchmark::State& st) { Run(st, Variant::kPaper, 0); }
void BM_PaperPredictUpdate(benchmark::State& st) { Run(st, Variant::kPaper, 1); }
void BM_PaperLateUpdate(benchmark::State& st) { Run(st, Variant::kPaper, 2); }
void BM_ErrorStatePredict(benchmark::State& st) { Run(st, Variant::kErrorState, 0); }
void BM_ErrorStatePredictUpdate(benchmark::State& st) { Run(st, Variant::kErrorState, 1); }
void BM_ErrorStateLateUpdate(benchmark::State& st) { Run(st, Variant::kErrorState, 2); }
void BM_ErrorStateBiasPredict(benchmark::State& st) { Run(st, Variant::kErrorStateBias, 0); }
void BM_ErrorStateBiasPredictUpdate(benchmark::State& st) { Run(st, Variant::kErrorStateBias, 1); }
void BM_OnboardPredict(benchmark::State& st) { Run(st, Variant::kOnboard, 0); }
void BM_OnboardPredictUpdate(benchmark::State& st) { Run(st, Variant::kOnboard, 1); }
void BM_OnboardLateUpdate(benchmark::State& st) { Run(st, Variant::kOnboard, 2); }

// Baselines: a dense F P F^T of the filter's covariance size.
template <int N>
void BM_BaselineEigenFPFt(benchmark::State& st) {
  Eigen::Matrix<double, N, N> P = Eigen::Matrix<double, N, N>::Identity();
  Eigen::Matrix<double, N, N> F = Eigen::Matrix<double, N, N>::Identity();
  F(3, 4) = 1e-3;
  for (auto _ : st) {
    P = (F * P * F.transpose()).eval();
    P.diagonal().array() += 1e-9;
    benchmark::DoNotOptimize(P.data());
  }
}

BENCHMARK(BM_PaperPredict);
BENCHMARK(BM_PaperPredictUpdate);
BENCHMARK(BM_PaperLateUpdate);
BENCHMARK(BM_ErrorStatePredict);
BENCHMARK(BM_ErrorStatePredictUpdate);
BENCHMARK(BM_ErrorStateLateUpdate);
BENCHMARK(BM_ErrorStateBiasPredict);
BENCHMARK(BM_ErrorStateBiasPredictUpdate);
BENCHMARK(BM_OnboardPredict);
BENCHMARK(BM_OnboardPredictUpdate);
BENCHMARK(BM_OnboardLateUpdate);
BENCHMARK(BM_BaselineEigenFPFt<9>);
BENCHMARK(BM_BaselineEigenFPFt<12>);

}  // namespace

BENCHMARK_MAIN();
