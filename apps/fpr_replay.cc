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

#include "cli.h"
#include "exit_code.h"
#include "filter_config.h"
#include "fpr/common/config.h"
#include "fpr/estimation/consistency.h"
#include "fpr/estimation/reconstruction.h"
#include "fpr/estimation/relative_pose_filter.h"
#include "fpr/io/csv.h"
#include "fpr/io/image_source.h"
#include "fpr/io/metrics_json.h"
#include "fpr/io/output.h"
#include "fpr/io/sequence.h"
#include "fpr/model/robot_description.h"
#include "fpr/onboard/relative_pose_estimator.h"

namespace {

using namespace fpr;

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

const std::vector<std::string> kEstimateColumns = {"t_ns",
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
                                                   "vz"};

// What the replay measures against the sequence's truth, as it goes.
struct ReplayMetrics {
  estimation::PoseRmse raw, filtered;
  // The filter right after each accepted frame, and that frame's raw
  // vision, at the frame's exposure: the filter against its own input.
  estimation::PoseRmse posterior, raw_at_posterior;
  std::vector<TimeNs> lag_t;  // tracking outputs with a truth, for the lag
  std::vector<Eigen::Vector3d> lag_p;
  double leg_sq = 0;
  int leg_n = 0;
  Eigen::Vector2d platform_sq = Eigen::Vector2d::Zero();  // roll, pitch of P against mocap.csv
  int platform_n = 0;
  int lost_outputs = 0, outputs = 0;
  int bad_frames = 0;  // unreadable, or not the camera's size

  double LegRmseDeg() const { return std::sqrt(leg_sq / std::max(1, leg_n)) / kDeg; }
  Eigen::Vector2d PlatformRmseDeg() const { return (platform_sq / std::max(1, platform_n)).cwiseSqrt() / kDeg; }
};

// One replay: the sequence, its filter and what it writes.
class Replay {
 public:
  Replay(const io::SequenceDataset& data, const estimation::RelativePoseFilterConfig& fc,
         const model::JointDescription* joint, const std::string& out_dir)
      : data_(data),
        joint_(joint),
        estimator_(data.camera(), data.meta().marker, data.extrinsics()->X_BC, data.extrinsics()->X_PM, fc),
        csv_(CreateEstimates(out_dir)) {}

  // Every IMU sample and frame in the order they would arrive on board
  // (frames `camera_latency_s` after their exposure), the filter read at
  // 50 Hz in between.
  void Run() {
    const TimeNs latency = NsFromSeconds(data_.meta().camera_latency_s);
    const auto& imu = data_.imu();
    const auto& frames = data_.frames();
    std::size_t next_imu = 0, next_frame = 0;
    TimeNs next_out = (imu.front().t_ns / kOutputStep + 1) * kOutputStep;
    while (next_imu < imu.size() || next_frame < frames.size()) {
      const TimeNs t_imu = next_imu < imu.size() ? imu[next_imu].t_ns : std::numeric_limits<TimeNs>::max();
      const TimeNs t_frame =
          next_frame < frames.size() ? frames[next_frame].t_ns + latency : std::numeric_limits<TimeNs>::max();
      const TimeNs t_next = std::min(t_imu, t_frame);
      // Outputs due before the next event.
      for (; next_out <= t_next && next_out <= imu.back().t_ns; next_out += kOutputStep) {
        Output(next_out, imu[next_imu > 0 ? next_imu - 1 : 0]);
      }
      if (t_imu <= t_frame) {
        estimator_.AddGyro(imu[next_imu].t_ns, imu[next_imu].w_WB_B);
        ++next_imu;
      } else {
        Frame(frames[next_frame++]);
      }
    }
  }

  // estimates.csv complete under its name.
  void Close() { csv_.Close(); }
  const onboard::RelativePoseEstimator& estimator() const { return estimator_; }
  const ReplayMetrics& metrics() const { return m_; }

