#include "fpr/io/sequence.h"

#include <cerrno>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "fpr/common/config.h"
#include "fpr/common/files.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/output.h"

namespace fpr::io {

namespace fs = std::filesystem;

namespace {

SequenceMeta ParseMeta(const ConfigNode& root, const std::string& dir) {
  root.ExpectOnlyKeys({"format", "marker", "rates", "camera_latency_s", "drone", "description"});
  const std::string format = root.GetString("format");
  if (format != kSequenceFormat) {
    root.Child("format").Fail("unsupported format '" + format + "' (this build reads " + kSequenceFormat + ")");
  }
  SequenceMeta m;
  const ConfigNode marker = root.Child("marker");
  marker.ExpectOnlyKeys({"family", "id", "size", "dictionary"});
  m.marker.family = marker.GetString("family");
  m.marker.id = static_cast<int>(marker.GetInt("id", 0, 1 << 20));
  m.marker.size = marker.GetDouble("size", Range::Positive());
  if (marker.Has("dictionary")) {
    const fs::path d = marker.GetString("dictionary");
    m.marker.dictionary_file = d.is_absolute() ? d.string() : (fs::path(dir) / d).string();
  }
  try {
    (void)vision::BackendOf(m.marker.family, m.marker.dictionary_file);
  } catch (const ConfigError& e) {
    marker.Child("family").Fail(e.what());
  }
  if (const auto rates = root.OptionalChild("rates")) {
    rates->ExpectOnlyKeys({"camera_hz", "imu_hz"});
    if (rates->Has("camera_hz")) m.camera_rate_hz = rates->GetDouble("camera_hz", Range::Positive());
    if (rates->Has("imu_hz")) m.imu_rate_hz = rates->GetDouble("imu_hz", Range::NonNegative());
  }
  if (root.Has("camera_latency_s")) m.camera_latency_s = root.GetDouble("camera_latency_s", Range::Closed(0, 1));
  if (const auto drone = root.OptionalChild("drone")) {
    drone->ExpectOnlyKeys({"leg"});
    m.leg = static_cast<int>(drone->GetInt("leg", 0, 64));
  }
  if (root.Has("description")) m.description = root.GetString("description");
  return m;
}

std::string MetaYaml(const SequenceMeta& m) {
  std::string y = std::string("format: ") + kSequenceFormat + "\n";
  y += "marker: {family: \"" + m.marker.family + "\", id: " + std::to_string(m.marker.id) +
       ", size: " + CsvWriter::Num(m.marker.size);
  if (!m.marker.dictionary_file.empty()) y += ", dictionary: \"" + m.marker.dictionary_file + "\"";
  y += "}\n";
  y += "rates: {camera_hz: " + CsvWriter::Num(m.camera_rate_hz) + ", imu_hz: " + CsvWriter::Num(m.imu_rate_hz) + "}\n";
  y += "camera_latency_s: " + CsvWriter::Num(m.camera_latency_s) + "\n";
  if (m.leg >= 0) y += "drone: {leg: " + std::to_string(m.leg) + "}\n";
  if (!m.description.empty()) y += "description: \"" + m.description + "\"\n";
  return y;
}

const char* const kPoseColumns[] = {"px", "py", "pz", "qw", "qx", "qy", "qz"};

// The pose in columns `prefix`px .. `prefix`qz of row r.
class PoseColumns {
 public:
  PoseColumns(const CsvTable& table, const std::string& prefix) : table_(table) {
    for (int k = 0; k < 7; ++k) cols_[k] = table.Column(prefix + kPoseColumns[k]);
  }
  Pose Row(std::size_t r) const {
    const auto v = [&](int k) { return table_.Double(r, cols_[k]); };
    // A truth or a motion capture is finite: a NaN in it would reach every
    // result computed against it (a NaN hand-eye calibration called good).
    for (int k = 0; k < 7; ++k) {
      if (!std::isfinite(v(k))) {
        throw ConfigError(table_.path() + ": row " + std::to_string(r + 1) + ": the pose is not finite (" +
                          table_.Header(cols_[k]) + " = " + table_.Cell(r, cols_[k]) + ")");
      }
    }
    const Eigen::Quaterniond q(v(3), v(4), v(5), v(6));
    if (!(q.norm() > 1e-9)) throw ConfigError(table_.path() + ": row " + std::to_string(r + 1) + ": zero quaternion");
    return PoseFromPositionQuaternion(Eigen::Vector3d(v(0), v(1), v(2)), q);
  }

