// The wrench observer (eq. 9) and the impedance law (eq. 10-12) in closed
// loop with MuJoCo as the plant: MuJoCo integrates the robot generated from
// the same robot file with its own algorithms, the quadrotors' thrust forces
// and the external wrench are applied as forces on its bodies, and the law
// sees MuJoCo's state at 50 Hz (ground-truth feedback).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../support/random_robot.h"
#include "fpr/control/impedance_controller.h"
#include "fpr/control/wrench_observer.h"
#include "fpr/model/robot_model.h"
#include "fpr/model/statics.h"
#include "fpr/sim/mjcf.h"
#include "fpr/sim/mujoco_model.h"

namespace fpr::control {
namespace {

// MuJoCo's robot with ideal thrust forces: f_i at the quadrotor bodies, and
// an external wrench: a force and moment on the platform (moment given in P)
// and torques on the leg hinges.
class Plant {
 public:
  explicit Plant(const model::RobotModel& model)
      : model_(model), mj_(sim::BuildPointMassMjcf(model.description())), q_(model.nq()), nu_(model.nv()) {
    for (int i = 0; i < model.num_legs(); ++i) {
      quad_body_.push_back(mj_name2id(mj_.model(), mjOBJ_BODY, ("quadrotor" + std::to_string(i)).c_str()));
    }
    platform_body_ = mj_name2id(mj_.model(), mjOBJ_BODY, "platform");
  }
  void SetState(const Eigen::VectorXd& q, const Eigen::VectorXd& nu) {
    for (int i = 0; i < model_.nq(); ++i) mj_.data()->qpos[i] = q(i);
    for (int i = 0; i < model_.nv(); ++i) mj_.data()->qvel[i] = nu(i);
    mj_forward(mj_.model(), mj_.data());
  }
  const Eigen::VectorXd& q() {
    for (int i = 0; i < model_.nq(); ++i) q_(i) = mj_.data()->qpos[i];
    return q_;
  }
  const Eigen::VectorXd& nu() {
    for (int i = 0; i < model_.nv(); ++i) nu_(i) = mj_.data()->qvel[i];
    return nu_;
  }
  // Holds f and the external generalized wrench tau_e for `seconds`.
  void Run(const Eigen::VectorXd& f, const Eigen::VectorXd& tau_e, double seconds) {
    mjData* d = mj_.data();
    const int steps = static_cast<int>(std::lround(seconds / mj_.model()->opt.timestep));
    for (int s = 0; s < steps; ++s) {
      mju_zero(d->xfrc_applied, 6 * mj_.model()->nbody);
      mju_zero(d->qfrc_applied, mj_.model()->nv);
      for (int i = 0; i < model_.num_legs(); ++i) {
        for (int k = 0; k < 3; ++k) d->xfrc_applied[6 * quad_body_[i] + k] = f(3 * i + k);
      }
      // Platform: force in W, moment given in P (as the generalized wrench
      // has it) turned into W with the current attitude.
      const Eigen::Vector3d m_W = model::PlatformQuaternion(q()) * Eigen::Vector3d(tau_e.segment<3>(3));
      for (int k = 0; k < 3; ++k) {
        d->xfrc_applied[6 * platform_body_ + k] = tau_e(k);
        d->xfrc_applied[6 * platform_body_ + 3 + k] = m_W(k);
      }
      for (int i = 0; i < model_.num_legs(); ++i) d->qfrc_applied[6 + i] = tau_e(6 + i);
      mj_step(mj_.model(), mj_.data());
    }
  }

