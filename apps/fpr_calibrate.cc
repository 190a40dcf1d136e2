// fpr-calibrate: the calibration wizard a lab runs once per drone.
//
//   intrinsics  board views (folder, files, video or camera) -> camera_info YAML (+ ViSP XML)
//   handeye     hand-eye dataset (images + mocap.csv)        -> extrinsics.yaml (X_BC, X_PM)
//   synth       synthetic board views or hand-eye datasets with a known truth
//   check       an old calibration against a dataset: reprojection residuals
//
// Bad input ends with a one-line reason on stderr and exit code 2; the
// calibrations write nothing when they fail.
#include <unistd.h>

#include <glog/logging.h>
#include <CLI/CLI.hpp>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "data_path.h"
#include "exit_code.h"
#include "fpr/calib/hand_eye.h"
#include "fpr/calib/intrinsics.h"
#include "fpr/common/config.h"
#include "fpr/common/files.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/csv.h"
#include "fpr/io/extrinsics.h"
#include "fpr/io/image_source.h"
#include "fpr/io/output.h"
#include "fpr/io/sequence.h"
#include "fpr/model/robot_description.h"
#include "fpr/synth/calibration_data.h"
#include "fpr/vision/board.h"
#include "fpr/vision/marker.h"
#include "fpr/vision/marker_detector.h"
#include "live_display.h"

namespace {

using namespace fpr;
namespace fs = std::filesystem;

// A progress bar on stderr when it is a terminal, else one line at the end.
class Progress {
 public:
  Progress(std::string label, int total, bool quiet)
      : label_(std::move(label)), total_(total), tty_(!quiet && isatty(2)), quiet_(quiet) {}
  void Step(int done, const std::string& note = "") {
    if (!tty_) return;
    const int width = 30;
    const int filled = total_ > 0 ? std::min(width, width * done / total_) : width;
    std::fprintf(stderr, "\r%s [%s%s] %d/%d %s\033[K", label_.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total_, note.c_str());
  }
  void Done(const std::string& summary) {
    if (quiet_) return;
    if (tty_) std::fprintf(stderr, "\r\033[K");
    std::fprintf(stderr, "%s: %s\n", label_.c_str(), summary.c_str());
  }

 private:
  std::string label_;
  int total_;
  bool tty_, quiet_;
};

std::string Fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Fmt(const char* format, ...) {
  char buf[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  return buf;
}

void WriteText(const std::string& path, const std::string& text) { io::WriteFileAtomically(path, text); }

std::string YamlList(const double* v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + io::CsvWriter::Num(v[i]);
  return s + "]";
}

std::string YamlQuoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return out + "\"";
}

// ---------------------------------------------------------------- intrinsics

struct IntrinsicsArgs {
  std::string board, folder, video, device, out, visp_xml, report, name = "camera", keys, screenshot;
  std::vector<std::string> images;
  int every = 1, max_views = 60, device_frames = 400;
  bool fit_k3 = false, quiet = false, live = false;
};

std::string IntrinsicsReport(const vision::BoardSpec& board, const calib::IntrinsicsResult& r) {
  const vision::CameraModel& c = r.camera;
  std::string s = "# Camera intrinsics\n\n";
  s += "Board `" + board.text + "`; " + std::to_string(r.used_views) + " of " + std::to_string(r.views.size()) +
       " views used.\n\n";
  s += "| parameter | value | 1-sigma |\n|---|---|---|\n";
  const char* names[9] = {"fx (px)", "fy (px)", "cx (px)", "cy (px)", "k1", "k2", "p1", "p2", "k3"};
  const double values[9] = {
      c.fx, c.fy, c.cx, c.cy, c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3], c.distortion[4]};
  for (int i = 0; i < 9; ++i) {
    s += Fmt("| %s | %.6g | %.3g |\n", names[i], values[i], r.std_dev[static_cast<std::size_t>(i)]);
  }
  s +=
      Fmt("\nGlobal reprojection RMS %.3f px. Image coverage %.0f %% of %dx%d cells; largest tilts %.0f deg about the "
          "image's horizontal axis, %.0f deg about its vertical axis.\n\n",
          r.rms_px, 100 * r.coverage, r.coverage_map.cols, r.coverage_map.rows, r.max_tilt_deg.x(), r.max_tilt_deg.y());
  s += "Coverage (points per cell, image top at the top):\n\n```\n";
  for (int row = 0; row < r.coverage_map.rows; ++row) {
    for (int col = 0; col < r.coverage_map.cols; ++col) s += Fmt("%5d", r.coverage_map.at<int>(row, col));
    s += "\n";
  }
  s += "```\n\n| view | used | points | rms (px) | sharpness | tilt x, y (deg) | reason "
       "|\n|---|---|---|---|---|---|---|\n";
  for (const calib::ViewReport& v : r.views) {
    s += Fmt("| %s | %s | %d | %.3f | %.0f | %.0f, %.0f | %s |\n", v.name.c_str(), v.used ? "yes" : "no", v.points,
             v.rms_px, v.sharpness, v.tilt_deg.x(), v.tilt_deg.y(), v.reason.c_str());
  }
  if (!r.warnings.empty()) {
    s += "\n## Warnings\n\n";
    for (const std::string& w : r.warnings) s += "- " + w + "\n";
  }
  return s;
}

std::unique_ptr<io::ImageSource> OpenIntrinsicsSource(const IntrinsicsArgs& a) {
  if (!a.folder.empty()) return io::OpenFolderSource(a.folder, 1.0);
  if (!a.video.empty()) return io::OpenVideoSource(a.video);
  if (!a.device.empty()) return io::OpenV4l2Source(a.device, 640, 480, 30);
  if (!a.images.empty()) return io::OpenFileListSource(a.images, 1.0);
  throw ConfigError("no input: give --folder, --video, --device or image files");
}

// The views kept for the solve, with their names, their images (for the
// AprilTag grid's second pass) and, for the live display, the coverage of
// the points taken so far.
struct IntrinsicsViews {
  explicit IntrinsicsViews(const vision::BoardSpec& b)
      : board(b), coverage(static_cast<std::size_t>(cover.coverage_cols * cover.coverage_rows), 0) {}
  const vision::BoardSpec& board;
  calib::IntrinsicsOptions cover;  // the coverage grid's size
  std::vector<vision::BoardObservation> views;
  std::vector<std::string> names;
  std::vector<cv::Mat> kept;
  std::vector<int> coverage;
  std::vector<std::array<double, 2>> taken_points;
  int found = 0, width = 0, height = 0;