 private:
  static constexpr TimeNs kOutputStep = 20'000'000;  // 50 Hz

  static io::CsvWriter CreateEstimates(const std::string& out_dir) {
    return io::CsvWriter(out_dir + "/estimates.csv", kEstimateColumns);
  }

  // The filter's output at t_ns, with eq. 23-24 on `imu`, the onboard
  // roll/pitch nearest before it: one row, and its errors.
  void Output(TimeNs t_ns, const io::ImuSample& imu) {
    const estimation::FilterEstimate e = estimator_.Estimate(t_ns);
    ++m_.outputs;
    if (e.status == estimation::FilterStatus::kLost) ++m_.lost_outputs;
    const bool has = e.status != estimation::FilterStatus::kUninitialized;
    std::vector<std::string> row = {std::to_string(t_ns), estimation::ToString(e.status)};
    AppendPose(row, has ? std::optional<Pose>(e.X_PB) : std::nullopt);
    row.push_back(last_raw_ ? std::to_string(last_raw_->first) : "");
    AppendPose(row, last_raw_ ? std::optional<Pose>(last_raw_->second) : std::nullopt);
    std::string leg, roll, pitch, vx, vy, vz;
    const double leg_angle = has && joint_ ? estimation::LegAngle(*joint_, e.X_PB.translation()) : 0.0;
    const Eigen::Vector2d rp = estimation::PlatformRollPitch(imu.rpy_O.x(), imu.rpy_O.y(), e.X_PB.linear());
    if (has) {
      if (joint_) leg = io::CsvWriter::Num(leg_angle / kDeg);
      roll = io::CsvWriter::Num(rp.x() / kDeg);
      pitch = io::CsvWriter::Num(rp.y() / kDeg);
      vx = io::CsvWriter::Num(e.v_PB_P.x());
      vy = io::CsvWriter::Num(e.v_PB_P.y());
      vz = io::CsvWriter::Num(e.v_PB_P.z());
    }
    row.insert(row.end(), {leg, roll, pitch, vx, vy, vz});
    csv_.Row(row);
    if (e.status != estimation::FilterStatus::kTracking) return;
    if (const auto truth = data_.GroundTruthAt(t_ns)) {
      m_.filtered.Add(estimation::AxisErrors(e.X_PB, *truth));
      m_.lag_t.push_back(t_ns);
      m_.lag_p.push_back(e.X_PB.translation());
      if (joint_) {
        m_.leg_sq += std::pow(leg_angle - estimation::LegAngle(*joint_, truth->translation()), 2);
        ++m_.leg_n;
      }
    }
    if (const auto mocap = data_.MocapAt(t_ns)) {
      const Eigen::Vector3d rpy_P = RollPitchYawFromRotation(mocap->X_WP.linear());
      m_.platform_sq += (rp - rpy_P.head<2>()).cwiseAbs2();
      ++m_.platform_n;
    }
  }

  // A camera frame, delivered now, applied at its exposure time.
  // A frame that cannot be used (unreadable, or not the camera's size: its
  // pose would be wrong) is rejected, named and counted; the replay goes on.
  void Frame(const io::SequenceFrame& f) {
    const vision::CameraModel& camera = data_.camera();
    std::string problem;
    // The header is checked against camera.yaml before decoding.
    const cv::Mat gray = io::ReadGrayImage(data_.ImagePath(f), problem, cv::Size(camera.width, camera.height));
    if (problem.empty() && (gray.cols != camera.width || gray.rows != camera.height)) {
      problem = "the image is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + ", the camera " +
                std::to_string(camera.width) + "x" + std::to_string(camera.height) + " (camera.yaml)";
    }
    if (!problem.empty()) {
      std::fprintf(stderr, "fpr-replay: %s: %s; frame skipped\n", data_.ImagePath(f).c_str(), problem.c_str());
      ++m_.bad_frames;
      return;
    }
    const onboard::FrameResult r = estimator_.AddFrame(f.t_ns, gray);
    if (!r.measured) return;
    last_raw_ = {f.t_ns, r.measured->X_PB};
    if (const auto truth = data_.GroundTruthAt(f.t_ns)) {
      m_.raw.Add(estimation::AxisErrors(r.measured->X_PB, *truth));
      if (r.outcome == estimation::MeasurementOutcome::kAccepted) {
        m_.posterior.Add(estimation::AxisErrors(estimator_.filter().last_posterior().X_PB, *truth));
        m_.raw_at_posterior.Add(estimation::AxisErrors(r.measured->X_PB, *truth));
      }
    }
  }