 private:
  const CsvTable& table_;
  std::size_t cols_[7];
};

void AppendPose(std::vector<std::string>& row, const Pose& X) {
  const PositionQuaternion pq = ToPositionQuaternion(X);
  for (double v : {pq.p.x(), pq.p.y(), pq.p.z(), pq.q.w(), pq.q.x(), pq.q.y(), pq.q.z()}) {
    row.push_back(CsvWriter::Num(v));
  }
}

std::vector<std::string> PoseHeader(std::vector<std::string> header, const std::string& prefix) {
  for (const char* c : kPoseColumns) header.push_back(prefix + c);
  return header;
}

// Position linear, rotation slerp, a in [0, 1].
Pose Interpolate(const Pose& a0, const Pose& a1, double a) {
  Pose X = Pose::Identity();
  X.translation() = (1 - a) * a0.translation() + a * a1.translation();
  X.linear() = Eigen::Quaterniond(a0.linear()).slerp(a, Eigen::Quaterniond(a1.linear())).toRotationMatrix();
  return X;
}

// Appends a sample read from row r of `path`; stamps must increase.
template <typename Sample>
void AppendIncreasing(std::vector<Sample>& v, Sample s, const fs::path& path, std::size_t r) {
  if (!v.empty() && s.t_ns <= v.back().t_ns) {
    throw ConfigError(path.string() + ": row " + std::to_string(r + 1) + ": t_ns does not increase");
  }
  v.push_back(std::move(s));
}

// The samples around t_ns (by .t_ns) and the fraction between them; nullopt
// outside the samples.
template <typename Sample>
std::optional<std::pair<const Sample*, double>> Bracket(const std::vector<Sample>& v, TimeNs t_ns) {
  if (v.empty() || t_ns < v.front().t_ns || t_ns > v.back().t_ns) return std::nullopt;
  const auto hi = std::lower_bound(v.begin(), v.end(), t_ns, [](const Sample& s, TimeNs t) { return s.t_ns < t; });
  if (hi->t_ns == t_ns) return std::make_pair(&*hi, 0.0);
  const auto lo = hi - 1;
  return std::make_pair(&*lo, static_cast<double>(t_ns - lo->t_ns) / static_cast<double>(hi->t_ns - lo->t_ns));
}

// Creates DIR/images and returns the path of images.csv; refuses a folder that
// already holds a sequence.
std::string PrepareFolder(const std::string& dir) {
  for (const char* f : {"meta.yaml", "images.csv", "images.csv.partial"}) {
    if (PathExists(fs::path(dir) / f)) {
      throw ConfigError(dir + ": already holds a sequence (" + f + "); choose an empty folder");
    }
  }
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "images", ec);
  if (ec) throw ConfigError(dir + ": cannot create the sequence folder (" + ec.message() + ")");
  return (fs::path(dir) / "images.csv").string();
}

}  // namespace

