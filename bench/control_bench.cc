// Cost of one control step of the interaction controller for the prototype
// (n = 3; target 10 us): kinematics and dynamics at the state (eq. 2-7), the
// wrench observer (9), the impedance law (10-12) and eq. 29-30 for each
// quadrotor. Baselines in the same run: the model's part alone, and one dense
// 9x9 LU solve (what eq. 12 amounts to for n = 3).
//
// Run: build/release/bin/fpr-bench-control --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <Eigen/LU>

#include "fpr/control/impedance_controller.h"
#include "fpr/control/thrust_command.h"
#include "fpr/control/wrench_observer.h"

namespace {

using namespace fpr;

struct Setup {
  model::RobotModel model{model::LoadRobotDescription(FPR_SOURCE_DIR "/data/robots/ls2n-fpr.yaml")};
  model::ModelWorkspace ws{model};
  Eigen::VectorXd q = model.NominalConfiguration(), q_d = model.NominalConfiguration();
  Eigen::VectorXd nu = Eigen::VectorXd::Constant(model.nv(), 0.05), zero = Eigen::VectorXd::Zero(model.nv());
  Setup() { q(7) += 0.05; }
};

void BM_ControlStep(benchmark::State& st) {
  Setup s;
  control::WrenchObserver observer(s.model, control::ObserverGains{});
  control::ImpedanceController law(s.model, control::ImpedanceGains{});
  Eigen::VectorXd tau = s.zero;
  TimeNs t = 0;
  for (auto _ : st) {
    t += 20'000'000;
    s.model.ComputeKinematics(s.q, s.ws);
    s.model.ComputeDynamics(s.q, s.nu, s.ws);
    const Eigen::VectorXd& est = observer.Update(t, s.nu, s.ws, tau);
    benchmark::DoNotOptimize(law.Compute(s.q, s.nu, s.ws, s.q_d, s.zero, s.zero, est, s.zero));
    model::RobotModel::ActuationWrench(s.ws.J, law.thrust_forces(), tau);
    for (int i = 0; i < 3; ++i) {
      const control::AttitudeThrust a =
          control::AttitudeThrustFromForce(law.thrust_forces().segment<3>(3 * i), 0.3, control::ThrustLimits{});
      benchmark::DoNotOptimize(control::AttitudeInOnboardFrame(a.q_FB, 0.1, 0.2).coeffs().data());
    }
  }
}

void BM_BaselineModelOnly(benchmark::State& st) {
  Setup s;
  for (auto _ : st) {
    s.model.ComputeKinematics(s.q, s.ws);
    s.model.ComputeDynamics(s.q, s.nu, s.ws);
    benchmark::DoNotOptimize(s.ws.M.data());
  }
}

void BM_BaselineLuSolve9(benchmark::State& st) {
  Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Random() + 9 * Eigen::Matrix<double, 9, 9>::Identity();
  Eigen::Matrix<double, 9, 1> b = Eigen::Matrix<double, 9, 1>::Ones(), x;
  for (auto _ : st) {
    x = A.partialPivLu().solve(b);
    benchmark::DoNotOptimize(x.data());
    A(0, 0) += 1e-12;
  }
}

BENCHMARK(BM_ControlStep);
BENCHMARK(BM_BaselineModelOnly);
BENCHMARK(BM_BaselineLuSolve9);

}  // namespace

BENCHMARK_MAIN();