  const io::SequenceDataset& data_;
  const model::JointDescription* joint_;
  onboard::RelativePoseEstimator estimator_;
  io::CsvWriter csv_;
  ReplayMetrics m_;
  std::optional<std::pair<TimeNs, Pose>> last_raw_;
};

// A dataset the replay can say something true about: an IMU that is there,
// mostly finite, without gaps a filter cannot bridge, over the frames' time.
// (Without these an all-NaN IMU printed a table of -nan, a stamp near the end
// of time wrote rows for ever, and an IMU 100 s after the images gave empty
// output, each with exit 0.)
void CheckReplayable(const io::SequenceDataset& data) {
  // A sequence without frames has nothing to replay: "0 frames, marker in
  // 0.0 %" with exit 0 looked like a run.
  if (data.frames().empty()) {
    throw ConfigError(data.dir() + "/images.csv: no frames in the sequence: nothing to replay");
  }
  const std::string imu_csv = data.dir() + "/imu.csv";
  const auto& imu = data.imu();
  if (imu.empty()) throw ConfigError(data.dir() + ": replay needs imu.csv (gyro), and there is none");
  if (imu.size() < 2) {
    throw ConfigError(imu_csv + ": replay needs the gyro, and it has " + std::to_string(imu.size()) +
                      (imu.size() == 1 ? " sample" : " samples"));
  }
  std::size_t finite = 0;
  constexpr double kMaxGapS = 1.0;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    finite += imu[k].w_WB_B.allFinite() ? 1 : 0;
    if (k == 0) continue;
    const double gap = SecondsFromNs(imu[k].t_ns - imu[k - 1].t_ns);
    if (gap > kMaxGapS) {
      throw ConfigError(imu_csv + ": row " + std::to_string(k + 2) + ": " + io::CsvWriter::Num(gap) +
                        " s after the previous sample (the gyro must not stop for more than " +
                        io::CsvWriter::Num(kMaxGapS) + " s)");
    }
  }
  if (2 * finite < imu.size()) {
    throw ConfigError(imu_csv + ": " + std::to_string(imu.size() - finite) + " of " + std::to_string(imu.size()) +
                      " gyro samples are not finite numbers");
  }
  {
    const TimeNs f0 = data.frames().front().t_ns, f1 = data.frames().back().t_ns;
    if (f1 < imu.front().t_ns || f0 > imu.back().t_ns) {
      throw ConfigError(data.dir() + ": the frames (" + io::CsvWriter::Num(SecondsFromNs(f0)) + " to " +
                        io::CsvWriter::Num(SecondsFromNs(f1)) + " s) and imu.csv (" +
                        io::CsvWriter::Num(SecondsFromNs(imu.front().t_ns)) + " to " +
                        io::CsvWriter::Num(SecondsFromNs(imu.back().t_ns)) + " s) do not overlap");
    }
  }
}