  std::size_t Cell(const Eigen::Vector2d& p) const {
    const int c = std::clamp(static_cast<int>(cover.coverage_cols * (p.x() + 0.5) / width), 0, cover.coverage_cols - 1);
    const int r =
        std::clamp(static_cast<int>(cover.coverage_rows * (p.y() + 0.5) / height), 0, cover.coverage_rows - 1);
    return static_cast<std::size_t>(r * cover.coverage_cols + c);
  }
  void Take(vision::BoardObservation obs, const io::StampedImage& frame, bool count_coverage) {
    if (count_coverage) {
      for (const Eigen::Vector2d& p : obs.pixels) {
        ++coverage[Cell(p)];
        taken_points.push_back({p.x(), p.y()});
      }
    }
    kept.push_back(board.type == vision::BoardType::kAprilGrid && obs.found ? frame.gray.clone() : cv::Mat());
    found += obs.found;
    views.push_back(std::move(obs));
    names.push_back(frame.name);
  }
  void Undo() {
    for (const Eigen::Vector2d& p : views.back().pixels) --coverage[Cell(p)];
    taken_points.resize(taken_points.size() - views.back().pixels.size());
    views.pop_back();
    names.pop_back();
    kept.pop_back();
    --found;
  }
};

// Live: every frame shown with its detection; views are taken by key (c or
// space: take, u: undo, q or Enter: finish), scripted by --keys (one key
// per frame, '.' for none) for demos and tests. True when finished.
bool LiveIntrinsicsFrame(const IntrinsicsArgs& a, apps::LiveDisplay& live, const io::StampedImage& frame,
                         const vision::BoardObservation& obs, std::size_t key_index, IntrinsicsViews& v,
                         std::string& status) {
  char key = live.PollKey();
  if (key == 0 && key_index < a.keys.size()) key = a.keys[key_index];
  const bool finish = key == 'q' || key == '\r' || key == '\n';
  if (key == 'c' || key == ' ') {
    if (obs.found) {
      v.Take(obs, frame, true);
      status = Fmt("view %d taken (%zu points)", v.found, obs.pixels.size());
    } else {
      status = "no board in this frame: nothing taken";
    }
  } else if (key == 'u' && !v.views.empty()) {
    v.Undo();
    status = Fmt("last view undone: %d left", v.found);
  }
  apps::LiveDisplay::Overlay overlay;
  for (const Eigen::Vector2d& p : obs.pixels) overlay.current.push_back({p.x(), p.y()});
  overlay.taken = v.taken_points;
  overlay.coverage = v.coverage;
  overlay.cols = v.cover.coverage_cols;
  overlay.rows = v.cover.coverage_rows;
  const int covered =
      static_cast<int>(std::count_if(v.coverage.begin(), v.coverage.end(), [](int n) { return n > 0; }));
  overlay.lines = {Fmt("%s: %s   views taken: %d   coverage %.0f %%", v.board.text.c_str(),
                       obs.found ? Fmt("%zu points", obs.pixels.size()).c_str() : "no board", v.found,
                       100.0 * covered / static_cast<double>(v.coverage.size())),
                   status};
  live.Show(frame.gray.data, static_cast<int>(frame.gray.step), overlay);
  return finish || v.found >= a.max_views;
}

// The solve; for the AprilTag grid a second pass: the tags' edges are
// straight only after undistortion, so refined through the first
// calibration the corners lose the lens's bias (calib_intrinsics_test:
// focal error 0.12 % -> 0.01 %).
calib::IntrinsicsResult SolveIntrinsics(const IntrinsicsArgs& a, IntrinsicsViews& v) {
  calib::IntrinsicsOptions o;
  o.fix_k3 = !a.fit_k3;
  calib::IntrinsicsResult r = calib::CalibrateIntrinsics(v.board, v.width, v.height, v.views, v.names, o);
  if (v.board.type == vision::BoardType::kAprilGrid) {
    const vision::BoardDetector second(v.board, r.camera);
    for (std::size_t k = 0; k < v.views.size(); ++k) {
      if (!v.kept[k].empty()) v.views[k] = second.Detect(v.kept[k]);
    }
    r = calib::CalibrateIntrinsics(v.board, v.width, v.height, v.views, v.names, o);
  }
  r.camera.name = a.name;
  return r;
}

