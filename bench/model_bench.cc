// Cost of the model functions the 50 Hz control loop calls (issue target: IGM +
// J, FKM and M + C + g together under 5 us for n = 3), with baselines measured in
// the same run: MuJoCo computing the same quantities on the same robot, and a
// plain LU solve for the FKM (what the singularity check costs on top).
//
// Run: build/release/bin/fpr-bench-model --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <Eigen/LU>
#include <random>
#include <string>

#include "fpr/model/robot_model.h"
#include "fpr/sim/mjcf.h"
#include "fpr/sim/mujoco_model.h"

namespace {

using fpr::model::RobotDescription;
using fpr::model::RobotModel;

// The prototype's parameters on n legs evenly spaced on its 0.117 m circle.
RobotDescription PrototypeWithLegs(int n) {
  RobotDescription d = fpr::model::LoadRobotDescription(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml");
  d.joints.clear();
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * 3.14159265358979323846 * i / n;
    fpr::model::JointDescription j;
    j.p_PA = 0.117 * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    j.axis_P = Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0);
    d.joints.push_back(j);
  }
  d.quadrotor_mass.assign(static_cast<std::size_t>(n), 1.2);
  d.nominal_leg_angles.assign(static_cast<std::size_t>(n), 50.0 * 3.14159265358979323846 / 180.0);
  return d;
}

struct State {
  explicit State(int n) : model(PrototypeWithLegs(n)), ws(model) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    q = model.NominalConfiguration();
    q.head<3>() << 0.2, -0.1, 1.5;
    q.segment<4>(3) << 1.0, 0.05, -0.04, 0.3;
    q.segment<4>(3).normalize();
    for (int i = 0; i < n; ++i) q(7 + i) += u(rng);
    nu.resize(model.nv());
    for (Eigen::Index k = 0; k < nu.size(); ++k) nu(k) = u(rng);
    model.ComputeKinematics(q, ws);
    v = ws.J * nu;
    nu_out.resize(model.nv());
  }
  RobotModel model;
  fpr::model::ModelWorkspace ws;
  Eigen::VectorXd q, nu, v, nu_out;
};

void BM_IgmAndJacobian(benchmark::State& st) {
  State s(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    s.model.ComputeKinematics(s.q, s.ws);
    benchmark::DoNotOptimize(s.ws.J.data());
    benchmark::ClobberMemory();
  }
}

void BM_Fkm(benchmark::State& st) {
  State s(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    const auto r = s.model.ComputeFkm(s.v, s.ws, s.nu_out);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(s.nu_out.data());
    benchmark::ClobberMemory();
  }
}

void BM_Dynamics(benchmark::State& st) {
  State s(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    s.model.ComputeDynamics(s.q, s.nu, s.ws);
    benchmark::DoNotOptimize(s.ws.M.data());
    benchmark::DoNotOptimize(s.ws.C.data());
    benchmark::ClobberMemory();
  }
}

// The target: all three, as one control step calls them.
void BM_AllThree(benchmark::State& st) {
  State s(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    s.model.ComputeKinematics(s.q, s.ws);
    const auto r = s.model.ComputeFkm(s.v, s.ws, s.nu_out);
    s.model.ComputeDynamics(s.q, s.nu, s.ws);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(s.ws.M.data());
    benchmark::ClobberMemory();
  }
}

// Baseline: the same linear solve without the singular-value margin (n = 3 only: square J).
void BM_BaselineFkmLuNoMargin(benchmark::State& st) {
  State s(3);
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(s.model.nv());
  for (auto _ : st) {
    lu.compute(s.ws.J);
    s.nu_out.noalias() = lu.solve(s.v);
    benchmark::DoNotOptimize(s.nu_out.data());
    benchmark::ClobberMemory();
  }
}

// Baseline: MuJoCo's kinematics + composite rigid body (M) + RNE (C nu + g) on
// the MJCF of the same robot: the work BM_IgmAndJacobian + BM_Dynamics do.
void BM_BaselineMujocoMassAndBias(benchmark::State& st) {
  State s(static_cast<int>(st.range(0)));
  fpr::sim::MujocoModel mj(fpr::sim::BuildPointMassMjcf(s.model.description()));
  mjModel* m = mj.model();
  mjData* d = mj.data();
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = s.q(i);
  for (int i = 0; i < m->nv; ++i) d->qvel[i] = s.nu(i);
  for (auto _ : st) {
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_crb(m, d);
    mj_comVel(m, d);
    mj_rne(m, d, 0, d->qfrc_bias);
    benchmark::DoNotOptimize(d->qM);
    benchmark::DoNotOptimize(d->qfrc_bias);
    benchmark::ClobberMemory();
  }
}

BENCHMARK(BM_IgmAndJacobian)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_Fkm)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_Dynamics)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_AllThree)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_BaselineFkmLuNoMargin);
BENCHMARK(BM_BaselineMujocoMassAndBias)->Arg(3)->Arg(4)->Arg(6);

}  // namespace

BENCHMARK_MAIN();
