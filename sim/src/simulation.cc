#include "fpr/sim/simulation.h"

#include <cmath>

#include "fpr/model/statics.h"

namespace fpr::sim {

control::CentralizedControllerConfig ControllerConfigFor(const model::RobotDescription& robot) {
  control::CentralizedControllerConfig c;
  c.limits.min_thrust_n = robot.thrust_min;
  c.limits.max_thrust_n = robot.thrust_max;
  return c;
}

control::DroneAgentConfig AgentConfigFor(const model::RobotDescription& robot) {
  return control::DroneAgentConfig::FromController(ControllerConfigFor(robot));
}

Simulation::Simulation(const model::RobotDescription& robot, const SimulationConfig& config)
    : model_(robot),
      config_(config),
      world_(robot, config.world),
      controller_(model_, config.controller),
      rng_(config.seed),
      bus_(config.bus, robot.num_legs(), config.seed),
      q_(model_.nq()),
      nu_(model_.nv()) {
  for (int i = 0; i < model_.num_legs(); ++i) {
    vehicles_.emplace_back(config.world.vehicle, robot.thrust_min, robot.thrust_max);
  }
  measurements_.resize(static_cast<std::size_t>(model_.num_legs()));
  const int nv = model_.nv();
  reference_.q_d = model_.NominalConfiguration();
  reference_.nu_d = reference_.nudot_d = reference_.tau_e_d = Eigen::VectorXd::Zero(nv);
  reference_H_ = reference_;
  if (config.mode == ControllerMode::kDecentralized) {
    // Reserved: moving an agent would copy Eigen's LLT members, whose status
    // field Eigen leaves unset until the first factorization (UBSan).
    agents_.reserve(static_cast<std::size_t>(model_.num_legs()));
    for (int i = 0; i < model_.num_legs(); ++i) agents_.emplace_back(model_, i, config.agent);
  }
}

double Simulation::YawOffset(int i, double t) const {
  const auto& o = config_.yaw_offset_rad;
  const double base = o.empty() ? 0.0 : o[static_cast<std::size_t>(i) % o.size()];
  return base + config_.yaw_drift_rad_s * t;
}

const control::AutopilotCommand& Simulation::Command(int i) const {
  const std::size_t k = static_cast<std::size_t>(i);
  return config_.mode == ControllerMode::kDecentralized ? agents_[k].command() : controller_.commands()[k];
}

long Simulation::autopilot_saturations() const {
  long s = 0;
  for (const Px4LikeVehicle& v : vehicles_) s += v.saturation_count();
  return s;
}

void Simulation::Reset(const Eigen::VectorXd& q0) {
  model::ModelWorkspace ws(model_);
  model_.ComputeIgm(q0, ws);
  std::vector<double> yaw(static_cast<std::size_t>(model_.num_legs()));
  for (int i = 0; i < model_.num_legs(); ++i) {
    yaw[static_cast<std::size_t>(i)] = control::FacingYaw(ws.p_WB.segment<3>(3 * i), q0.head<3>());
  }
  const model::StaticThrusts st = model::ComputeStaticThrusts(model_, q0);
  world_.Reset(q0, yaw, st.magnitude.mean() / 4);
  for (Px4LikeVehicle& v : vehicles_) v.Reset();
  std::uniform_real_distribution<double> u(0, 1);
  gyro_bias_.assign(static_cast<std::size_t>(model_.num_legs()), Eigen::Vector3d::Zero());
  for (Eigen::Vector3d& b : gyro_bias_) {
    for (int k = 0; k < 3; ++k) b(k) = (u(rng_) < 0.5 ? -1 : 1) * config_.sensors.gyro_bias_rad_s;
  }
}

void Simulation::Run(double seconds, const ReferenceFn& reference,
                     const std::function<void(const SimulationSample&)>& record) {
  const int n = model_.num_legs();
  const double dt_ap = 1.0 / config_.autopilot_rate_hz;
  const int physics_per_ap = std::max(1, static_cast<int>(std::lround(dt_ap / config_.world.timestep)));
  const int ap_per_control =
      std::max(1, static_cast<int>(std::lround(config_.autopilot_rate_hz / config_.control_rate_hz)));
  const double t_end = world_.time() + seconds - 1e-9;
  int ap_step = 0;
  std::normal_distribution<double> gauss(0, 1);
  const auto noise3 = [&](double sigma) {
    return Eigen::Vector3d(sigma * gauss(rng_), sigma * gauss(rng_), sigma * gauss(rng_));
  };
  const SensorConfig& sc = config_.sensors;
  quads_.resize(static_cast<std::size_t>(n));
  while (world_.time() < t_end) {
    const double t = world_.time();
    const bool control_step = ap_step % ap_per_control == 0;
    // The quadrotors' sensors: gyro and attitude estimate (in O_i) at the
    // autopilot rate, body velocity at the control rate.
    for (int i = 0; i < n; ++i) {
      QuadrotorSample& qs = quads_[static_cast<std::size_t>(i)];
      qs.truth = world_.Quadrotor(i);
      Eigen::Vector3d& bias = gyro_bias_[static_cast<std::size_t>(i)];
      bias += noise3(sc.gyro_bias_walk * std::sqrt(dt_ap));
      qs.gyro = qs.truth.w_WB_B + bias + noise3(sc.gyro_noise_rad_s);
      const Eigen::Quaterniond q_OW(Eigen::AngleAxisd(YawOffset(i, t), Eigen::Vector3d::UnitZ()));
      qs.q_OB = q_OW * Eigen::Quaterniond(qs.truth.X_WB.linear()) * QuaternionExp(noise3(sc.attitude_noise_rad));
      if (control_step) qs.v_B = qs.truth.X_WB.linear().transpose() * qs.truth.v_WB_W + noise3(sc.velocity_noise_m_s);
    }
    if (control_step) {
      // Control step: the truth in (the motion-capture case), a command per autopilot out.
      world_.ReadState(q_, nu_);
      if (reference) reference(t, reference_);
      const TimeNs t_ns = NsFromSeconds(t);
      if (config_.mode == ControllerMode::kCentralized) {
        for (int i = 0; i < n; ++i) {
          const QuadrotorSample& qs = quads_[static_cast<std::size_t>(i)];
          control::QuadrotorMeasurement& m = measurements_[static_cast<std::size_t>(i)];
          m.q_WB = Eigen::Quaterniond(qs.truth.X_WB.linear());
          m.yaw_O = std::remainder(RollPitchYawFromRotation(qs.truth.X_WB.linear()).z() + YawOffset(i, t), 2 * M_PI);
        }
        controller_.Step(t_ns, q_, nu_, measurements_, reference_);
      } else {
        // Each drone on its own: the peers' zeta that have arrived, its noisy
        // relative pose, its autopilot's attitude, its body velocity.
        control::FlatReferenceFromWorld(reference_, reference_H_);
        bus_.DeliverUntil(t_ns, [&](int to, const control::InformationVector& z) {
          agents_[static_cast<std::size_t>(to)].Receive(z);
        });
        const Pose X_WP = PoseFromPositionQuaternion(q_.head<3>(), model::PlatformQuaternion(q_));
        const NoisyTruthConfig& nt = config_.noisy_truth;
        for (int i = 0; i < n; ++i) {
          const QuadrotorSample& qs = quads_[static_cast<std::size_t>(i)];
          control::DroneMeasurement dm;
          dm.X_PB = Compose(Inverse(X_WP), qs.truth.X_WB);
          dm.X_PB.translation() += noise3(nt.position_sigma_m);
          dm.X_PB.linear() = dm.X_PB.linear() * QuaternionExp(noise3(nt.rotation_sigma_rad)).toRotationMatrix();
          dm.rpy_O = RollPitchYawFromRotation(qs.q_OB.toRotationMatrix());
          dm.v_WB_B = qs.v_B;
          agents_[static_cast<std::size_t>(i)].Step(t_ns, dm, reference_H_);
        }
        for (const control::DroneAgent& a : agents_) bus_.Publish(t_ns, a.zeta());
      }
      if (record) {
        sample_.t = t;
        sample_.q = q_;
        sample_.nu = nu_;
        sample_.q_d = reference_.q_d;
        sample_.nu_d = reference_.nu_d;
        const bool central = config_.mode == ControllerMode::kCentralized;
        sample_.tau_e_hat = central ? controller_.wrench_estimate() : agents_[0].wrench_estimate();
        sample_.thrust_forces = central ? controller_.thrust_forces() : agents_[0].thrust_forces();
        sample_.thrust_n.resize(n);
        long saturations = controller_.saturation_count() + autopilot_saturations();
        for (int i = 0; i < n; ++i) {
          const std::size_t k = static_cast<std::size_t>(i);
          sample_.thrust_n(i) = central ? controller_.attitude_thrusts()[k].thrust_n : agents_[k].zeta().thrust_n;
          if (!central) saturations += agents_[k].saturation_count();
        }
        sample_.saturations = saturations;
        sample_.board_force_W = world_.BoardForceOnRobot();
        sample_.load_attached = world_.load_attached();
        sample_.quads = quads_;
        record(sample_);
      }
    }
    // Autopilots, on their own sensors.
    for (int i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      world_.SetRotorCommands(i, vehicles_[k].Step(dt_ap, Command(i), quads_[k].q_OB, quads_[k].gyro));
    }
    for (int k = 0; k < physics_per_ap; ++k) world_.Step();
    ++ap_step;
  }
}

}  // namespace fpr::sim