int RunIntrinsics(const IntrinsicsArgs& a) {
  const vision::BoardSpec board = vision::ParseBoardSpec(a.board);
  const std::unique_ptr<io::ImageSource> source = OpenIntrinsicsSource(a);
  IntrinsicsViews v(board);
  std::optional<vision::BoardDetector> detector;
  std::unique_ptr<apps::LiveDisplay> live;
  std::string status = "c / space: take the view   u: undo   q / Enter: calibrate";
  Progress progress("detecting " + board.text, a.images.empty() ? 0 : static_cast<int>(a.images.size()),
                    a.quiet || a.live);
  int read = 0;
  io::StampedImage frame;
  for (int k = 0; source->Next(frame); ++k) {
    if (!a.device.empty() && k >= a.device_frames) break;
    if (k % a.every != 0) continue;
    if (!frame.error.empty()) throw ConfigError(frame.name + ": " + frame.error);
    if (v.width == 0) {
      v.width = frame.gray.cols;
      v.height = frame.gray.rows;
      detector.emplace(board, v.width, v.height);
      if (a.live)
        live = std::make_unique<apps::LiveDisplay>(v.width, v.height, "fpr-calibrate intrinsics " + board.text);
    } else if (frame.gray.cols != v.width || frame.gray.rows != v.height) {
      throw ConfigError(Fmt("%s: image is %dx%d but the first was %dx%d (one camera, one size)", frame.name.c_str(),
                            frame.gray.cols, frame.gray.rows, v.width, v.height));
    }
    vision::BoardObservation obs = detector->Detect(frame.gray);
    ++read;
    if (live) {
      if (LiveIntrinsicsFrame(a, *live, frame, obs, static_cast<std::size_t>(read - 1), v, status)) break;
      continue;
    }
    v.Take(std::move(obs), frame, false);
    progress.Step(read, Fmt("board in %d", v.found));
    if (v.found >= a.max_views) break;
  }
  if (live && !a.screenshot.empty()) live->SaveScreenshot(a.screenshot);
  if (live && v.views.empty()) throw ConfigError("no views taken (press c or space with the board in view)");
  if (v.views.empty()) throw ConfigError(source->Describe() + ": no images");
  progress.Done(Fmt("board in %d of %d images", v.found, read));
  const calib::IntrinsicsResult r = SolveIntrinsics(a, v);
  const std::string report = IntrinsicsReport(board, r);
  io::SaveCameraInfoYaml(r.camera, a.out);
  std::printf("%s\n", report.c_str());
  if (!a.visp_xml.empty()) {
    const io::VispXmlFit fit = io::SaveVispXml(r.camera, a.visp_xml);
    std::printf("ViSP XML %s: one radial term each way, kud %.5f (largest error %.3f px), kdu %.5f (%.3f px)\n",
                a.visp_xml.c_str(), fit.kud, fit.max_error_kud_px, fit.kdu, fit.max_error_kdu_px);
  }
  if (!a.report.empty()) WriteText(a.report, report);
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

// ------------------------------------------------------------------ handeye

struct MarkerArgs {
  std::string camera, family, dictionary;
  double size = 0;
  int id = -1;
};

// The marker options with the dataset's meta.yaml as defaults.
void FillMarker(MarkerArgs& m, const io::SequenceDataset& d, vision::CameraModel& camera) {
  const vision::MarkerSpec& spec = d.meta().marker;
  if (m.family.empty()) {
    m.family = spec.family;
    if (m.dictionary.empty()) m.dictionary = spec.dictionary_file;
  }
  if (m.size == 0) m.size = spec.size;
  if (m.id < 0) m.id = spec.id;
  camera = m.camera.empty() ? d.camera() : io::LoadCamera(m.camera);
  if (camera.width <= 0) throw ConfigError(d.dir() + ": no camera (give --camera)");
}

// The motion capture's velocities at t, [v, w] in W, by central differences
// over one mocap period each side (zero where the samples end).
void MocapVelocities(const io::SequenceDataset& d, TimeNs t, calib::Vector6d& V_WB, calib::Vector6d& V_WP) {
  V_WB.setZero();
  V_WP.setZero();
  const auto& m = d.mocap();
  if (m.size() < 2) return;
  const TimeNs h = std::max<TimeNs>(1, (m.back().t_ns - m.front().t_ns) / static_cast<TimeNs>(m.size() - 1));
  const auto a = d.MocapAt(t - h), b = d.MocapAt(t + h);
  if (!a || !b) return;
  const double span = SecondsFromNs(2 * h);
  const auto rate = [&](const Pose& Xa, const Pose& Xb) {
    calib::Vector6d V;
    V.head<3>() = (Xb.translation() - Xa.translation()) / span;
    V.tail<3>() = QuaternionLog(Eigen::Quaterniond(Xb.linear()) * Eigen::Quaterniond(Xa.linear()).conjugate()) / span;
    return V;
  };
  V_WB = rate(a->X_WB, b->X_WB);
  V_WP = rate(a->X_WP, b->X_WP);
}

struct DatasetViews {
  std::vector<calib::HandEyeView> views;
  std::vector<std::string> names;
  int images = 0;
};

// A hand-eye dataset's motion capture must cover every image's stamp.
void CheckMocapCoversImages(const io::SequenceDataset& d) {
  if (d.mocap().empty()) throw ConfigError(d.dir() + "/mocap.csv: missing (a hand-eye dataset needs X_WB and X_WP)");
  int unmatched = 0;
  std::string first_unmatched;
  for (const io::SequenceFrame& f : d.frames()) {
    if (!d.MocapAt(f.t_ns)) {
      if (unmatched++ == 0) first_unmatched = f.file;
    }
  }
  if (unmatched > 0) {
    throw ConfigError(
        Fmt("%s/mocap.csv: %d of %zu images have no motion-capture pose at their stamp (first: %s; mocap "
            "covers %.3f-%.3f s)",
            d.dir().c_str(), unmatched, d.frames().size(), first_unmatched.c_str(),
            SecondsFromNs(d.mocap().front().t_ns), SecondsFromNs(d.mocap().back().t_ns)));
  }
}

// A frame that could not be read, or not of the camera's size, ends the run.
void CheckFrame(const io::StampedImage& frame, const vision::CameraModel& camera) {
  if (!frame.error.empty()) throw ConfigError(frame.name + ": " + frame.error);
  if (frame.gray.cols != camera.width || frame.gray.rows != camera.height) {
    throw ConfigError(Fmt("%s: image is %dx%d but the camera is %dx%d", frame.name.c_str(), frame.gray.cols,
                          frame.gray.rows, camera.width, camera.height));
  }
}

// Detects the marker in every image and pairs it with the motion capture at
// the image's stamp.
DatasetViews ReadHandEyeViews(const io::SequenceDataset& d, const vision::CameraModel& camera, const MarkerArgs& m,
                              bool quiet) {
  CheckMocapCoversImages(d);
  vision::DetectorOptions o;
  o.dictionary_file = m.dictionary;
  const auto detector = vision::MarkerDetector::Create(m.family, camera, o);
  DatasetViews out;
  const auto source = io::OpenSequenceSource(d);
  io::StampedImage frame;
  Progress progress("detecting the marker", static_cast<int>(d.frames().size()), quiet);
  while (source->Next(frame)) {
    ++out.images;
    CheckFrame(frame, camera);
    for (const vision::MarkerDetection& det : detector->Detect(frame.gray)) {
      if (det.id != m.id) continue;
      const io::MocapSample s = *d.MocapAt(frame.t_ns);
      calib::HandEyeView v;
      v.X_WB = s.X_WB;
      v.X_WP = s.X_WP;
      v.corners = det.corners;
      MocapVelocities(d, frame.t_ns, v.V_WB, v.V_WP);
      out.views.push_back(v);
      out.names.push_back(frame.name);
      break;
    }
    progress.Step(out.images, Fmt("marker in %zu", out.views.size()));
  }
  progress.Done(Fmt("marker %s id %d in %zu of %d images", m.family.c_str(), m.id, out.views.size(), out.images));
  return out;
}

struct HandEyeArgs {
  MarkerArgs marker;
  std::string dataset, out, report, board, hold_bc;
  double corner_sigma_px = 0.1, mocap_mm = 0.5, mocap_deg = 0.05;
  bool allow_degenerate = false, quiet = false, time_offset = false;
};

// Board views of a hand-eye dataset whose platform carries a board.
std::vector<calib::TargetView> ReadBoardViews(const io::SequenceDataset& d, const vision::CameraModel& camera,
                                              const vision::BoardSpec& board, bool quiet, int& images) {
  CheckMocapCoversImages(d);
  const vision::BoardDetector detector(board, camera);
  const std::vector<Eigen::Vector3d> points = vision::BoardPoints(board);
  std::vector<calib::TargetView> out;
  const auto source = io::OpenSequenceSource(d);
  io::StampedImage frame;
  Progress progress("detecting " + board.text, static_cast<int>(d.frames().size()), quiet);
  images = 0;
  while (source->Next(frame)) {
    ++images;
    CheckFrame(frame, camera);
    const io::MocapSample s = *d.MocapAt(frame.t_ns);  // covered: CheckMocapCoversImages
    const vision::BoardObservation obs = detector.Detect(frame.gray);
    if (obs.found && obs.ids.size() >= 8) {
      calib::TargetView v;
      v.X_WB = s.X_WB;
      v.X_WP = s.X_WP;
      for (std::size_t i = 0; i < obs.ids.size(); ++i) {
        v.points_T.push_back(points.at(static_cast<std::size_t>(obs.ids[i])));
        v.pixels.push_back(obs.pixels[i]);
      }
      MocapVelocities(d, frame.t_ns, v.V_WB, v.V_WP);
      out.push_back(std::move(v));
    }
    progress.Step(images, Fmt("board in %zu", out.size()));
  }
  progress.Done(Fmt("board in %zu of %d images", out.size(), images));
  return out;
}

// X_BC and its covariance from an extrinsics file written by handeye.
std::pair<Pose, calib::Matrix6d> LoadCameraWithCovariance(const std::string& path) {
  const Pose X_BC = io::LoadCameraInBody(path);
  const ConfigNode root = ConfigNode::LoadFile(path);
  const auto cal = root.OptionalChild("calibration");
  if (!cal || !cal->Has("covariance_BC")) {
    throw ConfigError(path + ": no calibration.covariance_BC (write it with fpr-calibrate handeye)");
  }
  const std::vector<double> c = cal->Child("covariance_BC").AsDoubleList(Range::Any(), 36);
  calib::Matrix6d cov;
  for (int i = 0; i < 36; ++i) cov(i / 6, i % 6) = c[static_cast<std::size_t>(i)];
  return {X_BC, cov};
}

// The target's pose in P under its own name: the marker's X_PM, or a board's
// X_PT (which a flight cannot use: it needs the marker's).
const Pose& TargetPose(const calib::HandEyeSolution& s) { return s.X_PM; }
const Pose& TargetPose(const calib::TargetHandEyeSolution& s) { return s.X_PT; }
const calib::Matrix6d& TargetCovariance(const calib::HandEyeSolution& s) { return s.covariance_PM; }
const calib::Matrix6d& TargetCovariance(const calib::TargetHandEyeSolution& s) { return s.covariance_PT; }
constexpr const char* TargetName(const calib::HandEyeResult&) { return "PM"; }
constexpr const char* TargetName(const calib::TargetHandEyeResult&) { return "PT"; }

template <class Result>
std::string CalibrationYaml(const Result& r, const HandEyeArgs& a, int images) {
  const std::string t = TargetName(r);
  std::string s;
  s += "  method: shah-closed-form+ceres-joint-reprojection\n";
  s += Fmt("  images: %d\n  views: %d\n", images, r.views);
  s += "  reprojection_rms_px: " + io::CsvWriter::Num(r.refined.reprojection_rms_px) + "\n";
  s += "  closed_form_reprojection_rms_px: " + io::CsvWriter::Num(r.closed_form.reprojection_rms_px) + "\n";
  s += "  assumed: {corner_sigma_px: " + io::CsvWriter::Num(a.corner_sigma_px) +
       ", mocap_position_sigma_m: " + io::CsvWriter::Num(a.mocap_mm * 1e-3) +
       ", mocap_rotation_sigma_deg: " + io::CsvWriter::Num(a.mocap_deg) + "}\n";
  s += "  rotation_spread_deg: " + YamlList(r.motions.spread_deg.data(), 3) + "\n";
  if (a.time_offset) {
    s += "  time_offset_s: " + io::CsvWriter::Num(r.time_offset_s) + "\n";
    s += "  time_offset_sd_s: " + io::CsvWriter::Num(r.time_offset_sd_s) + "\n";
  }
  if (!a.board.empty()) s += "  target: " + YamlQuoted("board " + a.board + " (X_PT is the board's frame in P)") + "\n";
  if (!a.hold_bc.empty()) s += "  X_BC_from: " + YamlQuoted(a.hold_bc) + "\n";
  s += "  # 6x6 covariances of [dp (m), dtheta (rad)], row-major; R = exp([dtheta]x) R_hat (left, in B / in P)\n";
  s += "  covariance_BC: " + YamlList(r.refined.covariance_BC.data(), 36) + "\n";
  s += "  covariance_" + t + ": " + YamlList(TargetCovariance(r.refined).data(), 36) + "\n";
  s += "  closed_form: {X_BC: " + io::PoseToYaml(r.closed_form.X_BC) + ", X_" + t + ": " +
       io::PoseToYaml(TargetPose(r.closed_form)) + "}\n";
  if (!r.motions.warnings.empty()) {
    s += "  warnings:\n";
    for (const std::string& w : r.motions.warnings) s += "    - " + YamlQuoted(w) + "\n";
  }
  return s;
}

calib::HandEyeOptions HandEyeOptionsOf(const HandEyeArgs& a, const io::SequenceDataset& d) {
  calib::HandEyeOptions o;
  o.corner_sigma_px = a.corner_sigma_px;
  o.mocap_position_sigma_m = a.mocap_mm * 1e-3;
  o.mocap_rotation_sigma_rad = a.mocap_deg * kDeg;
  o.allow_degenerate = a.allow_degenerate;
  o.estimate_time_offset = a.time_offset;
  if (a.time_offset && d.mocap().size() >= 2) {
    // The offset is read from the motion between mocap samples: it needs
    // the motion capture's own rate, not one pose per still view.
    const double period =
        SecondsFromNs(d.mocap().back().t_ns - d.mocap().front().t_ns) / static_cast<double>(d.mocap().size() - 1);
    if (period > 0.05) {
      throw ConfigError(
          Fmt("%s/mocap.csv: --time-offset needs the motion capture at 20 Hz or more, recorded while "
              "moving; this one has a row every %.3f s",
              d.dir().c_str(), period));
    }
  }
  return o;
}

// The views that fit worst, for a user hunting a bad frame.
std::string WorstViews(const vision::CameraModel& camera, double marker_size, const DatasetViews& data,
                       const calib::HandEyeResult& r) {
  std::vector<std::pair<double, std::string>> per_view;
  for (std::size_t i = 0; i < r.used.size(); ++i) {
    const calib::HandEyeView& v = data.views[r.used[i]];
    const vision::MarkerCorners c = calib::ProjectMarkerCorners(camera, marker_size, v, r.refined.X_BC, r.refined.X_PM);
    double sq = 0;
    for (int j = 0; j < 4; ++j) sq += (c[j] - v.corners[j]).squaredNorm();
    per_view.emplace_back(std::sqrt(sq / 4), data.names[r.used[i]]);
  }
  std::sort(per_view.rbegin(), per_view.rend());
  std::string s = "Worst views (corner RMS with the result, before the mocap corrections):";
  for (std::size_t i = 0; i < std::min<std::size_t>(5, per_view.size()); ++i) {
    s += Fmt(" %s %.2f px;", fs::path(per_view[i].second).filename().c_str(), per_view[i].first);
  }
  return s + "\n\n";
}

// The report (Markdown) of a result; `what` names the data, `worst` lists
// the worst views (marker runs only).
template <class Result>
std::string HandEyeReport(const Result& r, const HandEyeArgs& a, const std::string& what, const std::string& worst) {
  const std::string t = std::string("X_") + TargetName(r);
  std::string report = "# Hand-eye calibration\n\n";
  report += Fmt("Dataset `%s`: %s, %d views with a trusted pose.\n\n", a.dataset.c_str(), what.c_str(), r.views);
  if (!a.hold_bc.empty()) report += "X_BC held (under its covariance) from `" + a.hold_bc + "`; X_PM solved.\n\n";
  if (!a.board.empty()) {
    report +=
        "Target: the board on the platform; X_PT below is the board's frame in P. For a flight, solve X_PM "
        "on the marker's dataset with this X_BC held (`handeye --hold-bc " +
        a.out + "`).\n\n";
  }
  if (a.time_offset) {
    report +=
        Fmt("Camera-to-mocap time offset %.2f ms (1-sigma %.2f ms): an image at stamp t shows the poses the "
            "motion capture has at t + offset.\n\n",
            1e3 * r.time_offset_s, 1e3 * r.time_offset_sd_s);
  }
  const auto pose_line = [](const std::string& name, const Pose& X) {
    const PositionQuaternion pq = ToPositionQuaternion(X);
    const Eigen::Vector3d rpy = RollPitchYawFromRotation(X.linear()) / kDeg;
    return Fmt("| %s | %.4f, %.4f, %.4f | %.2f, %.2f, %.2f |\n", name.c_str(), pq.p.x(), pq.p.y(), pq.p.z(), rpy.x(),
               rpy.y(), rpy.z());
  };
  report += "| transform | p (m) | roll, pitch, yaw (deg) |\n|---|---|---|\n";
  report += pose_line("X_BC", r.refined.X_BC) + pose_line(t, TargetPose(r.refined));
  const std::string start = a.hold_bc.empty() ? " (Shah)" : " (start)";
  report += pose_line("X_BC" + start, r.closed_form.X_BC) + pose_line(t + start, TargetPose(r.closed_form));
  report +=
      Fmt("\nReprojection RMS %.3f px refined, %.3f px closed form (assumed corner noise %.2f px, motion capture "
          "%.2f mm / %.3f deg).\n",
          r.refined.reprojection_rms_px, r.closed_form.reprojection_rms_px, a.corner_sigma_px, a.mocap_mm, a.mocap_deg);
  report += Fmt("Rotation diversity of X_BP: %.1f, %.1f, %.1f deg rms about its principal axes.\n\n",
                r.motions.spread_deg(0), r.motions.spread_deg(1), r.motions.spread_deg(2));
  report += worst;
  report += "## Uncertainty\n\n";
  for (const std::string& line : calib::HandEyeAdvice(r)) report += "- " + line + "\n";
  if (!r.motions.warnings.empty()) {
    report += "\n## Warnings\n\n";
    for (const std::string& w : r.motions.warnings) report += "- " + w + "\n";
  }
  if (!r.converged) report += "\nThe refinement stopped before converging: treat the result with care.\n";
  return report;
}

// A result is written only if it can be true: finite, each covariance
// positive-definite (an all-zero one, as from a motion capture noise of
// 1e308, claims a perfect calibration), and residuals that the stated corner
// noise explains (mocap rows that do not match the images leave hundreds of
// pixels). Throws InsufficientData saying which, and what to check.
template <class Result>
void CheckHandEyeResult(const Result& r, const HandEyeArgs& a) {
  const std::string t = std::string("X_") + TargetName(r);
  const auto finite = [](const Pose& X) { return X.matrix().allFinite(); };
  if (!finite(r.refined.X_BC) || !finite(TargetPose(r.refined)) || !r.refined.covariance_BC.allFinite() ||
      !TargetCovariance(r.refined).allFinite() || !std::isfinite(r.refined.reprojection_rms_px)) {
    throw InsufficientData("the solution is not finite (NaN): nothing written; check mocap.csv and the images");
  }
  for (const auto& [name, cov] : {std::pair<std::string, const calib::Matrix6d*>{"X_BC", &r.refined.covariance_BC},
                                  std::pair<std::string, const calib::Matrix6d*>{t, &TargetCovariance(r.refined)}}) {
    const double min_eig = Eigen::SelfAdjointEigenSolver<calib::Matrix6d>(*cov).eigenvalues().minCoeff();
    if (!(min_eig > 0)) {
      throw InsufficientData(
          Fmt("the covariance of %s is not positive-definite (smallest eigenvalue %.3g): the "
              "stated noises (--corner-sigma %.3g px, --mocap-mm %.3g, --mocap-deg %.3g) cannot "
              "support it; nothing written",
              name.c_str(), min_eig, a.corner_sigma_px, a.mocap_mm, a.mocap_deg));
    }
  }
  const double limit = std::max(1.0, 5 * a.corner_sigma_px);
  if (r.refined.reprojection_rms_px > limit) {
    throw InsufficientData(
        Fmt("the reprojection RMS is %.3g px, more than the stated corner noise explains (%.3g px, limit %.3g "
            "px): the mocap rows may not match the images (their stamps or order), or the camera or marker is "
            "not the dataset's; if the corners really are that noisy, say so with --corner-sigma. Nothing written",
            r.refined.reprojection_rms_px, a.corner_sigma_px, limit));
  }
}

void WriteHandEyeReport(const HandEyeArgs& a, const std::string& report) {
  if (!a.report.empty()) WriteText(a.report, report);
  std::printf("%s\nwrote %s\n", report.c_str(), a.out.c_str());
}

int RunHandEye(HandEyeArgs a) {
  const io::SequenceDataset d = io::SequenceDataset::Open(a.dataset);
  vision::CameraModel camera;
  FillMarker(a.marker, d, camera);
  calib::HandEyeOptions o = HandEyeOptionsOf(a, d);
  Progress progress(a.board.empty() ? "refining X_BC and X_PM" : "refining X_BC and X_PT", o.max_iterations, a.quiet);
  o.on_iteration = [&](int it, double cost) { progress.Step(it, Fmt("cost %.4g", cost)); };
  if (!a.board.empty()) {
    // A board on the platform: X_BC, and the board's own pose X_PT.
    const vision::BoardSpec board = vision::ParseBoardSpec(a.board);
    int images = 0;
    const std::vector<calib::TargetView> views = ReadBoardViews(d, camera, board, a.quiet, images);
    const calib::TargetHandEyeResult r = calib::CalibrateHandEyeTarget(camera, views, o);
    progress.Done(r.converged ? "converged" : "stopped before convergence");
    const std::string what = Fmt("board %s in %zu of %d images", board.text.c_str(), views.size(), images);
    const std::string report = HandEyeReport(r, a, what, "");
    CheckHandEyeResult(r, a);
    io::SaveBoardExtrinsics(r.refined.X_BC, r.refined.X_PT, a.out, CalibrationYaml(r, a, images));
    WriteHandEyeReport(a, report);
    return 0;
  }
  const DatasetViews data = ReadHandEyeViews(d, camera, a.marker, a.quiet);
  calib::HandEyeResult r;
  if (!a.hold_bc.empty()) {
    const auto [X_BC, cov] = LoadCameraWithCovariance(a.hold_bc);
    r = calib::CalibrateMarkerWithKnownCamera(camera, a.marker.size, data.views, X_BC, cov, o);
  } else {
    r = calib::CalibrateHandEye(camera, a.marker.size, data.views, o);
  }
  progress.Done(r.converged ? "converged" : "stopped before convergence");
  const std::string what = Fmt("marker in %zu of %d images", data.views.size(), data.images);
  const std::string report = HandEyeReport(r, a, what, WorstViews(camera, a.marker.size, data, r));
  CheckHandEyeResult(r, a);
  io::SaveExtrinsics({r.refined.X_BC, r.refined.X_PM}, a.out, CalibrationYaml(r, a, data.images));
  WriteHandEyeReport(a, report);
  return 0;
}

// -------------------------------------------------------------------- check

struct CheckArgs {
  MarkerArgs marker;
  std::string dataset, extrinsics, board, folder;
  double expected_rms_px = 0;  // intrinsics: the calibration's RMS (its report); 0: none given
  bool quiet = false, views = false;
};

// The largest RMS that residuals of the calibration's own noise reach with
// 99.9 % probability over `k` residual coordinates: if the calibration held
// at `stored_rms` px, sum(r^2) / sigma^2 is chi-square with k degrees, so
// RMS / stored_rms stays below sqrt(chi2_0.999(k) / k) (Wilson-Hilferty).
// The stored RMS is floored at kCheckFloorPx: the check locates corners by
// its own per-view pose (PnP), not the calibration's joint adjustment, and on
// the same rendered views the two differ by up to a tenth of a pixel (0.081
// against 0.067 px measured): below a quarter pixel the check cannot tell a
// moved calibration from its own method. (Moving fx or fy by 10 px gives
// 0.5-0.9 px there; 1 cm of X_BC gives 4 px against 1 px.)
constexpr double kCheckFloorPx = 0.25;
double HoldsBound(double stored_rms, double k) {
  const double z = 3.090;  // the normal's 99.9 % quantile
  const double a = 2.0 / (9.0 * k);
  return std::max(stored_rms, kCheckFloorPx) * std::sqrt(std::pow(1.0 - a + z * std::sqrt(a), 3.0));
}

// The verdict first, then by how much; exit 1 when it no longer holds.
int Verdict(const std::string& what, double rms, double stored, double k, const std::string& where) {
  const double bound = HoldsBound(stored, k);
  const bool holds = rms <= bound;
  std::printf(
      "%s %s: reprojection rms %.3f px, %.2f times the %.3f px at calibration (it holds up to %.3f px: the "
      "99.9 %% bound of its own noise over %.0f residuals) [%s]\n",
      what.c_str(), holds ? "holds" : "no longer holds", rms, rms / std::max(stored, 1e-12), stored, bound, k,
      where.c_str());
  if (!holds) {
    std::printf("  recalibrate (fpr-calibrate %s) before flying: a knocked camera or a reprinted marker moves it\n",
                what == "the intrinsics" ? "intrinsics" : "handeye");
  }
  return holds ? kExitOk : kExitPartial;
}

int RunCheck(CheckArgs a) {
  if (!a.board.empty()) {
    // Intrinsics: each view's board pose by PnP with the given camera, then its residuals.
    if (a.folder.empty() || a.marker.camera.empty()) throw ConfigError("check --board needs --folder and --camera");
    if (!(a.expected_rms_px > 0)) {
      throw ConfigError(
          "check --board needs --expected-rms PX: the calibration's reprojection RMS from its report "
          "(a camera file does not store it), against which the views are judged");
    }
    const vision::CameraModel camera = io::LoadCamera(a.marker.camera);
    const vision::BoardSpec board = vision::ParseBoardSpec(a.board);
    const vision::BoardDetector detector(board, camera.width, camera.height);
    const auto source = io::OpenFolderSource(a.folder, 1.0);
    io::StampedImage frame;
    double sq = 0;
    int n = 0, views = 0, images = 0;
    std::string lines;
    while (source->Next(frame)) {
      ++images;
      CheckFrame(frame, camera);
      const vision::BoardObservation obs = detector.Detect(frame.gray);
      if (!obs.found || obs.ids.size() < 6) {
        lines += frame.name + ": board not found\n";
        continue;
      }
      const double rms = calib::BoardViewResidualRms(camera, board, obs);
      lines += Fmt("%s: %zu points, rms %.3f px\n", frame.name.c_str(), obs.ids.size(), rms);
      sq += rms * rms * static_cast<double>(obs.ids.size());
      n += static_cast<int>(obs.ids.size());
      ++views;
    }
    if (views == 0) throw ConfigError(a.folder + ": the board is in none of the " + std::to_string(images) + " images");
    // Each view's PnP takes 6 of its 2 x points coordinates.
    const int code = Verdict("the intrinsics", std::sqrt(sq / n), a.expected_rms_px, 2.0 * n - 6.0 * views,
                             a.marker.camera + ", board in " + std::to_string(views) + " of " + std::to_string(images) +
                                 " images of " + a.folder);
    if (a.views) std::printf("%s", lines.c_str());
    return code;
  }
  if (a.dataset.empty()) throw ConfigError("check needs --dataset (hand-eye) or --board with --folder (intrinsics)");
  const io::SequenceDataset d = io::SequenceDataset::Open(a.dataset);
  vision::CameraModel camera;
  FillMarker(a.marker, d, camera);
  const std::string ext_path = a.extrinsics.empty() ? a.dataset + "/extrinsics.yaml" : a.extrinsics;
  if (!fs::exists(ext_path)) throw ConfigError(ext_path + ": no such file (give --extrinsics)");
  const io::Extrinsics e = io::LoadExtrinsics(ext_path);
  // What the calibration stored: its RMS (fpr-calibrate handeye writes it).
  const ConfigNode root = ConfigNode::LoadFile(ext_path);
  if (!root.Has("calibration") || !root.Child("calibration").Has("reprojection_rms_px")) {
    throw ConfigError(ext_path +
                      ": no calibration.reprojection_rms_px (hand-measured extrinsics?): there is nothing to "
                      "hold them against; calibrate them (fpr-calibrate handeye)");
  }
  const double stored = root.Child("calibration").GetDouble("reprojection_rms_px", Range::NonNegative());
  const DatasetViews data = ReadHandEyeViews(d, camera, a.marker, a.quiet);
  if (data.views.empty()) throw ConfigError(a.dataset + ": the marker is in none of the images");
  double sq = 0, worst = 0;
  std::string lines;
  for (std::size_t k = 0; k < data.views.size(); ++k) {
    const vision::MarkerCorners c = calib::ProjectMarkerCorners(camera, a.marker.size, data.views[k], e.X_BC, e.X_PM);
    double v = 0;
    for (int j = 0; j < 4; ++j) v += (c[j] - data.views[k].corners[j]).squaredNorm();
    sq += v;
    worst = std::max(worst, std::sqrt(v / 4));
    lines += Fmt("%s: rms %.3f px\n", data.names[k].c_str(), std::sqrt(v / 4));
  }
  const double nv = static_cast<double>(data.views.size());
  const int code = Verdict("the extrinsics", std::sqrt(sq / (4.0 * nv)), stored, 8.0 * nv,
                           ext_path + " on " + Fmt("%zu", data.views.size()) + " views of " + a.dataset +
                               Fmt(", worst view %.3f px", worst));
  if (a.views) std::printf("%s", lines.c_str());
  return code;
}

// -------------------------------------------------------------------- synth

struct SynthArgs {
  std::string out, board, camera = "rpi-v2-640x480", robot = "ls2n-fpr", family = "aruco:ARUCO_MIP_36h12";
  int views = 0, leg = 0;
  std::uint64_t seed = 1;
  double noise = 2.0, size = 0.109, turn_deg = 35, mocap_mm = 0.5, mocap_deg = 0.05;
};

int RunSynthIntrinsics(const SynthArgs& a, const char* argv0) {
  const vision::CameraModel camera = io::LoadCamera(apps::ResolveData(a.camera, "cameras", "camera", argv0));
  const vision::BoardSpec board = vision::ParseBoardSpec(a.board);
  synth::BoardViewsOptions o;
  o.views = a.views > 0 ? a.views : 20;
  o.seed = a.seed;
  o.render.noise_sigma = a.noise;
  if (fs::exists(a.out + "/images")) throw ConfigError(a.out + "/images: exists (nothing is overwritten)");
  fs::create_directories(a.out + "/images");
  fs::create_directories(a.out + "/truth");
  const std::vector<synth::BoardView> views = synth::MakeBoardViews(camera, board, o);
  io::CsvWriter poses(a.out + "/truth/poses.csv", {"file", "px", "py", "pz", "qw", "qx", "qy", "qz"});
  for (std::size_t k = 0; k < views.size(); ++k) {
    const std::string name = Fmt("view_%03zu.png", k);
    errno = 0;
    if (!cv::imwrite(a.out + "/images/" + name, views[k].image)) {
      // libpng says only "write error"; the disk's state says why.
      const std::string path = a.out + "/images/" + name;
      throw ConfigError(path + ": cannot write (" + WriteFailureReason(path) + ")");
    }
    const PositionQuaternion pq = ToPositionQuaternion(views[k].X_CG);
    poses.Row({name, io::CsvWriter::Num(pq.p.x()), io::CsvWriter::Num(pq.p.y()), io::CsvWriter::Num(pq.p.z()),
               io::CsvWriter::Num(pq.q.w()), io::CsvWriter::Num(pq.q.x()), io::CsvWriter::Num(pq.q.y()),
               io::CsvWriter::Num(pq.q.z())});
  }
  poses.Close();
  io::SaveCameraInfoYaml(camera, a.out + "/truth/camera.yaml");
  WriteText(a.out + "/truth/board.txt", board.text + "\n");
  std::printf("wrote %zu views of %s to %s/images (truth: %s/truth/camera.yaml, poses.csv = X_CG)\n", views.size(),
              board.text.c_str(), a.out.c_str(), a.out.c_str());
  return 0;
}

int RunSynthHandEye(const SynthArgs& a, const char* argv0) {
  const vision::CameraModel camera = io::LoadCamera(apps::ResolveData(a.camera, "cameras", "camera", argv0));
  const std::string robot_file = apps::ResolveData(a.robot, "robots", "robot", argv0);
  const model::RobotDescription robot = model::LoadRobotDescription(robot_file);
  synth::HandEyeSynthOptions o;
  o.marker.family = a.family;
  o.marker.size = a.size;
  o.leg = a.leg;
  o.views = a.views > 0 ? a.views : 100;
  o.seed = a.seed;
  o.turn_deg = a.turn_deg;
  o.mocap_position_sigma_m = a.mocap_mm * 1e-3;
  o.mocap_rotation_sigma_deg = a.mocap_deg;
  o.render.noise_sigma = a.noise;
  o.board = a.board;
  const synth::HandEyeSynthData d = synth::WriteHandEyeDataset(a.out, robot, camera, o, robot_file);
  std::printf("wrote a hand-eye dataset of %zu views to %s (truth: %s/truth/extrinsics.yaml)\n", d.views.size(),
              a.out.c_str(), a.out.c_str());
  return 0;
}

void AddMarkerOptions(CLI::App* app, MarkerArgs& m) {
  app->add_option("--camera", m.camera, "camera intrinsics, camera_info .yaml or ViSP .xml (default: the dataset's)");
  app->add_option("--marker", m.family, "marker family as in fpr-detect (default: the dataset's meta.yaml)");
  app->add_option("--size", m.size, "side of the marker's black square, m (default: meta.yaml)")
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  app->add_option("--id", m.id, "marker id (default: meta.yaml)")->check(fpr::apps::Number(fpr::Range::NonNegative()));
  app->add_option("--dictionary", m.dictionary, "ArUco dictionary file (OpenCV readDictionary YAML)");
}

}  // namespace

