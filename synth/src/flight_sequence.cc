#include "fpr/synth/flight_sequence.h"

#include <cmath>
#include <numbers>
#include <random>

#include "fpr/common/config.h"
#include "fpr/io/sequence.h"
#include "fpr/model/robot_model.h"

namespace fpr::synth {

namespace {

constexpr double kPi = std::numbers::pi;

// The truth of one flight, as smooth functions of time.
class FlightTruth {
 public:
  FlightTruth(const model::RobotModel& model, const FlightSequenceOptions& o)
      : model_(model), o_(o), ws_(model), q_(model.NominalConfiguration()) {
    std::mt19937_64 rng(o.seed);
    std::uniform_real_distribution<double> u(0, 2 * kPi);
    for (double& p : phase_) p = u(rng);
    const Eigen::Vector3d r = model.description().joints[static_cast<std::size_t>(o.leg)].p_PA;
    face_yaw_ = std::atan2(-r.y(), -r.x());  // the drone faces the platform centre
  }

  Pose X_WP(double t) const {
    const Eigen::Vector3d rpy(o_.platform_tilt_deg * kDeg * std::sin(2 * kPi * 0.11 * t + phase_[0]),
                              o_.platform_tilt_deg * kDeg * std::sin(2 * kPi * 0.07 * t + phase_[1]),
                              0.3 * std::sin(2 * kPi * 0.02 * t + phase_[2]));
    const Eigen::Vector3d p(0.2 * std::sin(2 * kPi * 0.05 * t + phase_[3]), 0.2 * std::sin(2 * kPi * 0.04 * t),
                            1.5 + 0.1 * std::sin(2 * kPi * 0.06 * t + phase_[4]));
    return PoseFromPositionQuaternion(p, Eigen::Quaterniond(RotationFromRollPitchYaw(rpy)));
  }

  double LegAngle(double t) const {
    const double mid = 0.5 * (o_.leg_min_deg + o_.leg_max_deg), half = 0.5 * (o_.leg_max_deg - o_.leg_min_deg);
    return (mid + 0.95 * half * std::sin(2 * kPi * o_.leg_drift_hz * t + phase_[5])) * kDeg;
  }

  Eigen::Matrix3d R_WB(double t) const {
    const double a = o_.attitude_amplitude_deg * kDeg, f = o_.attitude_frequency_hz;
    const double roll = a * (0.7 * std::sin(2 * kPi * f * t + phase_[6]) + 0.3 * std::sin(2 * kPi * 2.3 * f * t));
    const double pitch = 4 * kDeg + a * (0.7 * std::sin(2 * kPi * 0.83 * f * t + phase_[7]) +
                                         0.3 * std::sin(2 * kPi * 1.9 * f * t + phase_[8]));
    const double yaw =
        RollPitchYawFromRotation(X_WP(t).linear()).z() + face_yaw_ + 3 * kDeg * std::sin(2 * kPi * 0.3 * t + phase_[9]);
    // Motor vibration: a small fast rotation, whose rate the gyro sees.
    const double v = o_.vibration_rad_s / (2 * kPi * o_.vibration_hz);
    const Eigen::Vector3d vib(v * std::sin(2 * kPi * o_.vibration_hz * t),
                              v * std::sin(2 * kPi * 1.13 * o_.vibration_hz * t),
                              0.5 * v * std::sin(2 * kPi * 0.91 * o_.vibration_hz * t));
    return RotationFromRollPitchYaw(Eigen::Vector3d(roll, pitch, yaw)) * QuaternionExp(vib).toRotationMatrix();
  }

  Eigen::Vector3d p_WB(double t) {
    const Pose X = X_WP(t);
    const Eigen::Quaterniond q(X.linear());
    q_.head<3>() = X.translation();
    q_.segment<4>(3) << q.w(), q.x(), q.y(), q.z();
    q_(7 + o_.leg) = LegAngle(t);
    model_.ComputeIgm(q_, ws_);
    return ws_.p_WB.segment<3>(3 * o_.leg);
  }

  Pose X_WB(double t) {
    Pose X = Pose::Identity();
    X.linear() = R_WB(t);
    X.translation() = p_WB(t);
    return X;
  }

