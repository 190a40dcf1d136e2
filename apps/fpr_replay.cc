// fpr-replay: vision + relative-pose filter + reconstruction on a recorded (or
// synthetic) sequence, as it would run on board: IMU samples and camera frames
// are processed in the order they would arrive (frames `camera_latency_s`
// after their exposure), the filter is read at 50 Hz. Writes estimates.csv and
// metrics.json (against groundtruth.csv when the sequence has one) and prints a
// table shaped like the paper's Table 2.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <vector>

#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/estimation/consistency.h"
#include "fpr/estimation/reconstruction.h"
#include "fpr/estimation/relative_pose_filter.h"
#include "fpr/io/csv.h"
#include "fpr/io/image_source.h"
#include "fpr/io/metrics_json.h"
#include "fpr/io/sequence.h"
#include "fpr/model/robot_description.h"
#include "fpr/onboard/relative_pose_estimator.h"

namespace {

using namespace fpr;

estimation::RelativePoseFilterConfig LoadFilterConfig(const std::string& path, estimation::RelativePoseFilterConfig c,
                                                      bool& use_leg_joint) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectOnlyKeys({"form", "estimate_gyro_bias", "position_random_walk", "rotation_random_walk",
                       "gyro_bias_random_walk", "initial_gyro_bias_sigma", "estimate_velocity", "use_leg_joint",
                       "velocity_random_walk", "velocity_position_random_walk", "initial_velocity_sigma",
                       "measurement_position_sigma", "measurement_rotation_sigma", "outlier_position_m",
                       "outlier_rotation_deg", "gate_chi2", "max_measurement_age_s", "lost_after_s"});
  if (root.Has("form")) {
    c.form = root.Child("form").AsEnum({"paper", "error_state"}) == "paper" ? estimation::FilterForm::kPaper
                                                                            : estimation::FilterForm::kErrorState;
  }
  if (root.Has("estimate_gyro_bias")) c.estimate_gyro_bias = root.Child("estimate_gyro_bias").AsBool();
  if (root.Has("estimate_velocity")) c.estimate_velocity = root.Child("estimate_velocity").AsBool();
  if (root.Has("use_leg_joint")) use_leg_joint = root.Child("use_leg_joint").AsBool();
  const auto num = [&](const char* key, double& v, const Range& r) {
    if (root.Has(key)) v = root.GetDouble(key, r);
  };
  num("position_random_walk", c.position_random_walk, Range::Positive());
  num("rotation_random_walk", c.rotation_random_walk, Range::Positive());
  num("gyro_bias_random_walk", c.gyro_bias_random_walk, Range::NonNegative());
  num("initial_gyro_bias_sigma", c.initial_gyro_bias_sigma, Range::NonNegative());
  num("velocity_random_walk", c.velocity_random_walk, Range::Positive());
  num("velocity_position_random_walk", c.velocity_position_random_walk, Range::NonNegative());
  num("initial_velocity_sigma", c.initial_velocity_sigma, Range::NonNegative());
  num("measurement_position_sigma", c.measurement_position_sigma, Range::NonNegative());
  num("measurement_rotation_sigma", c.measurement_rotation_sigma, Range::NonNegative());
  num("outlier_position_m", c.outlier_position_m, Range::Positive());
  double deg = c.outlier_rotation_rad / kDeg;
  num("outlier_rotation_deg", deg, Range::Open(0, 180));
  c.outlier_rotation_rad = deg * kDeg;
  num("gate_chi2", c.gate_chi2, Range::Positive());
  num("max_measurement_age_s", c.max_measurement_age_s, Range::Positive());
  num("lost_after_s", c.lost_after_s, Range::Positive());
  return c;
}