 private:
  const model::RobotModel& model_;
  sim::MujocoModel mj_;
  std::vector<int> quad_body_;
  int platform_body_ = 0;
  Eigen::VectorXd q_, nu_;
};

struct LoopResult {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> estimate, q;
  Eigen::VectorXd q_d;
};

// 50 Hz ground-truth loop: observer, then law, forces held until the next step.
LoopResult Fly(const model::RobotModel& model, const Eigen::VectorXd& q0, const Eigen::VectorXd& q_d,
               const Eigen::VectorXd& tau_e, double seconds, bool feed_back_estimate = true) {
  Plant plant(model);
  plant.SetState(q0, Eigen::VectorXd::Zero(model.nv()));
  model::ModelWorkspace ws(model);
  WrenchObserver observer(model, ObserverGains{});
  ImpedanceController law(model, ImpedanceGains{});
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv());
  Eigen::VectorXd tau = zero, f = Eigen::VectorXd::Zero(3 * model.num_legs());
  LoopResult r;
  r.q_d = q_d;
  const TimeNs step = 20'000'000;
  for (TimeNs t = 0; SecondsFromNs(t) <= seconds; t += step) {
    const Eigen::VectorXd q = plant.q(), nu = plant.nu();
    model.ComputeKinematics(q, ws);
    model.ComputeDynamics(q, nu, ws);
    const Eigen::VectorXd& est = observer.Update(t, nu, ws, tau);
    EXPECT_EQ(law.Compute(q, nu, ws, q_d, zero, zero, feed_back_estimate ? est : zero, zero), ControlStatus::kOk);
    f = law.thrust_forces();
    model::RobotModel::ActuationWrench(ws.J, f, tau);  // applied until the next step
    r.t.push_back(SecondsFromNs(t));
    r.estimate.push_back(est);
    r.q.push_back(q);
    plant.Run(f, tau_e, SecondsFromNs(step));
  }
  return r;
}

model::RobotModel Prototype() {
  return model::RobotModel(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
}

Eigen::VectorXd Hover(const model::RobotModel& model) {
  return model.NominalConfiguration(
      PoseFromPositionQuaternion(Eigen::Vector3d(0, 0, 1.5), Eigen::Quaterniond::Identity()));
}

TEST(WrenchObserver, RecoversAConstantExternalWrenchOnEachAxis) {
  const model::RobotModel model = Prototype();
  const Eigen::VectorXd q0 = Hover(model);
  const ObserverGains gains;
  for (int axis = 0; axis < model.nv(); ++axis) {
    Eigen::VectorXd tau_e = Eigen::VectorXd::Zero(model.nv());
    tau_e(axis) = axis < 3 ? 2.0 : 0.3;  // N, N m
    const LoopResult r = Fly(model, q0, q0, tau_e, 4.0);
    const double k = axis < 3 ? gains.position : axis < 6 ? gains.orientation : gains.leg;
    // A first-order filter of the true wrench (eq. 9): 1 - exp(-K_O t).
    double worst_shape = 0, at3 = 0, worst_cross = 0;
    for (std::size_t s = 0; s < r.t.size(); ++s) {
      const double expected = tau_e(axis) * (1 - std::exp(-k * r.t[s]));
      worst_shape = std::max(worst_shape, std::abs(r.estimate[s](axis) - expected) / std::abs(tau_e(axis)));
      Eigen::VectorXd others = r.estimate[s];
      others(axis) = 0;
      if (r.t[s] >= 3.0) worst_cross = std::max(worst_cross, others.cwiseAbs().maxCoeff() / std::abs(tau_e(axis)));
      if (std::abs(r.t[s] - 3.0) < 1e-9) at3 = std::abs(r.estimate[s](axis) - tau_e(axis)) / std::abs(tau_e(axis));
    }
    std::printf(
        "axis %d: K_O %.0f, error at 3 s %.2f %% (first-order filter: %.2f %%), off the response %.2f %%, "
        "other axes %.2f %%\n",
        axis, k, 100 * at3, 100 * std::exp(-3 * k), 100 * worst_shape, 100 * worst_cross);
    EXPECT_LT(worst_shape, 0.02) << "axis " << axis;
    EXPECT_LT(worst_cross, 0.02) << "axis " << axis;
    // The bound, 5 % after 3 s; with K_O = 1 it is the first-order
    // filter's own exp(-3) = 4.98 %, so the observer must follow the ideal
    // response closely to meet it.
    EXPECT_LT(at3, 0.05) << "axis " << axis;
  }
}

// The observer while the robot moves: the legs swing at 1-2 rad/s (the law
// tracks a 1.5 Hz leg-angle sine with its feed-forward) and the platform
// sways, under a constant external wrench. At hover nu vanishes and a wrong
// Coriolis term is invisible; here C nu and C^T nu differ, so eq. 9's C^T
// (which dP/dt = C^T nu - g + tau + tau_e needs) is checked against MuJoCo's
// own integration: with C nu in its place the error is 7.6 N (measured). The loop runs at 500 Hz so that the rectangle
// rule's own error stays well below the bound.
TEST(WrenchObserver, RecoversTheExternalWrenchWhileTheLegsSwing) {
  const model::RobotModel model = Prototype();
  const int n = model.num_legs();
  const Eigen::VectorXd q0 = Hover(model);
  Eigen::VectorXd tau_e = Eigen::VectorXd::Zero(model.nv());
  tau_e.head<3>() << 1.0, -1.5, 2.0;
  tau_e.segment<3>(3) << 0.1, -0.05, 0.08;
  tau_e.tail(n) << 0.2, -0.1, 0.15;
  Plant plant(model);
  const double w = 2 * M_PI * 1.5, amp = 12 * kDeg;  // thetadot up to 2 rad/s
  const auto leg_d = [&](double t, int i, int order) {
    const double ph = w * t + 2.0 * i;
    if (order == 0) return q0(7 + i) + amp * std::sin(ph);
    if (order == 1) return amp * w * std::cos(ph);
    return -amp * w * w * std::sin(ph);
  };
  Eigen::VectorXd nu0 = Eigen::VectorXd::Zero(model.nv());
  for (int i = 0; i < n; ++i) nu0(6 + i) = leg_d(0, i, 1);
  plant.SetState(q0, nu0);
  model::ModelWorkspace ws(model);
  WrenchObserver observer(model, ObserverGains{});
  ImpedanceController law(model, ImpedanceGains{});
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv());
  Eigen::VectorXd tau = zero, q_d = q0, nu_d = zero, nudot_d = zero;
  const TimeNs step = 2'000'000;  // 500 Hz
  double worst = 0, max_leg_rate = 0, max_coriolis = 0;
  for (TimeNs t = 0; SecondsFromNs(t) <= 8.0; t += step) {
    const double ts = SecondsFromNs(t);
    const Eigen::VectorXd q = plant.q(), nu = plant.nu();
    model.ComputeKinematics(q, ws);
    model.ComputeDynamics(q, nu, ws);
    const Eigen::VectorXd& est = observer.Update(t, nu, ws, tau);
    for (int i = 0; i < n; ++i) {
      q_d(7 + i) = leg_d(ts, i, 0);
      nu_d(6 + i) = leg_d(ts, i, 1);
      nudot_d(6 + i) = leg_d(ts, i, 2);
    }
    ASSERT_EQ(law.Compute(q, nu, ws, q_d, nu_d, nudot_d, est, zero), ControlStatus::kOk);
    model::RobotModel::ActuationWrench(ws.J, law.thrust_forces(), tau);
    if (ts >= 4.0) {  // the first-order response settled (K_O >= 1: e^-4)
      worst = std::max(worst, (est - tau_e).cwiseAbs().maxCoeff());
      max_leg_rate = std::max(max_leg_rate, nu.tail(n).cwiseAbs().maxCoeff());
      max_coriolis = std::max(max_coriolis, ((ws.C - ws.C.transpose()) * nu).cwiseAbs().maxCoeff());
    }
    plant.Run(law.thrust_forces(), tau_e, SecondsFromNs(step));
  }
  std::printf("legs swinging at up to %.2f rad/s (|(C - C^T) nu| up to %.2f): observer error %.3f (N, N m) after 4 s\n",
              max_leg_rate, max_coriolis, worst);
  EXPECT_GT(max_leg_rate, 1.0);
  EXPECT_LT(worst, 0.1);
}

TEST(ImpedanceController, HoverHoldsPositionAndConfiguration) {
  const model::RobotModel model = Prototype();
  const Eigen::VectorXd q_d = Hover(model);
  // Start off: 5 cm, 3 degrees of roll, one leg at 45 degrees.
  Eigen::VectorXd q0 = q_d;
  q0.head<3>() += Eigen::Vector3d(0.05, -0.03, 0.02);
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d::UnitX()));
  q0.segment<4>(3) << tilt.w(), tilt.x(), tilt.y(), tilt.z();
  q0(7) = 45 * kDeg;
  const LoopResult r = Fly(model, q0, q_d, Eigen::VectorXd::Zero(model.nv()), 10.0);
  Eigen::VectorXd eps(model.nv());
  double pos = 0, rot = 0, leg = 0;
  int n = 0;
  for (std::size_t s = 0; s < r.t.size(); ++s) {
    if (r.t[s] < 5.0) continue;
    PoseError(q_d, r.q[s], eps);
    pos += eps.head<3>().squaredNorm();
    rot += eps.segment<3>(3).squaredNorm();
    leg += eps.tail(model.num_legs()).squaredNorm() / model.num_legs();
    ++n;
  }
  pos = std::sqrt(pos / n);
  rot = std::sqrt(rot / n) / kDeg;
  leg = std::sqrt(leg / n) / kDeg;
  std::printf("after 5 s: position %.2g m, rotation %.2g deg, legs %.2g deg RMS\n", pos, rot, leg);
  EXPECT_LT(pos, 1e-3);
  EXPECT_LT(rot, 0.1);
  EXPECT_LT(leg, 0.1);
}

}  // namespace
}  // namespace fpr::control
