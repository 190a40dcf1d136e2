#include "fpr/model/robot_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "../support/random_robot.h"

namespace fpr::model {
namespace {

RobotModel Prototype() { return RobotModel(LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"))); }
RobotModel FourLeg() { return RobotModel(LoadRobotDescription(test::SourcePath("data/robots/square-4leg.yaml"))); }

double MaxAbs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// Robots used by the property tests: both shipped files and seeded random ones.
std::vector<RobotModel> TestRobots(int n) {
  std::vector<RobotModel> robots;
  if (n == 3) robots.push_back(Prototype());
  if (n == 4) robots.push_back(FourLeg());
  std::mt19937 rng(100 + static_cast<unsigned>(n));
  for (int k = 0; k < 4; ++k) robots.emplace_back(test::RandomRobot(n, rng));
  return robots;
}

// V(q) = g0 * sum of m_k z_k over every body's centre of mass, from the bodies'
// poses alone (independent of the g vector it checks).
double PotentialEnergy(const RobotModel& model, const Eigen::VectorXd& q) {
  const RobotDescription& d = model.description();
  double V = d.platform_mass * q(2);
  for (int i = 0; i < model.num_legs(); ++i) {
    const Pose X_WL = model.LegPose(q, i);
    V += d.leg_mass * (X_WL * Eigen::Vector3d(d.leg_com_distance, 0, 0)).z();
    V += d.quadrotor_mass[static_cast<std::size_t>(i)] * (X_WL * Eigen::Vector3d(d.leg_length, 0, 0)).z();
  }
  return kGravity * V;
}

TEST(LegConvention, FiftyDegreesPointsOutwardAndDownAndMatchesEquation22) {
  const RobotModel model = Prototype();
  ModelWorkspace ws(model);
  const Eigen::VectorXd q = model.NominalConfiguration();
  model.ComputeIgm(q, ws);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d p_PA = model.description().joints[static_cast<std::size_t>(i)].p_PA;
    const Eigen::Vector3d r = p_PA.normalized();
    const Eigen::Vector3d leg = ws.p_WB.segment<3>(3 * i) - p_PA;  // platform at identity
    // l_i = cos(theta) r_i - sin(theta) z_P.
    const Eigen::Vector3d expected =
        model.description().leg_length * (std::cos(50 * kDeg) * r - std::sin(50 * kDeg) * Eigen::Vector3d::UnitZ());
    EXPECT_LT((leg - expected).norm(), 1e-12);
    EXPECT_LT(leg.z(), 0.0);     // down
    EXPECT_GT(leg.dot(r), 0.0);  // outward
    // Eq. (22): theta = arccos(r_AB . p_A / (|r_AB| |p_A|)).
    EXPECT_NEAR(std::acos(leg.dot(p_PA) / (leg.norm() * p_PA.norm())), 50 * kDeg, 1e-12);
  }
}

TEST(LegConvention, LegPoseCarriesTheQuadrotorOnItsXAxis) {
  std::mt19937 rng(11);
  for (const RobotModel& model : TestRobots(3)) {
    ModelWorkspace ws(model);
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    model.ComputeIgm(q, ws);
    for (int i = 0; i < model.num_legs(); ++i) {
      const Pose X_WL = model.LegPose(q, i);
      const Eigen::Vector3d p_LB(model.description().leg_length, 0, 0);
      EXPECT_LT((X_WL * p_LB - ws.p_WB.segment<3>(3 * i)).norm(), 1e-12);
      // y_L is the revolute axis.
      const Eigen::Vector3d axis_W =
          PlatformQuaternion(q) * model.description().joints[static_cast<std::size_t>(i)].axis_P;
      EXPECT_LT((X_WL.linear().col(1) - axis_W).norm(), 1e-12);
    }
  }
}

// Column j of J against the central difference of the IGM along the tangent
// direction e_j (q "+" e_j eps uses the exact SO(3) update of RobotModel::Integrate).
void CheckJacobianAgainstFiniteDifferences(int n) {
  std::mt19937 rng(20 + static_cast<unsigned>(n));
  int checked = 0;
  for (const RobotModel& model : TestRobots(n)) {
    ModelWorkspace ws(model), ws_p(model), ws_m(model);
    for (int k = 0; k < 25; ++k) {
      const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
      model.ComputeKinematics(q, ws);
      Eigen::VectorXd qp(model.nq()), qm(model.nq());
      const double eps = 1e-6;
      for (int j = 0; j < model.nv(); ++j) {
        const Eigen::VectorXd e = Eigen::VectorXd::Unit(model.nv(), j);
        model.Integrate(q, e, eps, qp);
        model.Integrate(q, e, -eps, qm);
        model.ComputeIgm(qp, ws_p);
        model.ComputeIgm(qm, ws_m);
        const Eigen::VectorXd fd = (ws_p.p_WB - ws_m.p_WB) / (2 * eps);
        EXPECT_LT((fd - ws.J.col(j)).cwiseAbs().maxCoeff(), 1e-8) << "n=" << n << " column " << j;
      }
      ++checked;
    }
  }
  EXPECT_GE(checked, 100);
}

TEST(Jacobian, MatchesFiniteDifferencesOfTheIgmForThreeLegs) { CheckJacobianAgainstFiniteDifferences(3); }
TEST(Jacobian, MatchesFiniteDifferencesOfTheIgmForFourLegs) { CheckJacobianAgainstFiniteDifferences(4); }

TEST(Jacobian, KinematicsAndIgmAgree) {
  std::mt19937 rng(12);
  const RobotModel model = FourLeg();
  ModelWorkspace a(model), b(model);
  const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
  model.ComputeIgm(q, a);
  model.ComputeKinematics(q, b);
  EXPECT_LT((a.p_WB - b.p_WB).norm(), 1e-14);
}

TEST(Fkm, RecoversTheRobotVelocityForThreeAndMoreLegs) {
  std::mt19937 rng(30);
  for (int n : {3, 4, 6}) {
    for (const RobotModel& model : TestRobots(n)) {
      ModelWorkspace ws(model);
      for (int k = 0; k < 10; ++k) {
        Eigen::VectorXd q = test::RandomConfiguration(model, rng);
        const Eigen::VectorXd nu = test::RandomVelocity(model, rng);
        model.ComputeKinematics(q, ws);
        const Eigen::VectorXd v = ws.J * nu;
        Eigen::VectorXd nu_back(model.nv());
        const FkmResult r = model.ComputeFkm(v, ws, nu_back);
        ASSERT_TRUE(r.ok()) << "sigma_min " << r.sigma_min;
        EXPECT_LT((nu_back - nu).norm(), 1e-9 * (1.0 + 1.0 / r.sigma_min));
      }
    }
  }
}

TEST(Fkm, SigmaMinEqualsTheSvdsSmallestSingularValue) {
  std::mt19937 rng(32);
  for (int n : {3, 4, 6}) {
    for (const RobotModel& model : TestRobots(n)) {
      ModelWorkspace ws(model);
      for (int k = 0; k < 10; ++k) {
        Eigen::VectorXd q = test::RandomConfiguration(model, rng);
        if (k == 0) q.tail(n).setConstant(0.05);  // close to the in-plane singularity
        model.ComputeKinematics(q, ws);
        Eigen::VectorXd nu(model.nv());
        const FkmResult r = model.ComputeFkm(Eigen::VectorXd::Zero(3 * n), ws, nu);
        const double reference = Eigen::JacobiSVD<Eigen::MatrixXd>(ws.J).singularValues().minCoeff();
        EXPECT_NEAR(r.sigma_min, reference, 1e-10 + 1e-9 * reference) << "n=" << n;
      }
    }
  }
}

TEST(SmallestEigenvalueOfTridiagonal, MatchesEigensFullSolver) {
  std::mt19937 rng(33);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int size : {1, 2, 3, 9, 16}) {
    for (int k = 0; k < 50; ++k) {
      Eigen::VectorXd d(size), e(std::max(size - 1, 0));
      for (int i = 0; i < size; ++i) d(i) = 3 * u(rng);
      for (int i = 0; i + 1 < size; ++i) e(i) = (k % 5 == 0 && i % 2 == 0) ? 0.0 : u(rng);  // some split matrices
      Eigen::MatrixXd T = d.asDiagonal();
      for (int i = 0; i + 1 < size; ++i) T(i, i + 1) = T(i + 1, i) = e(i);
      const double reference = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(T).eigenvalues()(0);
      EXPECT_NEAR(SmallestEigenvalueOfTridiagonal(d, e), reference, 1e-12) << "size " << size;
    }
  }
  // Repeated smallest eigenvalue (identity) and a zero eigenvalue.
  EXPECT_NEAR(SmallestEigenvalueOfTridiagonal(Eigen::VectorXd::Ones(5), Eigen::VectorXd::Zero(4)), 1.0, 1e-14);
  Eigen::VectorXd d(2), e(1);
  d << 1, 1;
  e << 1;  // [[1, 1], [1, 1]] has eigenvalues 0 and 2
  EXPECT_NEAR(SmallestEigenvalueOfTridiagonal(d, e), 0.0, 1e-14);
}

TEST(Fkm, LeastSquaresForRedundantLegs) {
  // n = 4: v_WB has 12 entries for 10 unknowns. A v with a component outside
  // J's range is projected: the result minimizes |J nu - v|.
  std::mt19937 rng(31);
  const RobotModel model = FourLeg();
  ModelWorkspace ws(model);
  const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
  model.ComputeKinematics(q, ws);
  Eigen::VectorXd v = Eigen::VectorXd::Random(12);
  Eigen::VectorXd nu(model.nv());
  ASSERT_TRUE(model.ComputeFkm(v, ws, nu).ok());
  const Eigen::VectorXd reference = ws.J.colPivHouseholderQr().solve(v);
  EXPECT_LT((nu - reference).norm(), 1e-9);
}

TEST(Fkm, LegsInThePlatformPlaneAreSingular) {
  // With theta_i = 0 the legs lie in the platform plane: tilting the platform
  // while every leg counter-rotates leaves all quadrotors still, so J has a
  // null space and the FKM must say so instead of amplifying noise.
  const RobotModel model = Prototype();
  ModelWorkspace ws(model);
  Eigen::VectorXd q = model.NominalConfiguration();
  q.tail(3).setZero();
  model.ComputeKinematics(q, ws);
  Eigen::VectorXd nu(model.nv());
  const FkmResult r = model.ComputeFkm(Eigen::VectorXd::Zero(9), ws, nu);
  EXPECT_EQ(r.status, FkmResult::Status::kSingular);
  EXPECT_LT(r.sigma_min, 1e-12);
  EXPECT_TRUE(nu.allFinite());

  // And near it, sigma_min shrinks continuously and crosses the margin.
  q.tail(3).setConstant(50 * kDeg);
  model.ComputeKinematics(q, ws);
  const double at_nominal = model.ComputeFkm(Eigen::VectorXd::Zero(9), ws, nu).sigma_min;
  q.tail(3).setConstant(2 * kDeg);
  model.ComputeKinematics(q, ws);
  const FkmResult near = model.ComputeFkm(Eigen::VectorXd::Zero(9), ws, nu);
  EXPECT_LT(near.sigma_min, at_nominal);
  EXPECT_EQ(near.status, FkmResult::Status::kSingular);
}

TEST(ActuationWrench, IsPowerConsistent) {
  // Eq. (8): the power of the thrusts on the quadrotors equals tau^T nu.
  std::mt19937 rng(40);
  const RobotModel model = FourLeg();
  ModelWorkspace ws(model);
  const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
  const Eigen::VectorXd nu = test::RandomVelocity(model, rng);
  const Eigen::VectorXd f = Eigen::VectorXd::Random(12) * 10;
  model.ComputeKinematics(q, ws);
  Eigen::VectorXd tau(model.nv());
  RobotModel::ActuationWrench(ws.J, f, tau);
  EXPECT_NEAR(tau.dot(nu), f.dot(ws.J * nu), 1e-10);
}

void CheckSkewProperty(int n) {
  std::mt19937 rng(50 + static_cast<unsigned>(n));
  int checked = 0;
  for (const RobotModel& model : TestRobots(n)) {
    ModelWorkspace ws(model), ws_p(model), ws_m(model);
    for (int k = 0; k < 25; ++k) {
      const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
      const Eigen::VectorXd nu = test::RandomVelocity(model, rng);
      model.ComputeDynamics(q, nu, ws);
      // Mdot along nu by central differences.
      const double eps = 1e-6;
      Eigen::VectorXd qp(model.nq()), qm(model.nq());
      model.Integrate(q, nu, eps, qp);
      model.Integrate(q, nu, -eps, qm);
      model.ComputeDynamics(qp, nu, ws_p);
      model.ComputeDynamics(qm, nu, ws_m);
      const Eigen::MatrixXd Mdot = (ws_p.M - ws_m.M) / (2 * eps);
      const Eigen::MatrixXd N = Mdot - 2 * ws.C;
      EXPECT_LT(MaxAbs(N + N.transpose()), 1e-7 * (1.0 + MaxAbs(Mdot))) << "n=" << n;
      // M is symmetric positive definite.
      EXPECT_LT(MaxAbs(ws.M - ws.M.transpose()), 1e-14 * MaxAbs(ws.M));
      EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(ws.M).info(), Eigen::Success);
      ++checked;
    }
  }
  EXPECT_GE(checked, 100);
}

TEST(Dynamics, MdotMinusTwoCIsSkewSymmetricForThreeLegs) { CheckSkewProperty(3); }
TEST(Dynamics, MdotMinusTwoCIsSkewSymmetricForFourLegs) { CheckSkewProperty(4); }

TEST(Dynamics, GravityIsTheGradientOfThePotential) {
  // g = dV/dq along each tangent direction.
  std::mt19937 rng(60);
  for (const RobotModel& model : TestRobots(3)) {
    ModelWorkspace ws(model);
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    model.ComputeDynamics(q, Eigen::VectorXd::Zero(model.nv()), ws);
    Eigen::VectorXd qp(model.nq()), qm(model.nq());
    for (int j = 0; j < model.nv(); ++j) {
      const Eigen::VectorXd e = Eigen::VectorXd::Unit(model.nv(), j);
      model.Integrate(q, e, 1e-6, qp);
      model.Integrate(q, e, -1e-6, qm);
      EXPECT_NEAR((PotentialEnergy(model, qp) - PotentialEnergy(model, qm)) / 2e-6, ws.g(j), 1e-6) << "column " << j;
    }
  }
}

// State derivative for RK4: qdot from nu (quaternion 1/2 q (x) [0, w]), and
// nudot = M^-1 (-C nu - g) with optional gravity.
struct Rk4Integrator {
  const RobotModel& model;
  bool gravity;
  ModelWorkspace ws;
  explicit Rk4Integrator(const RobotModel& m, bool with_gravity) : model(m), gravity(with_gravity), ws(m) {}