// Appends p and q of X (or 7 empty fields).
void AppendPose(std::vector<std::string>& row, const std::optional<Pose>& X) {
  if (!X) {
    row.insert(row.end(), 7, "");
    return;
  }
  const PositionQuaternion pq = ToPositionQuaternion(*X);
  for (double v : {pq.p.x(), pq.p.y(), pq.p.z(), pq.q.w(), pq.q.x(), pq.q.y(), pq.q.z()}) {
    row.push_back(io::CsvWriter::Num(v));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Replay a sequence through vision, the relative-pose filter and the reconstruction of eq. 22-26.",
               "fpr-replay"};
  std::string sequence_dir, out_dir, config_file, filter_name;
  app.add_option("--sequence", sequence_dir, "sequence dataset folder (with imu.csv)")->required();
  app.add_option("--out", out_dir, "folder for estimates.csv and metrics.json (created)")->required();
  app.add_option("--filter", filter_name, "filter form (default: error_state, or the --config file's)")
      ->check(CLI::IsMember({"paper", "error_state"}));
  app.add_option("--config", config_file, "filter configuration YAML");
  CLI11_PARSE(app, argc, argv);
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);

  try {
    const io::SequenceDataset data = io::SequenceDataset::Open(sequence_dir);
    if (data.imu().empty()) throw ConfigError(sequence_dir + ": replay needs imu.csv (gyro), and there is none");
    if (!data.extrinsics()) throw ConfigError(sequence_dir + ": replay needs extrinsics.yaml (X_BC, X_PM)");
    estimation::RelativePoseFilterConfig fc;
    bool use_leg_joint = true;
    if (!config_file.empty()) fc = LoadFilterConfig(config_file, fc, use_leg_joint);
    if (!filter_name.empty())
      fc.form = filter_name == "paper" ? estimation::FilterForm::kPaper : estimation::FilterForm::kErrorState;
    std::optional<model::RobotDescription> robot;
    if (!data.robot_file().empty() && data.meta().leg >= 0) robot = model::LoadRobotDescription(data.robot_file());
    // The leg's joint shapes the error-state form's motion model (B on a
    // circle about it); `use_leg_joint: false` in --config turns that off.
    if (robot && use_leg_joint) fc.leg_joint = robot->joints.at(static_cast<std::size_t>(data.meta().leg));

    onboard::RelativePoseEstimator estimator(data.camera(), data.meta().marker, data.extrinsics()->X_BC,
                                             data.extrinsics()->X_PM, fc);
    std::filesystem::create_directories(out_dir);
    io::CsvWriter csv(out_dir + "/estimates.csv", {"t_ns",
                                                   "status",
                                                   "px",
                                                   "py",
                                                   "pz",
                                                   "qw",
                                                   "qx",
                                                   "qy",
                                                   "qz",
                                                   "raw_t_ns",
                                                   "raw_px",
                                                   "raw_py",
                                                   "raw_pz",
                                                   "raw_qw",
                                                   "raw_qx",
                                                   "raw_qy",
                                                   "raw_qz",
                                                   "leg_angle_deg",
                                                   "platform_roll_deg",
                                                   "platform_pitch_deg",
                                                   "vx",
                                                   "vy",
                                                   "vz"});

    const TimeNs latency = NsFromSeconds(data.meta().camera_latency_s);
    const TimeNs out_step = 20'000'000;  // 50 Hz
    const auto& imu = data.imu();
    const auto& frames = data.frames();
    std::size_t next_imu = 0, next_frame = 0;
    TimeNs next_out = (imu.front().t_ns / out_step + 1) * out_step;
    estimation::PoseRmse raw_rmse, filtered_rmse;
    // The filter right after each accepted frame, and that frame's raw
    // vision, at the frame's exposure: the filter against its own input.
    estimation::PoseRmse posterior_rmse, raw_at_posterior_rmse;
    std::vector<TimeNs> lag_t;  // tracking outputs with a truth, for the lag
    std::vector<Eigen::Vector3d> lag_p;
    double leg_sq = 0;
    int leg_n = 0;
    Eigen::Vector2d platform_sq = Eigen::Vector2d::Zero();  // roll, pitch of P against mocap.csv
    int platform_n = 0;
    int lost_outputs = 0, outputs = 0;
    std::optional<std::pair<TimeNs, Pose>> last_raw;
    const model::JointDescription* joint =
        robot ? &robot->joints.at(static_cast<std::size_t>(data.meta().leg)) : nullptr;
    while (next_imu < imu.size() || next_frame < frames.size()) {
      const TimeNs t_imu = next_imu < imu.size() ? imu[next_imu].t_ns : std::numeric_limits<TimeNs>::max();
      const TimeNs t_frame =
          next_frame < frames.size() ? frames[next_frame].t_ns + latency : std::numeric_limits<TimeNs>::max();
      const TimeNs t_next = std::min(t_imu, t_frame);
      // Outputs due before the next event.
      while (next_out <= t_next && next_out <= imu.back().t_ns) {
        const estimation::FilterEstimate e = estimator.Estimate(next_out);
        ++outputs;
        if (e.status == estimation::FilterStatus::kLost) ++lost_outputs;
        const bool has = e.status != estimation::FilterStatus::kUninitialized;
        std::vector<std::string> row = {std::to_string(next_out), estimation::ToString(e.status)};
        AppendPose(row, has ? std::optional<Pose>(e.X_PB) : std::nullopt);
        row.push_back(last_raw ? std::to_string(last_raw->first) : "");
        AppendPose(row, last_raw ? std::optional<Pose>(last_raw->second) : std::nullopt);
        std::string leg, roll, pitch, vx, vy, vz;
        const double leg_angle = has && joint ? estimation::LegAngle(*joint, e.X_PB.translation()) : 0.0;
        // Eq. 23-24 with the onboard roll/pitch nearest before this output.
        const std::size_t k = next_imu > 0 ? next_imu - 1 : 0;
        const Eigen::Vector2d rp = estimation::PlatformRollPitch(imu[k].rpy_O.x(), imu[k].rpy_O.y(), e.X_PB.linear());
        if (has) {
          if (joint) leg = io::CsvWriter::Num(leg_angle / kDeg);
          roll = io::CsvWriter::Num(rp.x() / kDeg);
          pitch = io::CsvWriter::Num(rp.y() / kDeg);
          vx = io::CsvWriter::Num(e.v_PB_P.x());
          vy = io::CsvWriter::Num(e.v_PB_P.y());
          vz = io::CsvWriter::Num(e.v_PB_P.z());
        }
        row.insert(row.end(), {leg, roll, pitch, vx, vy, vz});
        csv.Row(row);
        if (e.status == estimation::FilterStatus::kTracking) {
          if (const auto truth = data.GroundTruthAt(next_out)) {
            filtered_rmse.Add(estimation::AxisErrors(e.X_PB, *truth));
            lag_t.push_back(next_out);
            lag_p.push_back(e.X_PB.translation());
            if (joint) {
              leg_sq += std::pow(leg_angle - estimation::LegAngle(*joint, truth->translation()), 2);
              ++leg_n;
            }
          }
          if (const auto mocap = data.MocapAt(next_out)) {
            const Eigen::Vector3d rpy_P = RollPitchYawFromRotation(mocap->X_WP.linear());
            platform_sq += (rp - rpy_P.head<2>()).cwiseAbs2();
            ++platform_n;
          }
        }
        next_out += out_step;
      }
      if (t_imu <= t_frame) {
        estimator.AddGyro(imu[next_imu].t_ns, imu[next_imu].w_WB_B);
        ++next_imu;
        continue;
      }
      // A camera frame, delivered now, applied at its exposure time.
      const io::SequenceFrame& f = frames[next_frame++];
      const cv::Mat gray = cv::imread(data.ImagePath(f), cv::IMREAD_GRAYSCALE);
      if (gray.empty()) throw ConfigError(data.ImagePath(f) + ": cannot read the image");
      const onboard::FrameResult r = estimator.AddFrame(f.t_ns, gray);
      if (r.measured) {
        last_raw = {f.t_ns, r.measured->X_PB};
        if (const auto truth = data.GroundTruthAt(f.t_ns)) {
          raw_rmse.Add(estimation::AxisErrors(r.measured->X_PB, *truth));
          if (r.outcome == estimation::MeasurementOutcome::kAccepted) {
            posterior_rmse.Add(estimation::AxisErrors(estimator.filter().last_posterior().X_PB, *truth));
            raw_at_posterior_rmse.Add(estimation::AxisErrors(r.measured->X_PB, *truth));
          }
        }
      }
    }

    const estimation::FilterCounters& c = estimator.filter().counters();
    nlohmann::json metrics = {
        {"sequence", sequence_dir},
        {"filter", estimation::ToString(fc.form)},
        {"frames", frames.size()},
        {"detection_rate", frames.empty() ? 0.0
                                          : static_cast<double>(estimator.vision_counters().trusted) /
                                                static_cast<double>(frames.size())},
        {"rejected_outliers", c.rejected_outliers + c.rejected_gate},
        {"rejected_by_rule", c.rejected_outliers},
        {"rejected_by_gate", c.rejected_gate},
        {"rejected_invalid", c.rejected_invalid},
        {"dropped_out_of_order", c.dropped_out_of_order},
        {"dropped_too_old", c.dropped_too_old},
        {"reacquisitions", c.reacquisitions},
        {"lost_seconds", lost_outputs * 0.02},
        {"outputs", outputs}};
    if (raw_rmse.n > 0) metrics["raw"] = io::PoseRmseJson(raw_rmse.Value(), raw_rmse.n);
    if (filtered_rmse.n > 0) metrics["filtered"] = io::PoseRmseJson(filtered_rmse.Value(), filtered_rmse.n);
    if (posterior_rmse.n > 0) {
      metrics["filtered_at_exposures"] = io::PoseRmseJson(posterior_rmse.Value(), posterior_rmse.n);
      metrics["raw_at_accepted_exposures"] = io::PoseRmseJson(raw_at_posterior_rmse.Value(), raw_at_posterior_rmse.n);
    }
    // The lag: the shift of the truth that best matches the filter's outputs
    // (outputs whose shifted truth lies outside the ground truth left out).
    constexpr double kMaxShiftS = 0.2;
    std::vector<TimeNs> shift_t;
    std::vector<Eigen::Vector3d> shift_p;
    for (std::size_t k = 0; k < lag_t.size(); ++k) {
      if (data.GroundTruthAt(lag_t[k] - NsFromSeconds(kMaxShiftS)) &&
          data.GroundTruthAt(lag_t[k] + NsFromSeconds(kMaxShiftS))) {
        shift_t.push_back(lag_t[k]);
        shift_p.push_back(lag_p[k]);
      }
    }
    if (!shift_t.empty()) {
      metrics["filtered_lag_s"] = estimation::BestTimeShift(
          shift_t, shift_p, [&](TimeNs t) -> Eigen::Vector3d { return data.GroundTruthAt(t)->translation(); },
          kMaxShiftS);
    }
    const double leg_rmse_deg = std::sqrt(leg_sq / std::max(1, leg_n)) / kDeg;
    if (leg_n > 0) metrics["leg_angle_rmse_deg"] = leg_rmse_deg;
    const Eigen::Vector2d platform_rmse_deg = (platform_sq / std::max(1, platform_n)).cwiseSqrt() / kDeg;
    if (platform_n > 0) {
      metrics["platform_roll_rmse_deg"] = platform_rmse_deg.x();
      metrics["platform_pitch_rmse_deg"] = platform_rmse_deg.y();
    }
    std::ofstream(out_dir + "/metrics.json") << metrics.dump(2) << "\n";

    std::printf(
        "%s: %zu frames, marker in %.1f %%, filter %s: %lld accepted, %lld rejected, %lld invalid inputs, "
        "lost %.2f s\n",
        sequence_dir.c_str(), frames.size(), 100.0 * metrics["detection_rate"].get<double>(),
        estimation::ToString(fc.form), static_cast<long long>(c.accepted),
        static_cast<long long>(c.rejected_outliers + c.rejected_gate), static_cast<long long>(c.rejected_invalid),
        lost_outputs * 0.02);
    if (raw_rmse.n > 0 && filtered_rmse.n > 0) {
      const auto r = raw_rmse.Value(), fl = filtered_rmse.Value();
      std::printf("RMSE of X_PB (cf. the paper's Table 2)   raw vision   filtered\n");
      const char* names[] = {"x (cm)", "y (cm)", "z (cm)", "roll (deg)", "pitch (deg)", "yaw (deg)"};
      for (int k = 0; k < 6; ++k) {
        const double s = k < 3 ? 100.0 : 1 / kDeg;
        std::printf("  %-12s                           %8.2f   %8.2f\n", names[k], s * r(k), s * fl(k));
      }
      if (posterior_rmse.n > 0) {
        const auto a = raw_at_posterior_rmse.Value(), b = posterior_rmse.Value();
        std::printf("at the accepted exposures (the filter right after each frame):\n");
        for (int k = 0; k < 6; ++k) {
          const double s = k < 3 ? 100.0 : 1 / kDeg;
          std::printf("  %-12s                           %8.2f   %8.2f\n", names[k], s * a(k), s * b(k));
        }
      }
      if (metrics.contains("filtered_lag_s")) {
        std::printf("  lag of the filtered position (ms)      %8s   %8.1f\n", "",
                    1e3 * metrics["filtered_lag_s"].get<double>());
      }
      if (leg_n > 0) std::printf("  leg angle (deg)                        %8s   %8.2f\n", "", leg_rmse_deg);
      if (platform_n > 0) {
        std::printf("  platform roll (deg)                    %8s   %8.2f\n", "", platform_rmse_deg.x());
        std::printf("  platform pitch (deg)                   %8s   %8.2f\n", "", platform_rmse_deg.y());
      }
    }
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-replay", e);
  }
  return 0;
}
