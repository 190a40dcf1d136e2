// Sequence datasets (docs/formats.md): one drone's recording, replayable,
// and what the synthetic camera and the simulator write.
//
//   DIR/meta.yaml        format fpr-sequence/1, marker {family, id, size[, dictionary]}, rates
//   DIR/camera.yaml      ROS camera_info
//   DIR/extrinsics.yaml  X_BC and X_PM (optional for vision-only sequences)
//   DIR/images.csv       t_ns,file   (file relative to DIR, e.g. images/000000.png)
//   DIR/groundtruth.csv  t_ns,px,py,pz,qw,qx,qy,qz = X_PB (optional)
//   DIR/mocap.csv        t_ns,b_px..b_qz,p_px..p_qz = X_WB, X_WP (optional): a motion-capture
//                        system's view (the simulator's truth), for hand-eye calibration and
//                        the platform's attitude
//   DIR/imu.csv          t_ns,wx,wy,wz,roll,pitch,yaw[,vx,vy,vz] (optional): gyro w_WB_B (rad/s),
//                        the autopilot's attitude (rad, in its own level frame), body velocity (m/s)
//   DIR/robot.yaml       the robot description (optional; meta.yaml's drone.leg says which leg)
//
// Image time stamps are the exposure times; meta.yaml's camera latency is the
// delay from exposure to delivery on board (replay applies it).
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fpr/common/pose.h"
#include "fpr/common/time.h"
#include "fpr/io/csv.h"
#include "fpr/io/extrinsics.h"
#include "fpr/vision/camera_model.h"
#include "fpr/vision/marker.h"

namespace fpr::io {

inline constexpr const char* kSequenceFormat = "fpr-sequence/1";

struct SequenceMeta {
  vision::MarkerSpec marker;  // dictionary_file, when set, is resolved against DIR on reading
  double camera_rate_hz = 20.0;
  double imu_rate_hz = 0.0;       // 0: no IMU in this sequence
  double camera_latency_s = 0.0;  // exposure to delivery
  int leg = -1;                   // the drone's leg in robot.yaml; -1: none
  std::string description;
};

struct ImuSample {
  TimeNs t_ns = 0;
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_O = Eigen::Vector3d::Zero();  // the autopilot's roll, pitch, yaw in its level frame O_i (eq. 24)
  bool has_velocity = false;
  Eigen::Vector3d v_WB_B = Eigen::Vector3d::Zero();
};

struct SequenceFrame {
  TimeNs t_ns = 0;
  std::string file;  // relative to the dataset folder
};

struct PoseSample {
  TimeNs t_ns = 0;
  Pose X = Pose::Identity();
};

struct MocapSample {
  TimeNs t_ns = 0;
  Pose X_WB = Pose::Identity();
  Pose X_WP = Pose::Identity();
};

class SequenceDataset {
 public:
  // Reads and checks meta.yaml, camera.yaml, images.csv and, when present,
  // extrinsics.yaml, groundtruth.csv, imu.csv and mocap.csv. Throws ConfigError naming the file,
  // line and key (stamps must increase; listed images must exist).
  static SequenceDataset Open(const std::string& dir);

  const std::string& dir() const { return dir_; }
  const SequenceMeta& meta() const { return meta_; }
  const vision::CameraModel& camera() const { return camera_; }
  const std::optional<Extrinsics>& extrinsics() const { return extrinsics_; }
  const std::vector<SequenceFrame>& frames() const { return frames_; }
  const std::vector<PoseSample>& groundtruth() const { return groundtruth_; }  // X_PB
  const std::vector<ImuSample>& imu() const { return imu_; }
  const std::vector<MocapSample>& mocap() const { return mocap_; }
  // DIR/robot.yaml when the sequence has one, else empty.
  const std::string& robot_file() const { return robot_file_; }
  std::string ImagePath(const SequenceFrame& frame) const { return dir_ + "/" + frame.file; }

  // X_PB at `t_ns`: exact at a sample, interpolated between two (position
  // linear, rotation slerp); nullopt outside the samples or without ground truth.
  std::optional<Pose> GroundTruthAt(TimeNs t_ns) const;
  // X_CM = X_CB X_BP X_PM at `t_ns` (eq. 14 read backwards), from the ground
  // truth and the extrinsics; nullopt when either is missing.
  std::optional<Pose> CameraToMarkerAt(TimeNs t_ns) const;
  // X_WB and X_WP at `t_ns`, interpolated as GroundTruthAt; nullopt outside
  // the samples or without mocap.csv.
  std::optional<MocapSample> MocapAt(TimeNs t_ns) const;

 private:
  std::string dir_;
  SequenceMeta meta_;
  vision::CameraModel camera_;
  std::optional<Extrinsics> extrinsics_;
  std::vector<SequenceFrame> frames_;
  std::vector<PoseSample> groundtruth_;
  std::vector<ImuSample> imu_;
  std::vector<MocapSample> mocap_;
  std::string robot_file_;
};

// Writes a dataset. The folder is created; it must not already hold a
// sequence (nothing is overwritten by accident). Images are written as PNG,
// losslessly, named by frame index; the CSV files grow as ".partial" and
// meta.yaml comes last, so that a writer stopped early (an exception, a
// signal) leaves a folder Open refuses as incomplete.
class SequenceWriter {
 public:
  SequenceWriter(const std::string& dir, const SequenceMeta& meta, const vision::CameraModel& camera,
                 const std::optional<Extrinsics>& extrinsics);
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;
  // Finishes unless an exception is unwinding (the folder then has no
  // meta.yaml: an incomplete sequence, refused by Open).
  ~SequenceWriter();
  // Completes the CSV files and writes meta.yaml, last. Throws ConfigError
  // on a write error.
  void Finish();
  // Throws std::invalid_argument for a stamp not after the previous one or an
  // image of the wrong size or type; ConfigError for a write error.
  void AddFrame(TimeNs t_ns, const cv::Mat& gray);
  void AddGroundTruth(TimeNs t_ns, const Pose& X_PB);
  void AddImu(const ImuSample& sample);
  void AddMocap(TimeNs t_ns, const Pose& X_WB, const Pose& X_WP);
  // Copies a robot description into the dataset as robot.yaml.
  void CopyRobotFile(const std::string& path);
  int frames() const { return frames_; }

 private:
  std::string dir_;
  std::string meta_yaml_;
  vision::CameraModel camera_;
  CsvWriter images_;
  std::optional<CsvWriter> groundtruth_;
  std::optional<CsvWriter> imu_;
  std::optional<CsvWriter> mocap_;
  TimeNs last_mocap_ = 0;
  bool imu_velocity_ = false;
  TimeNs last_imu_ = 0;
  int frames_ = 0;
  TimeNs last_frame_ = 0;
  int exceptions_ = 0;  // std::uncaught_exceptions() at construction
  bool finished_ = false;
  TimeNs last_truth_ = 0;
  bool any_truth_ = false;
};

}  // namespace fpr::io