  void Derivative(const Eigen::VectorXd& x, Eigen::VectorXd& dx) {
    const int nq = model.nq();
    const Eigen::VectorXd q = x.head(nq);
    const Eigen::VectorXd nu = x.tail(model.nv());
    model.ComputeDynamics(q, nu, ws);
    Eigen::VectorXd rhs = -ws.C * nu;
    if (gravity) rhs -= ws.g;
    dx.resize(x.size());
    dx.head<3>() = nu.head<3>();
    const Eigen::Quaterniond quat(q(3), q(4), q(5), q(6));
    const Eigen::Quaterniond w(0, nu(3), nu(4), nu(5));
    const Eigen::Quaterniond qd = quat * w;
    dx.segment<4>(3) << 0.5 * qd.w(), 0.5 * qd.x(), 0.5 * qd.y(), 0.5 * qd.z();
    dx.segment(7, model.num_legs()) = nu.tail(model.num_legs());
    dx.tail(model.nv()) = ws.M.llt().solve(rhs);
  }

  void Step(Eigen::VectorXd& x, double dt) {
    Eigen::VectorXd k1, k2, k3, k4;
    Derivative(x, k1);
    Derivative(x + 0.5 * dt * k1, k2);
    Derivative(x + 0.5 * dt * k2, k3);
    Derivative(x + dt * k3, k4);
    x += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    x.segment<4>(3).normalize();
  }