SequenceDataset SequenceDataset::Open(const std::string& dir) {
  if (!IsDirectory(dir)) throw ConfigError(dir + ": not a sequence folder (no such directory)");
  if (!IsRegularFile(fs::path(dir) / "meta.yaml")) {
    if (PathExists(fs::path(dir) / "images.csv.partial")) {
      throw ConfigError(dir +
                        ": an incomplete sequence (its writer stopped before the end: images.csv.partial, no "
                        "meta.yaml)");
    }
    throw ConfigError(dir + ": not a sequence folder (no meta.yaml)");
  }
  SequenceDataset d;
  d.dir_ = dir;
  d.meta_ = ParseMeta(ConfigNode::LoadFile((fs::path(dir) / "meta.yaml").string()), dir);
  d.camera_ = io::LoadCameraInfoYaml((fs::path(dir) / "camera.yaml").string());
  if (const fs::path e = fs::path(dir) / "extrinsics.yaml"; PathExists(e)) d.extrinsics_ = LoadExtrinsics(e.string());

  const CsvTable images = CsvTable::Load((fs::path(dir) / "images.csv").string());
  const std::size_t ct = images.Column("t_ns");
  const std::size_t cf = images.Column("file");
  for (std::size_t r = 0; r < images.Rows(); ++r) {
    SequenceFrame f{images.Int64(r, ct), images.Cell(r, cf)};
    if (!d.frames_.empty() && f.t_ns <= d.frames_.back().t_ns) {
      throw ConfigError(images.path() + ": row " + std::to_string(r + 1) + ": t_ns " + std::to_string(f.t_ns) +
                        " does not increase");
    }
    if (!IsRegularFile(fs::path(dir) / f.file)) {
      throw ConfigError(images.path() + ": row " + std::to_string(r + 1) + ": image '" + f.file + "' does not exist");
    }
    d.frames_.push_back(std::move(f));
  }

  if (const fs::path g = fs::path(dir) / "groundtruth.csv"; PathExists(g)) {
    const CsvTable truth = CsvTable::Load(g.string());
    const std::size_t tc = truth.Column("t_ns");
    const PoseColumns pose(truth, "");
    for (std::size_t r = 0; r < truth.Rows(); ++r) {
      AppendIncreasing(d.groundtruth_, PoseSample{truth.Int64(r, tc), pose.Row(r)}, g, r);
    }
  }
  if (const fs::path m = fs::path(dir) / "mocap.csv"; PathExists(m)) {
    const CsvTable mocap = CsvTable::Load(m.string());
    const std::size_t tc = mocap.Column("t_ns");
    const PoseColumns body(mocap, "b_"), platform(mocap, "p_");
    for (std::size_t r = 0; r < mocap.Rows(); ++r) {
      AppendIncreasing(d.mocap_, MocapSample{mocap.Int64(r, tc), body.Row(r), platform.Row(r)}, m, r);
    }
  }
  if (const fs::path u = fs::path(dir) / "imu.csv"; PathExists(u)) {
    const CsvTable imu = CsvTable::Load(u.string());
    const std::size_t tc = imu.Column("t_ns");
    const char* const names[] = {"wx", "wy", "wz", "roll", "pitch", "yaw"};
    std::size_t c[6];
    for (int k = 0; k < 6; ++k) c[k] = imu.Column(names[k]);
    const bool vel = imu.HasColumn("vx");
    std::size_t cv[3] = {0, 0, 0};
    if (vel) {
      cv[0] = imu.Column("vx");
      cv[1] = imu.Column("vy");
      cv[2] = imu.Column("vz");
    }
    for (std::size_t r = 0; r < imu.Rows(); ++r) {
      ImuSample s;
      s.t_ns = imu.Int64(r, tc);
      // Values are kept as read (NaN included): rejecting them is the filter's job.
      s.w_WB_B = {imu.Double(r, c[0]), imu.Double(r, c[1]), imu.Double(r, c[2])};
      s.rpy_O = {imu.Double(r, c[3]), imu.Double(r, c[4]), imu.Double(r, c[5])};
      if (vel) {
        s.has_velocity = true;
        s.v_WB_B = {imu.Double(r, cv[0]), imu.Double(r, cv[1]), imu.Double(r, cv[2])};
      }
      AppendIncreasing(d.imu_, s, u, r);
    }
  }
  if (const fs::path rf = fs::path(dir) / "robot.yaml"; PathExists(rf)) d.robot_file_ = rf.string();
  if (d.meta_.leg >= 0 && d.robot_file_.empty()) {
    throw ConfigError(dir + "/meta.yaml: drone.leg is set but the sequence has no robot.yaml");
  }
  return d;
}

std::optional<Pose> SequenceDataset::GroundTruthAt(TimeNs t_ns) const {
  const auto b = Bracket(groundtruth_, t_ns);
  if (!b) return std::nullopt;
  if (b->second == 0.0) return b->first->X;
  return Interpolate(b->first->X, (b->first + 1)->X, b->second);
}

std::optional<MocapSample> SequenceDataset::MocapAt(TimeNs t_ns) const {
  const auto b = Bracket(mocap_, t_ns);
  if (!b) return std::nullopt;
  if (b->second == 0.0) return *b->first;
  const MocapSample &lo = *b->first, &hi = *(b->first + 1);
  return MocapSample{t_ns, Interpolate(lo.X_WB, hi.X_WB, b->second), Interpolate(lo.X_WP, hi.X_WP, b->second)};
}

std::optional<Pose> SequenceDataset::CameraToMarkerAt(TimeNs t_ns) const {
  const std::optional<Pose> X_PB = GroundTruthAt(t_ns);
  if (!X_PB || !extrinsics_) return std::nullopt;
  return Compose(Compose(Inverse(extrinsics_->X_BC), Inverse(*X_PB)), extrinsics_->X_PM);
}

SequenceWriter::SequenceWriter(const std::string& dir, const SequenceMeta& meta, const vision::CameraModel& camera,
                               const std::optional<Extrinsics>& extrinsics)
    : dir_(dir),
      meta_yaml_(MetaYaml(meta)),
      camera_(camera),
      images_(PrepareFolder(dir), {"t_ns", "file"}),
      exceptions_(std::uncaught_exceptions()) {
  io::SaveCameraInfoYaml(camera, (fs::path(dir) / "camera.yaml").string());
  if (extrinsics) SaveExtrinsics(*extrinsics, (fs::path(dir) / "extrinsics.yaml").string());
}

SequenceWriter::~SequenceWriter() {
  if (finished_ || std::uncaught_exceptions() > exceptions_) return;  // a failed writer: no meta.yaml
  try {
    Finish();
  } catch (const ConfigError&) {
    // Left incomplete (no meta.yaml); a caller that must know calls Finish.
  }
}