int main(int argc, char** argv) {
  // Ceres reports through glog; its warnings (a rank-deficient Jacobian)
  // reach the user as our own errors, named, not as glog lines.
  google::InitGoogleLogging(argv[0]);
  FLAGS_minloglevel = google::GLOG_ERROR;
  CLI::App app{
      "The calibration wizard: camera intrinsics, and the camera-in-body X_BC and marker-in-platform X_PM "
      "transforms of each quadrotor (hand-eye).",
      "fpr-calibrate"};
  app.require_subcommand(1);
  const std::string board_help =
      "calibration target: chessboard:COLSxROWS:SQUARE (inner corners), charuco:COLSxROWS:SQUARE:MARKER[:DICT], "
      "aprilgrid:COLSxROWS:TAG[:SPACING[:FAMILY]] (Kalibr's layout), circles:COLSxROWS:SPACING; sizes in metres";

  IntrinsicsArgs ia;
  CLI::App* intr = app.add_subcommand("intrinsics", "camera intrinsics (pinhole + plumb_bob) from views of a board");
  intr->add_option("--board", ia.board, board_help)->required();
  auto* f1 = intr->add_option("--folder", ia.folder, "every image of a folder, in name order");
  auto* f2 = intr->add_option("--video", ia.video, "a video file");
  auto* f3 = intr->add_option("--device", ia.device, "a V4L2 camera, e.g. /dev/video0");
  auto* f4 = intr->add_option("images", ia.images, "image files");
  for (auto* x : {f1, f2, f3, f4}) {
    for (auto* y : {f1, f2, f3, f4}) {
      if (x != y) x->excludes(y);
    }
  }
  intr->add_option("--every", ia.every, "take one frame in this many (videos)")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  intr->add_option("--max-views", ia.max_views, "stop after this many views with the board")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  intr->add_option("--frames", ia.device_frames, "frames to read from --device")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  intr->add_option("--out", ia.out, "camera_info YAML to write")->required();
  intr->add_option("--visp-xml", ia.visp_xml, "also write ViSP camera XML");
  intr->add_option("--report", ia.report, "also write the report (Markdown) to this file");
  intr->add_option("--name", ia.name, "camera_name in the output");
  intr->add_flag("--fit-k3", ia.fit_k3, "estimate k3 too (wide lenses; it over-fits narrow ones)");
  intr->add_flag("--quiet", ia.quiet, "no progress on stderr");
  intr->add_flag("--live", ia.live,
                 "show each frame in a window (X11): c or space takes the view, u undoes, q or Enter calibrates");
  intr->add_option("--keys", ia.keys, "with --live: keys to apply, one per frame ('.' for none), for scripted runs");
  intr->add_option("--screenshot", ia.screenshot, "with --live: save the window as a PNG when done");

  HandEyeArgs ha;
  CLI::App* he = app.add_subcommand("handeye", "X_BC and X_PM from a hand-eye dataset (images + mocap.csv)");
  he->add_option("--dataset", ha.dataset, "hand-eye dataset folder (docs/formats.md)")->required();
  AddMarkerOptions(he, ha.marker);
  he->add_option("--out", ha.out, "extrinsics YAML to write")->required();
  he->add_option("--report", ha.report, "also write the report (Markdown) to this file");
  // Noises a calibration can mean: beyond these the data say nothing.
  he->add_option("--corner-sigma", ha.corner_sigma_px, "the corners' noise, px")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range{0, 100, true, false}));
  he->add_option("--mocap-mm", ha.mocap_mm, "motion-capture position noise per pose, mm")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range{0, 1000, true, false}));
  he->add_option("--mocap-deg", ha.mocap_deg, "motion-capture rotation noise per pose, deg")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range{0, 90, true, false}));
  he->add_flag("--allow-degenerate", ha.allow_degenerate, "solve even when the motions are degenerate");
  he->add_flag("--time-offset", ha.time_offset,
               "also estimate the camera-to-mocap time offset (needs motion during the recording)");
  auto* board_opt = he->add_option(
      "--board", ha.board,
      "the platform carries this calibration board in place of the marker: solve X_BC (and the board in P)");
  he->add_option("--hold-bc", ha.hold_bc,
                 "extrinsics file (from --board) whose X_BC and covariance_BC are held: solve X_PM alone")
      ->excludes(board_opt);
  he->add_flag("--quiet", ha.quiet, "no progress on stderr");

  CheckArgs ca;
  CLI::App* check = app.add_subcommand(
      "check",
      "the pre-flight gate: whether a calibration still holds on a dataset (its reprojection residuals against the RMS "
      "it stored, within the 99.9 % bound of its own noise); exit 1 when it no longer holds");
  check->add_option("--dataset", ca.dataset, "hand-eye dataset: checks --extrinsics (default DATASET/extrinsics.yaml)");
  check->add_option("--extrinsics", ca.extrinsics, "extrinsics YAML to check");
  check->add_option("--board", ca.board, "with --folder and --camera: checks the intrinsics on board views");
  check->add_option("--folder", ca.folder, "board images");
  AddMarkerOptions(check, ca.marker);
  check
      ->add_option("--expected-rms", ca.expected_rms_px,
                   "with --board: the intrinsics calibration's reprojection RMS (its report), px")
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  check->add_flag("--views", ca.views, "also each view's residual");
  check->add_flag("--quiet", ca.quiet, "no progress on stderr");

  SynthArgs sa;
  CLI::App* synth = app.add_subcommand("synth", "synthetic calibration data with a known truth");
  synth->require_subcommand(1);
  CLI::App* s_intr = synth->add_subcommand("intrinsics", "board views: OUT/images/*.png, OUT/truth/camera.yaml");
  s_intr->add_option("--board", sa.board, board_help)->required();
  CLI::App* s_he = synth->add_subcommand("handeye", "a hand-eye dataset; truth in OUT/truth/extrinsics.yaml");
  s_he->add_option("--robot", sa.robot, "robot description (name in data/robots or a file)")->capture_default_str();
  s_he->add_option("--leg", sa.leg, "which quadrotor")->check(fpr::apps::Number(fpr::Range::NonNegative()));
  s_he->add_option("--marker", sa.family, "marker family")->capture_default_str();
  s_he->add_option("--size", sa.size, "marker size, m")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  s_he->add_option("--turn-deg", sa.turn_deg, "the drone turned about B by up to this, per axis")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  s_he->add_option("--board", sa.board,
                   "a calibration board on the platform in the marker's place (same seed: same X_BC and poses)");
  s_he->add_option("--mocap-mm", sa.mocap_mm, "motion-capture position noise, mm")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::NonNegative()));
  s_he->add_option("--mocap-deg", sa.mocap_deg, "motion-capture rotation noise, deg")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::NonNegative()));
  for (CLI::App* s : {s_intr, s_he}) {
    s->add_option("--out", sa.out, "folder to create")->required();
    s->add_option("--camera", sa.camera, "camera (name in data/cameras or a file)")->capture_default_str();
    s->add_option("--views", sa.views, "views (default 20 boards, 100 hand-eye)")
        ->check(fpr::apps::Number(fpr::Range::Positive()));
    s->add_option("--seed", sa.seed, "random seed")->capture_default_str();
    s->add_option("--noise", sa.noise, "sensor noise, grey levels")
        ->capture_default_str()
        ->check(fpr::apps::Number(fpr::Range::NonNegative()));
  }

  FPR_PARSE(app, argc, argv);
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  try {
    if (intr->parsed()) return RunIntrinsics(ia);
    if (he->parsed()) return RunHandEye(ha);
    if (check->parsed()) return RunCheck(ca);
    if (s_intr->parsed()) return RunSynthIntrinsics(sa, argv[0]);
    if (s_he->parsed()) return RunSynthHandEye(sa, argv[0]);
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-calibrate", e);
  }
  return fpr::kExitBadInput;  // CLI11 requires a subcommand: not reached
}