  double Energy(const Eigen::VectorXd& x) {
    const Eigen::VectorXd q = x.head(model.nq());
    const Eigen::VectorXd nu = x.tail(model.nv());
    model.ComputeDynamics(q, nu, ws);
    double E = RobotModel::KineticEnergy(nu, ws);
    if (gravity) E += PotentialEnergy(model, q);
    return E;
  }
};

void CheckEnergyConservation(const RobotModel& model, bool gravity, double tolerance) {
  std::mt19937 rng(70);
  Rk4Integrator rk4(model, gravity);
  Eigen::VectorXd x(model.nq() + model.nv());
  x.head(model.nq()) = model.NominalConfiguration();
  x.tail(model.nv()) = test::RandomVelocity(model, rng, 1.0);
  const double E0 = rk4.Energy(x);
  // RK4's own truncation error must stay well below the bound: at 1 ms it
  // alone drifts ~1.3e-6 for these velocities, at 0.5 ms ~16 times less.
  const double dt = 5e-4;
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {  // 5 s
    rk4.Step(x, dt);
    if (k % 100 == 0) worst = std::max(worst, std::abs(rk4.Energy(x) - E0) / std::abs(E0));
  }
  worst = std::max(worst, std::abs(rk4.Energy(x) - E0) / std::abs(E0));
  EXPECT_LT(worst, tolerance) << "relative energy drift over 5 s";
  std::printf("%s, %s: worst relative energy drift over 5 s: %.3g\n", model.description().name.c_str(),
              gravity ? "with gravity" : "torque-free", worst);
  // The motion was not trivial: the legs moved.
  EXPECT_GT((x.segment(7, model.num_legs()) - model.NominalConfiguration().tail(model.num_legs())).norm(), 0.1);
}

TEST(Dynamics, TorqueFreeMotionConservesKineticEnergy) {
  CheckEnergyConservation(Prototype(), false, 1e-6);
  CheckEnergyConservation(FourLeg(), false, 1e-6);
}

TEST(Dynamics, MotionUnderGravityConservesTotalEnergy) { CheckEnergyConservation(Prototype(), true, 1e-6); }

TEST(Integrate, ComposesThePlatformRotationOnTheRight) {
  // w_WP_P is in P: q_WP(t + dt) = q_WP * exp(w dt), not exp(w dt) * q_WP.
  const RobotModel model = Prototype();
  Eigen::VectorXd q = model.NominalConfiguration(PoseFromPositionQuaternion(
      Eigen::Vector3d::Zero(),
      Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * std::numbers::pi, Eigen::Vector3d::UnitZ()))));
  Eigen::VectorXd nu = Eigen::VectorXd::Zero(model.nv());
  nu(3) = 0.1;  // about P's x, which is W's y after the yaw of 90 degrees
  model.Integrate(q, nu, 1.0, q);
  const Eigen::Quaterniond expected =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY())) *
      Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * std::numbers::pi, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(PlatformQuaternion(q).angularDistance(expected), 1e-12);
}

}  // namespace
}  // namespace fpr::model