void SequenceWriter::Finish() {
  if (finished_) return;
  images_.Close();
  for (std::optional<CsvWriter>* w : {&groundtruth_, &imu_, &mocap_}) {
    if (*w) (*w)->Close();
  }
  // Last: its presence marks a complete sequence.
  WriteFileAtomically((fs::path(dir_) / "meta.yaml").string(), meta_yaml_);
  finished_ = true;
}

void SequenceWriter::AddFrame(TimeNs t_ns, const cv::Mat& gray) {
  if (frames_ > 0 && t_ns <= last_frame_) {
    throw std::invalid_argument("SequenceWriter: frame stamp " + std::to_string(t_ns) + " not after " +
                                std::to_string(last_frame_));
  }
  if (gray.type() != CV_8UC1 || gray.cols != camera_.width || gray.rows != camera_.height) {
    throw std::invalid_argument("SequenceWriter: expected an 8-bit grey image of " + std::to_string(camera_.width) +
                                "x" + std::to_string(camera_.height));
  }
  char name[32];
  std::snprintf(name, sizeof name, "images/%06d.png", frames_);
  errno = 0;
  if (!cv::imwrite((fs::path(dir_) / name).string(), gray)) {
    // libpng says only "write error"; the disk's state says why.
    throw ConfigError(dir_ + "/" + name + ": cannot write (" + WriteFailureReason(dir_ + "/" + name) + ")");
  }
  images_.Row({std::to_string(t_ns), name});
  last_frame_ = t_ns;
  ++frames_;
}

void SequenceWriter::AddImu(const ImuSample& u) {
  if (imu_ && u.t_ns <= last_imu_) {
    throw std::invalid_argument("SequenceWriter: IMU stamp " + std::to_string(u.t_ns) + " not after " +
                                std::to_string(last_imu_));
  }
  const auto n = [](double v) { return CsvWriter::Num(v); };
  if (!imu_) {
    imu_velocity_ = u.has_velocity;
    std::vector<std::string> header = {"t_ns", "wx", "wy", "wz", "roll", "pitch", "yaw"};
    if (imu_velocity_) header.insert(header.end(), {"vx", "vy", "vz"});
    imu_.emplace((fs::path(dir_) / "imu.csv").string(), header);
  }
  std::vector<std::string> row = {std::to_string(u.t_ns), n(u.w_WB_B.x()), n(u.w_WB_B.y()), n(u.w_WB_B.z()),
                                  n(u.rpy_O.x()),         n(u.rpy_O.y()),  n(u.rpy_O.z())};
  if (imu_velocity_) row.insert(row.end(), {n(u.v_WB_B.x()), n(u.v_WB_B.y()), n(u.v_WB_B.z())});
  imu_->Row(row);
  last_imu_ = u.t_ns;
}

void SequenceWriter::CopyRobotFile(const std::string& path) {
  std::error_code ec;
  fs::copy_file(path, fs::path(dir_) / "robot.yaml", fs::copy_options::overwrite_existing, ec);
  if (ec) throw ConfigError(path + ": cannot copy into the sequence (" + ec.message() + ")");
}

void SequenceWriter::AddGroundTruth(TimeNs t_ns, const Pose& X_PB) {
  if (any_truth_ && t_ns <= last_truth_) {
    throw std::invalid_argument("SequenceWriter: ground-truth stamp " + std::to_string(t_ns) + " not after " +
                                std::to_string(last_truth_));
  }
  if (!groundtruth_) groundtruth_.emplace((fs::path(dir_) / "groundtruth.csv").string(), PoseHeader({"t_ns"}, ""));
  std::vector<std::string> row = {std::to_string(t_ns)};
  AppendPose(row, X_PB);
  groundtruth_->Row(row);
  last_truth_ = t_ns;
  any_truth_ = true;
}

void SequenceWriter::AddMocap(TimeNs t_ns, const Pose& X_WB, const Pose& X_WP) {
  if (mocap_ && t_ns <= last_mocap_) {
    throw std::invalid_argument("SequenceWriter: mocap stamp " + std::to_string(t_ns) + " not after " +
                                std::to_string(last_mocap_));
  }
  if (!mocap_) {
    mocap_.emplace((fs::path(dir_) / "mocap.csv").string(), PoseHeader(PoseHeader({"t_ns"}, "b_"), "p_"));
  }
  std::vector<std::string> row = {std::to_string(t_ns)};
  AppendPose(row, X_WB);
  AppendPose(row, X_WP);
  mocap_->Row(row);
  last_mocap_ = t_ns;
}

}  // namespace fpr::io