  // Central differences: the exact rates of these smooth functions to ~1e-9.
  Eigen::Vector3d w_WB_B(double t) const {
    const double h = 1e-5;
    return QuaternionLog(Eigen::Quaterniond(R_WB(t - h)).conjugate() * Eigen::Quaterniond(R_WB(t + h))) / (2 * h);
  }
  Eigen::Vector3d v_WB_W(double t) {
    const double h = 1e-5;
    return (p_WB(t + h) - p_WB(t - h)) / (2 * h);
  }

 private:
  const model::RobotModel& model_;
  FlightSequenceOptions o_;
  model::ModelWorkspace ws_;
  Eigen::VectorXd q_;
  double phase_[10];
  double face_yaw_ = 0;
};

}  // namespace

RenderOptions FlightSequenceOptions::Render(double noise_sigma) {
  RenderOptions r;
  r.noise_sigma = noise_sigma;
  return r;
}

FlightSequenceOptions FlightSequenceOptions::Preset(const std::string& name) {
  FlightSequenceOptions o;
  if (name == "paper-like") return o;
  if (name == "fast") {
    o.attitude_amplitude_deg = 8;
    o.attitude_frequency_hz = 3.5;
    o.leg_drift_hz = 0.1;
    o.vibration_rad_s = 0.6;
    return o;
  }
  if (name == "low-light") {
    o.render.black_level = 15;
    o.render.white_level = 70;
    o.render.noise_sigma = 6;
    o.exposure_s = 0.02;
    return o;
  }
  if (name == "dropouts") {
    o.dropout_start_s = 8;
    o.dropout_s = 1.5;
    o.missing_fraction = 0.1;
    return o;
  }
  throw ConfigError("unknown flight preset '" + name + "' (known: paper-like, fast, low-light, dropouts)");
}

vision::MarkerSpec MarkerSpecOf(const model::RobotDescription& robot) {
  vision::MarkerSpec m;
  m.family = robot.marker.family;
  m.id = robot.marker.id;
  m.size = robot.marker.size;
  return m;
}

io::Extrinsics FlightExtrinsics(const model::RobotDescription& robot, int leg) {
  const model::RobotModel model(robot);
  model::ModelWorkspace ws(model);
  model.ComputeIgm(model.NominalConfiguration(), ws);
  const Eigen::Vector3d r = robot.joints.at(static_cast<std::size_t>(leg)).p_PA;
  const Eigen::Matrix3d R_WB =
      Eigen::AngleAxisd(std::atan2(-r.y(), -r.x()), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  io::Extrinsics e;
  e.X_PM = robot.marker.X_PM;  // the robot file's, as the hand-eye calibration would refine it
  const Eigen::Vector3d p_BC(0.05, 0, 0.05);
  const Eigen::Vector3d p_WC = ws.p_WB.segment<3>(3 * leg) + R_WB * p_BC;
  const Eigen::Vector3d z = (e.X_PM.translation() - p_WC).normalized();
  const Eigen::Vector3d right = -R_WB.col(1);
  const Eigen::Vector3d x = (right - right.dot(z) * z).normalized();
  Eigen::Matrix3d R_WC;
  R_WC << x, z.cross(x), z;
  e.X_BC.linear() = R_WB.transpose() * R_WC;
  e.X_BC.translation() = p_BC;
  return e;
}

FlightSequenceSummary WriteFlightSequence(const vision::CameraModel& camera, const std::string& robot_file,
                                          const FlightSequenceOptions& o, const std::string& dir) {
  const model::RobotDescription robot = model::LoadRobotDescription(robot_file);
  if (o.leg < 0 || o.leg >= robot.num_legs()) {
    throw ConfigError("leg " + std::to_string(o.leg) + " is outside the robot's legs 0.." +
                      std::to_string(robot.num_legs() - 1));
  }
  if (!(o.duration_s > 0) || !(o.camera_rate_hz > 0) || !(o.imu_rate_hz > 0)) {
    throw ConfigError("flight duration and rates must be > 0");
  }
  const model::RobotModel model(robot);
  FlightTruth truth(model, o);
  const io::Extrinsics ext = FlightExtrinsics(robot, o.leg);
  const vision::MarkerSpec marker = o.marker ? *o.marker : MarkerSpecOf(robot);
  MarkerRenderer renderer(camera, vision::MakeMarkerBitmap(marker), marker.size);

  io::SequenceMeta meta;
  meta.marker = marker;
  meta.camera_rate_hz = o.camera_rate_hz;
  meta.imu_rate_hz = o.imu_rate_hz;
  meta.camera_latency_s = o.camera_latency_s;
  meta.leg = o.leg;
  meta.description = "synthetic flight, seed " + std::to_string(o.seed);
  io::SequenceWriter writer(dir, meta, camera, ext);
  writer.CopyRobotFile(robot_file);

  std::mt19937_64 rng(o.seed * 7919u + 1);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  FlightSequenceSummary sum;
  // IMU and ground truth at the IMU rate.
  Eigen::Vector3d bias;
  for (int k = 0; k < 3; ++k) bias(k) = (u(rng) < 0.5 ? -1 : 1) * o.gyro_bias_rad_s;
  const double dt_imu = 1.0 / o.imu_rate_hz;
  for (int j = 1; j * dt_imu <= o.duration_s; ++j) {
    const double t = j * dt_imu;
    const Pose X_WB = truth.X_WB(t);
    const Pose X_WP = truth.X_WP(t);
    writer.AddGroundTruth(NsFromSeconds(t), Compose(Inverse(X_WP), X_WB));
    writer.AddMocap(NsFromSeconds(t), X_WB, X_WP);
    for (int k = 0; k < 3; ++k) bias(k) += o.gyro_bias_walk * std::sqrt(dt_imu) * n(rng);
    io::ImuSample s;
    s.t_ns = NsFromSeconds(t);
    s.w_WB_B = truth.w_WB_B(t) + bias + o.gyro_noise_rad_s * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.rpy_O =
        RollPitchYawFromRotation(X_WB.linear()) + o.attitude_noise_deg * kDeg * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.rpy_O.z() = std::remainder(s.rpy_O.z() + o.yaw_offset_rad + o.yaw_drift_rad_s * t, 2 * kPi);
    s.has_velocity = true;
    s.v_WB_B =
        X_WB.linear().transpose() * truth.v_WB_W(t) + o.velocity_noise_m_s * Eigen::Vector3d(n(rng), n(rng), n(rng));
    writer.AddImu(s);
    ++sum.imu_samples;
  }
  // Camera frames, stamped at mid-exposure.
  const Pose X_CB = Inverse(ext.X_BC);
  const auto X_CM_at = [&](double t) {
    return Compose(Compose(X_CB, Inverse(truth.X_WB(t))), Compose(truth.X_WP(t), ext.X_PM));
  };
  const double dt_cam = 1.0 / o.camera_rate_hz;
  for (int k = 1; k * dt_cam <= o.duration_s; ++k) {
    const double t = k * dt_cam;
    Pose start = X_CM_at(t - 0.5 * o.exposure_s), end = X_CM_at(t + 0.5 * o.exposure_s);
    RenderOptions r = o.render;
    r.seed = o.seed * 1000003u + static_cast<std::uint64_t>(k);
    const bool dropout = o.dropout_start_s >= 0 && t >= o.dropout_start_s && t < o.dropout_start_s + o.dropout_s;
    const double draw = u(rng);
    const auto corners = renderer.ProjectCorners(X_CM_at(t));
    const bool in_view = AllCornersInView(corners, camera);
    if ((dropout || draw < o.missing_fraction) && corners) {
      // Hidden: an occluder over the whole marker (a blade, a glare).
      const Eigen::Vector2d c = 0.25 * ((*corners)[0] + (*corners)[1] + (*corners)[2] + (*corners)[3]);
      for (const Eigen::Vector2d& p : *corners) r.occluder.push_back(c + 1.6 * (p - c));
      r.occluder_level = 110;
      ++sum.hidden;
    } else if (draw < o.missing_fraction + o.false_fraction) {
      // A false detection: the marker drawn 15 cm and 25 degrees away from the truth.
      Pose wrong = Pose::Identity();
      wrong.linear() = Eigen::AngleAxisd(25 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
      wrong.translation() = Eigen::Vector3d(0.15, 0, 0);
      start = Compose(start, wrong);
      end = Compose(end, wrong);
      ++sum.false_pose;
    }
    writer.AddFrame(NsFromSeconds(t), renderer.Render(start, end, r));
    ++sum.frames;
    sum.in_view += in_view ? 1 : 0;
  }
  writer.Finish();
  return sum;
}

}  // namespace fpr::synth
