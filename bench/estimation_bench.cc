// Cost of the relative-pose filter's steps (targets: predict 2 us, update
// 10 us), both forms, with a plain Eigen covariance propagation F P F^T of the
// same size as the baseline in the same run.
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

RelativePoseFilterConfig Config(FilterForm form, bool bias) {
  RelativePoseFilterConfig c;
  c.form = form;
  c.estimate_gyro_bias = bias;
  return c;
}

RelativePose Measurement(double t) {
  RelativePose m;
  m.X_PB = PoseFromPositionQuaternion(Eigen::Vector3d(0.6, 0.1, -0.9),
                                      Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * std::sin(t), Eigen::Vector3d::UnitX())));
  m.covariance = 1e-4 * Matrix6d::Identity();
  return m;
}

Eigen::Vector3d Rate(double t) { return Eigen::Vector3d(0.1 * std::cos(t), 0.05, -0.02); }

void Run(benchmark::State& st, FilterForm form, bool bias, int mode) {
  RelativePoseFilter f(Config(form, bias));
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
  if (mode > 0) st.counters["accepted_fraction"] = static_cast<double>(c.accepted) / static_cast<double>(c.measurements);
}

void BM_PaperPredict(benchmark::State& st) { Run(st, FilterForm::kPaper, false, 0); }
void BM_PaperPredictUpdate(benchmark::State& st) { Run(st, FilterForm::kPaper, false, 1); }
void BM_PaperLateUpdate(benchmark::State& st) { Run(st, FilterForm::kPaper, false, 2); }
void BM_ErrorStatePredict(benchmark::State& st) { Run(st, FilterForm::kErrorState, false, 0); }
void BM_ErrorStatePredictUpdate(benchmark::State& st) { Run(st, FilterForm::kErrorState, false, 1); }
void BM_ErrorStateLateUpdate(benchmark::State& st) { Run(st, FilterForm::kErrorState, false, 2); }
void BM_ErrorStateBiasPredict(benchmark::State& st) { Run(st, FilterForm::kErrorState, true, 0); }
void BM_ErrorStateBiasPredictUpdate(benchmark::State& st) { Run(st, FilterForm::kErrorState, true, 1); }

void BM_BaselineEigenFPFt9(benchmark::State& st) {
  Eigen::Matrix<double, 9, 9> P = Eigen::Matrix<double, 9, 9>::Identity();
  Eigen::Matrix<double, 9, 9> F = Eigen::Matrix<double, 9, 9>::Identity();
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
BENCHMARK(BM_BaselineEigenFPFt9);

}  // namespace

BENCHMARK_MAIN();
