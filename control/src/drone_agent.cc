#include "fpr/control/drone_agent.h"

#include "fpr/control/centralized_controller.h"

#include <algorithm>
#include <cmath>

namespace fpr::control {

ImpedanceGains VelocityLevel(ImpedanceGains g) {
  g.position_stiffness.setZero();
  g.orientation_stiffness.z() = 0;
  return g;
}

DroneAgentConfig AgentConfigFor(const model::RobotDescription& robot) {
  return DroneAgentConfig::FromController(ControllerConfigFor(robot));
}

DroneAgentConfig DroneAgentConfig::FromController(const CentralizedControllerConfig& c) {
  DroneAgentConfig a;
  a.impedance = VelocityLevel(c.impedance);
  a.observer = c.observer;
  a.limits = c.limits;
  a.thrust_curve_factor = c.thrust_curve_factor;
  a.use_wrench_estimate = c.use_wrench_estimate;
  return a;
}

void FlatReferenceFromWorld(const ControlReference& w, ControlReference& h) {
  const int n = static_cast<int>(w.q_d.size()) - 7;
  const Eigen::Vector3d rpy = RollPitchYawFromRotation(model::PlatformQuaternion(w.q_d).toRotationMatrix());
  const Eigen::Matrix3d R_HW = Eigen::AngleAxisd(-rpy.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Quaterniond q_HP(RotationFromRollPitchYaw(Eigen::Vector3d(rpy.x(), rpy.y(), 0.0)));
  h.q_d.head<3>().setZero();
  h.q_d.segment<4>(3) << q_HP.w(), q_HP.x(), q_HP.y(), q_HP.z();
  h.q_d.tail(n) = w.q_d.tail(n);
  h.nu_d = w.nu_d;
  h.nudot_d = w.nudot_d;
  h.tau_e_d = w.tau_e_d;
  h.nu_d.head<3>() = R_HW * w.nu_d.head<3>();  // angular parts are in P already
  h.nudot_d.head<3>() = R_HW * w.nudot_d.head<3>();
  h.tau_e_d.head<3>() = R_HW * w.tau_e_d.head<3>();
}

DroneAgent::DroneAgent(const model::RobotModel& model, int drone, const DroneAgentConfig& config)
    : model_(model),
      drone_(drone),
      n_(model.num_legs()),
      config_(config),
      ws_(model),
      observer_(model, config.observer),
      law_(model, config.impedance),
      curve_{config.limits.max_thrust_n, config.thrust_curve_factor},
      peers_(static_cast<std::size_t>(model.num_legs())),
      has_peer_(static_cast<std::size_t>(model.num_legs()), false),
      fresh_(static_cast<std::size_t>(model.num_legs()), false),
      q_(model.nq()),
      nu_(Eigen::VectorXd::Zero(model.nv())),
      theta_(model.num_legs()),
      v_H_(3 * model.num_legs()),
      leg_rate_correction_(Eigen::VectorXd::Zero(model.num_legs())),
      f_applied_(3 * model.num_legs()),
      tau_(model.nv()),
      zero_(Eigen::VectorXd::Zero(model.nv())),
      f_last_(Eigen::VectorXd::Zero(3 * model.num_legs())) {
  if (drone < 0 || drone >= n_) throw std::invalid_argument("DroneAgent: no drone " + std::to_string(drone));
  zeta_.drone = drone;
  // Before any operator command: hold the nominal configuration, level, still.
  ControlReference world;
  world.q_d = model.NominalConfiguration();
  world.nu_d = world.nudot_d = world.tau_e_d = Eigen::VectorXd::Zero(model.nv());
  operator_.reference = world;
  FlatReferenceFromWorld(world, operator_.reference);
  held_ = failsafe_ref_ = limited_ = operator_.reference;
  nominal_legs_ = world.q_d.tail(n_);
}

void DroneAgent::ReceiveOperator(const OperatorCommand& command) {
  if (has_operator_ && command.t_ns <= operator_.t_ns) return;  // late or repeated
  if (command.reference.q_d.size() != model_.nq() || command.reference.nu_d.size() != model_.nv() ||
      command.reference.nudot_d.size() != model_.nv() || command.reference.tau_e_d.size() != model_.nv()) {
    return;  // malformed: sizes of another robot
  }
  operator_ = command;
  has_operator_ = true;
}

ControlStatus DroneAgent::Step(TimeNs t_ns, const DroneMeasurement& m) {
  const bool stale = !has_operator_ || SecondsFromNs(t_ns - operator_.t_ns) > config_.operator_timeout_s;
  if (!stale) return Step(t_ns, m, operator_.reference);
  held_.q_d = operator_.reference.q_d;
  held_.nu_d.setZero();
  held_.nudot_d.setZero();
  held_.tau_e_d = operator_.reference.tau_e_d;
  ++operator_stale_steps_;
  const ControlStatus status = Step(t_ns, m, held_);
  mode_.operator_stale = true;
  return status;
}

void DroneAgent::Receive(const InformationVector& zeta) {
  if (zeta.drone < 0 || zeta.drone >= n_ || zeta.drone == drone_) return;
  const std::size_t j = static_cast<std::size_t>(zeta.drone);
  if (has_peer_[j] && zeta.t_ns <= peers_[j].t_ns) return;  // late or repeated
  peers_[j] = zeta;
  has_peer_[j] = true;
}

ControlStatus DroneAgent::Step(TimeNs t_ns, const DroneMeasurement& m, const ControlReference& ref_in) {
  mode_ = AgentMode{};
  UpdateModes(t_ns, m);
  const ControlReference& ref = LimitedReference(ref_in);
  Reconstruct(t_ns, m, ref);
  const ControlStatus status = ObserveAndControl(t_ns, ref);
  if (status != ControlStatus::kOk) return status;
  CommandAndShare(t_ns, m);
  return status;
}

void DroneAgent::UpdateModes(TimeNs t_ns, const DroneMeasurement& m) {
  // Camera loss (the filter reports the marker lost): its prediction is
  // used as it comes (the gyro's rotation, the leg-circle velocity model's
  // position); the failsafe after camera_hold_s.
  if (m.relative_pose_tracking) {
    lost_ = false;
  } else {
    if (!lost_) {
      lost_ = true;
      lost_since_ns_ = t_ns;
    }
    mode_.holding = true;
    ++holding_steps_;
    if (SecondsFromNs(t_ns - lost_since_ns_) > config_.camera_hold_s) own_failsafe_ = true;
  }
  // Peers' freshness (the non-communicating mode for stale ones).
  const double timeout = config_.peer_timeout_s;
  for (int j = 0; j < n_; ++j) {
    const std::size_t k = static_cast<std::size_t>(j);
    if (j == drone_) {
      fresh_[k] = true;
      continue;
    }
    fresh_[k] = has_peer_[k] && SecondsFromNs(t_ns - peers_[k].t_ns) <= timeout;
    if (!fresh_[k]) {
      ++stale_steps_;
      ++mode_.stale_peers;
    } else if (peers_[k].failsafe) {
      failsafe_ = true;
    }
  }
  failsafe_ = failsafe_ || own_failsafe_;
  mode_.failsafe = failsafe_;
  mode_.landing = landing_;
  if (failsafe_) ++failsafe_steps_;
}

const ControlReference& DroneAgent::LimitedReference(const ControlReference& ref_in) {
  // The failsafe, latched until the flight ends (a landing, as an
  // autopilot's failsafe is): level, legs back to nominal (where the marker
  // is in view), straight down, no force.
  if (descending()) {
    failsafe_ref_.q_d.head<3>() = ref_in.q_d.head<3>();
    failsafe_ref_.q_d.segment<4>(3) << 1, 0, 0, 0;
    failsafe_ref_.q_d.tail(n_) = nominal_legs_;
    failsafe_ref_.nu_d.setZero();
    failsafe_ref_.nu_d(2) = -config_.failsafe_descent_m_s;
    failsafe_ref_.nudot_d.setZero();
    failsafe_ref_.tau_e_d.setZero();
  }
  const ControlReference* ref = descending() ? &failsafe_ref_ : &ref_in;
  // The robot file's leg-angle limits hold whatever the reference asks.
  const model::RobotDescription& robot = model_.description();
  for (int j = 0; j < n_; ++j) {
    const double theta_d = ref->q_d(7 + j);
    if (theta_d >= robot.leg_angle_min && theta_d <= robot.leg_angle_max) continue;
    if (!mode_.legs_limited) {
      limited_ = *ref;  // sized at construction: the copy does not allocate
      ref = &limited_;
      mode_.legs_limited = true;
      ++leg_limited_steps_;
    }
    limited_.q_d(7 + j) = std::clamp(theta_d, robot.leg_angle_min, robot.leg_angle_max);
    limited_.nu_d(6 + j) = limited_.nudot_d(6 + j) = 0;
  }
  return *ref;
}

void DroneAgent::Reconstruct(TimeNs t_ns, const DroneMeasurement& m, const ControlReference& ref) {
  // Own reconstruction (eq. 22-26).
  const Pose& X_PB = m.X_PB;
  const model::JointDescription& joint = model_.description().joints[static_cast<std::size_t>(drone_)];
  own_.theta = estimation::LegAngle(joint, X_PB.translation());
  const Eigen::Vector2d rp = estimation::PlatformRollPitch(m.rpy_O.x(), m.rpy_O.y(), X_PB.linear());
  own_.X_HB = estimation::BodyInPlatformFlatFrame(rp, X_PB);
  own_.v_H = estimation::VelocityInPlatformFlatFrame(own_.X_HB, m.v_WB_B);
  own_.thetadot = estimation::LegRate(joint, X_PB.translation(), m.v_PB_P);
  const Eigen::Matrix3d R_HP = estimation::FlatFromPlatform(rp);
  const Eigen::Quaterniond q_HP(R_HP);
  own_.q_HB = Eigen::Quaterniond(own_.X_HB.linear());

  // The robot's configuration in H: the platform at H's origin with H's yaw
  // (position and yaw are what no drone observes), the legs from the peers.
  for (int j = 0; j < n_; ++j) {
    const std::size_t k = static_cast<std::size_t>(j);
    theta_(j) = j == drone_ ? own_.theta : fresh_[k] ? peers_[k].theta : ref.q_d(7 + j);
  }
  q_.head<3>().setZero();
  q_.segment<4>(3) << q_HP.w(), q_HP.x(), q_HP.y(), q_HP.z();
  q_.tail(n_) = theta_;
  model_.ComputeKinematics(q_, ws_);
  // Every quadrotor's velocity in H: its own, the peers' shared ones, and
  // for a silent peer the desired one (J nu_d).
  for (int j = 0; j < n_; ++j) {
    const std::size_t k = static_cast<std::size_t>(j);
    if (j == drone_) {
      v_H_.segment<3>(3 * j) = own_.v_H;
    } else if (fresh_[k]) {
      v_H_.segment<3>(3 * j) = peers_[k].v_WB_H;
    } else {
      v_H_.segment<3>(3 * j).noalias() = ws_.J.middleRows<3>(3 * j) * ref.nu_d;
    }
  }
  // Eq. 6 in H, on the kinematics just computed at this configuration;
  // below the singularity margin nu is the truncated-SVD solution, and the
  // step says so.
  if (!model_.ComputeFkm(v_H_, ws_, nu_).ok()) {
    mode_.singular = true;
    ++singular_steps_;
  }
  if (config_.velocity_from_geometry) {
    // A complementary filter on each leg's rate: eq. 6's (precise over a
    // control period, but carrying the drones' slowly drifting velocity
    // errors) plus the low-passed difference to the rate from the relative
    // motion (drift-free, but the filter's noise and lag): each leg's slow
    // error is taken out, its fast precision kept. Then the platform's twist
    // from the 3n velocities with those rates, in least squares
    // (estimation::PlatformTwistGivenLegRates; where the drones' positions do
    // not fix it, eq. 6's stays).
    const double dt = last_step_ns_ > 0 ? SecondsFromNs(t_ns - last_step_ns_) : 0.0;
    const double alpha = std::clamp(dt / (config_.velocity_from_geometry_tau_s + dt), 0.0, 1.0);
    for (int j = 0; j < n_; ++j) {
      const std::size_t k = static_cast<std::size_t>(j);
      const bool known = j == drone_ || fresh_[k];
      const double relative = j == drone_ ? own_.thetadot : known ? peers_[k].thetadot : nu_(6 + j);
      if (known) leg_rate_correction_(j) += alpha * (relative - nu_(6 + j) - leg_rate_correction_(j));
      nu_(6 + j) += leg_rate_correction_(j);
    }
    Eigen::Matrix<double, 6, 1> twist;
    if (estimation::PlatformTwistGivenLegRates(ws_.J, v_H_, nu_.tail(n_), twist)) nu_.head<6>() = twist;
  }
  last_step_ns_ = t_ns;

  model_.ComputeDynamics(q_, nu_, ws_);
}

ControlStatus DroneAgent::ObserveAndControl(TimeNs t_ns, const ControlReference& ref) {
  // The actuation since the last step: commanded thrusts along the actual
  // thrust axes (section 4.2); a silent peer's is what this law asked of it.
  for (int j = 0; j < n_; ++j) {
    const std::size_t k = static_cast<std::size_t>(j);
    if (j == drone_) {
      f_applied_.segment<3>(3 * j) = own_thrust_ * (own_.q_HB * Eigen::Vector3d::UnitZ());
    } else if (fresh_[k]) {
      f_applied_.segment<3>(3 * j) = peers_[k].thrust_n * (peers_[k].q_HB * Eigen::Vector3d::UnitZ());
    } else {
      f_applied_.segment<3>(3 * j) = f_last_.segment<3>(3 * j);
    }
  }
  model::RobotModel::ActuationWrench(ws_.J, f_applied_, tau_);
  const Eigen::VectorXd& est = observer_.Update(t_ns, nu_, ws_, tau_);  // eq. 9
  const ControlStatus status = law_.Compute(q_, nu_, ws_, ref.q_d, ref.nu_d, ref.nudot_d,
                                            config_.use_wrench_estimate ? est : zero_, ref.tau_e_d);  // eq. 10-12
  if (status == ControlStatus::kOk) f_last_ = law_.thrust_forces();
  return status;
}

void DroneAgent::CommandAndShare(TimeNs t_ns, const DroneMeasurement& m) {
  // Touchdown in the failsafe (a land detector, as an autopilot has): the
  // ground pushes the robot up while it is told to descend, for land_time_s
  // of flight time (not a count of steps: the same at any control rate).
  // Then level at minimum thrust: the robot rests on its quadrotors.
  if (descending() && !landed_) {
    if (observer_.estimate()(2) > config_.land_force_n) {
      if (!touching_) touching_since_ns_ = t_ns;
      touching_ = true;
      landed_ = SecondsFromNs(t_ns - touching_since_ns_) >= config_.land_time_s - 1e-9;
    } else {
      touching_ = false;
    }
  }
  mode_.landed = landed_;
  if (landed_) f_last_.segment<3>(3 * drone_) = Eigen::Vector3d(0, 0, config_.limits.min_thrust_n);
  // Own command: eq. 29 in H, facing the platform's centre (H's origin), then eq. 30.
  const double yaw_d = FacingYaw(own_.X_HB.translation(), Eigen::Vector3d::Zero());
  const AttitudeThrust a = AttitudeThrustFromForce(f_last_.segment<3>(3 * drone_), yaw_d, config_.limits);
  if (a.saturated() && !landed_) ++saturations_;  // landed, minimum thrust is the command
  command_ = OnboardCommand(a, m.rpy_O.z(), RollPitchYawFromRotation(own_.X_HB.linear()).z(), curve_);
  own_thrust_ = a.thrust_n;

  // Eq. 28.
  zeta_.t_ns = t_ns;
  zeta_.theta = own_.theta;
  zeta_.v_WB_H = own_.v_H;
  zeta_.q_HB = own_.q_HB;
  zeta_.thrust_n = own_thrust_;
  zeta_.thetadot = own_.thetadot;
  zeta_.failsafe = own_failsafe_;
}

}  // namespace fpr::control