// The lag: the shift of the truth that best matches the filter's outputs
// (outputs whose shifted truth lies outside the ground truth left out).
std::optional<double> FilteredLag(const io::SequenceDataset& data, const ReplayMetrics& m) {
  constexpr double kMaxShiftS = 0.2;
  std::vector<TimeNs> shift_t;
  std::vector<Eigen::Vector3d> shift_p;
  for (std::size_t k = 0; k < m.lag_t.size(); ++k) {
    if (data.GroundTruthAt(m.lag_t[k] - NsFromSeconds(kMaxShiftS)) &&
        data.GroundTruthAt(m.lag_t[k] + NsFromSeconds(kMaxShiftS))) {
      shift_t.push_back(m.lag_t[k]);
      shift_p.push_back(m.lag_p[k]);
    }
  }
  if (shift_t.empty()) return std::nullopt;
  return estimation::BestTimeShift(
      shift_t, shift_p, [&](TimeNs t) -> Eigen::Vector3d { return data.GroundTruthAt(t)->translation(); }, kMaxShiftS);
}

nlohmann::json MetricsJson(const std::string& sequence_dir, const io::SequenceDataset& data,
                           const estimation::RelativePoseFilterConfig& fc, const Replay& replay) {
  const ReplayMetrics& m = replay.metrics();
  const estimation::FilterCounters& c = replay.estimator().filter().counters();
  const std::size_t frames = data.frames().size();
  nlohmann::json metrics = {
      {"sequence", sequence_dir},
      {"filter", estimation::ToString(fc.form)},
      {"frames", frames},
      {"detection_rate",
       frames == 0 ? 0.0
                   : static_cast<double>(replay.estimator().vision_counters().trusted) / static_cast<double>(frames)},
      {"rejected_outliers", c.rejected_outliers + c.rejected_gate},
      {"rejected_by_rule", c.rejected_outliers},
      {"rejected_by_gate", c.rejected_gate},
      {"rejected_invalid", c.rejected_invalid},
      {"dropped_out_of_order", c.dropped_out_of_order},
      {"dropped_too_old", c.dropped_too_old},
      {"reacquisitions", c.reacquisitions},
      {"lost_seconds", m.lost_outputs * 0.02},
      {"bad_frames", m.bad_frames},
      {"outputs", m.outputs}};
  if (m.raw.n > 0) metrics["raw"] = io::PoseRmseJson(m.raw.Value(), m.raw.n);
  if (m.filtered.n > 0) metrics["filtered"] = io::PoseRmseJson(m.filtered.Value(), m.filtered.n);
  if (m.posterior.n > 0) {
    metrics["filtered_at_exposures"] = io::PoseRmseJson(m.posterior.Value(), m.posterior.n);
    metrics["raw_at_accepted_exposures"] = io::PoseRmseJson(m.raw_at_posterior.Value(), m.raw_at_posterior.n);
  }
  if (const std::optional<double> lag = FilteredLag(data, m)) metrics["filtered_lag_s"] = *lag;
  if (m.leg_n > 0) metrics["leg_angle_rmse_deg"] = m.LegRmseDeg();
  if (m.platform_n > 0) {
    metrics["platform_roll_rmse_deg"] = m.PlatformRmseDeg().x();
    metrics["platform_pitch_rmse_deg"] = m.PlatformRmseDeg().y();
  }
  return metrics;
}

// The summary line and a table shaped like the paper's Table 2.
void PrintSummary(const std::string& sequence_dir, const estimation::RelativePoseFilterConfig& fc, const Replay& replay,
                  const nlohmann::json& metrics) {
  const ReplayMetrics& m = replay.metrics();
  const estimation::FilterCounters& c = replay.estimator().filter().counters();
  std::printf(
      "%s: %zu frames, marker in %.1f %%, filter %s: %lld accepted, %lld rejected, %lld invalid inputs, "
      "lost %.2f s\n",
      sequence_dir.c_str(), metrics["frames"].get<std::size_t>(), 100.0 * metrics["detection_rate"].get<double>(),
      estimation::ToString(fc.form), static_cast<long long>(c.accepted),
      static_cast<long long>(c.rejected_outliers + c.rejected_gate), static_cast<long long>(c.rejected_invalid),
      m.lost_outputs * 0.02);
  if (m.raw.n == 0 || m.filtered.n == 0) return;
  const char* names[] = {"x (cm)", "y (cm)", "z (cm)", "roll (deg)", "pitch (deg)", "yaw (deg)"};
  const auto table = [&](const Eigen::Matrix<double, 6, 1>& a, const Eigen::Matrix<double, 6, 1>& b) {
    for (int k = 0; k < 6; ++k) {
      const double s = k < 3 ? 100.0 : 1 / kDeg;
      std::printf("  %-12s                           %8.2f   %8.2f\n", names[k], s * a(k), s * b(k));
    }
  };
  std::printf("RMSE of X_PB (cf. the paper's Table 2)   raw vision   filtered\n");
  table(m.raw.Value(), m.filtered.Value());
  if (m.posterior.n > 0) {
    std::printf("at the accepted exposures (the filter right after each frame):\n");
    table(m.raw_at_posterior.Value(), m.posterior.Value());
  }
  if (metrics.contains("filtered_lag_s")) {
    std::printf("  lag of the filtered position (ms)      %8s   %8.1f\n", "",
                1e3 * metrics["filtered_lag_s"].get<double>());
  }
  if (m.leg_n > 0) std::printf("  leg angle (deg)                        %8s   %8.2f\n", "", m.LegRmseDeg());
  if (m.platform_n > 0) {
    std::printf("  platform roll (deg)                    %8s   %8.2f\n", "", m.PlatformRmseDeg().x());
    std::printf("  platform pitch (deg)                   %8s   %8.2f\n", "", m.PlatformRmseDeg().y());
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
  bool force = false;
  app.add_flag("--force", force, "replace the replay already in --out");
  FPR_PARSE(app, argc, argv);
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);

  try {
    const io::SequenceDataset data = io::SequenceDataset::Open(sequence_dir);
    CheckReplayable(data);
    if (!data.extrinsics()) throw ConfigError(sequence_dir + ": replay needs extrinsics.yaml (X_BC, X_PM)");
    estimation::RelativePoseFilterConfig fc;
    bool use_leg_joint = true;
    if (!config_file.empty()) fc = apps::LoadFilterConfig(config_file, fc, use_leg_joint);
    if (!filter_name.empty())
      fc.form = filter_name == "paper" ? estimation::FilterForm::kPaper : estimation::FilterForm::kErrorState;
    std::optional<model::RobotDescription> robot;
    if (!data.robot_file().empty() && data.meta().leg >= 0) robot = model::LoadRobotDescription(data.robot_file());
    if (robot && data.meta().leg >= static_cast<int>(robot->joints.size())) {
      throw ConfigError(data.dir() + "/meta.yaml: drone.leg is " + std::to_string(data.meta().leg) + ", but " +
                        data.robot_file() + " has " + std::to_string(robot->joints.size()) + " legs (0 to " +
                        std::to_string(robot->joints.size() - 1) + ")");
    }
    const model::JointDescription* joint = robot ? &robot->joints[static_cast<std::size_t>(data.meta().leg)] : nullptr;
    // The leg's joint shapes the error-state form's motion model (B on a
    // circle about it); `use_leg_joint: false` in --config turns that off.
    if (joint && use_leg_joint) fc.leg_joint = *joint;

    io::PrepareRunFolder(out_dir, {"metrics.json", "estimates.csv"}, force);
    Replay replay(data, fc, joint, out_dir);
    replay.Run();
    const nlohmann::json metrics = MetricsJson(sequence_dir, data, fc, replay);
    replay.Close();
    io::WriteFileAtomically(out_dir + "/metrics.json", metrics.dump(2) + "\n");
    PrintSummary(sequence_dir, fc, replay, metrics);
    if (replay.metrics().bad_frames > 0) {
      std::fprintf(stderr, "fpr-replay: %d of %zu frames skipped (named above)\n", replay.metrics().bad_frames,
                   data.frames().size());
      if (replay.metrics().bad_frames == static_cast<int>(data.frames().size())) return kExitBadInput;
      return kExitPartial;
    }
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-replay", e);
  }
  return 0;
}
