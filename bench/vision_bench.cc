// Marker detection + pose on a rendered 640x480 sequence like the prototype's
// (the shipped camera, f about 500 px; the 0.109 m marker at 0.8-1.2 m, tilt
// up to 50 degrees, noise sigma 4, the motion blur of an 8 ms exposure: the
// defaults of synth::MarkerSequenceOptions), with the baselines in the same run
// and on the same frames:
//   - this pipeline, full frame and tracking (search around the previous
//     frame's detection first), for the paper's ARUCO_MIP_36h12 and tag36h11;
//   - raw OpenCV detectMarkers with the matching dictionary (its defaults);
//   - raw libapriltag with its default parameters (quad_decimate 2, 1 thread);
//   - ViSP's vpDetectorAprilTag with its defaults.
// Before timing, every method runs once over all frames for its accuracy:
// detection rate and the error of the pose from its corners (our pose
// estimator for all, with the previous pose as prior), printed as a table.
// Baselines are timed for detection only; ours for detection + pose.
//
// Run: build/release/bin/fpr-bench-vision [--frames=N] --benchmark_repetitions=5
//        --benchmark_report_aggregates_only=true
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <numbers>
#include <opencv2/aruco.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fpr/io/camera_io.h"
#include "fpr/synth/marker_sequence.h"
#include "fpr/vision/marker_detector.h"
#include "fpr/vision/marker_pose.h"
#include "visp_baseline.h"

namespace {

using fpr::Pose;
using namespace fpr::vision;

constexpr const char* kMip = "aruco:ARUCO_MIP_36h12";
constexpr const char* kTag = "tag36h11";
int g_frames = 200;

struct Frames {
  CameraModel camera;
  std::vector<cv::Mat> images;
  std::vector<Pose> X_CM;
};

const Frames& Load(const std::string& family) {
  static std::map<std::string, Frames> cache;
  if (auto it = cache.find(family); it != cache.end()) return it->second;
  Frames f;
  f.camera = fpr::io::LoadCameraInfoYaml(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
  fpr::synth::MarkerSequenceOptions o;
  o.marker = {family, 0, 0.109, ""};
  o.frames = g_frames;
  const fpr::synth::MarkerSequence seq(f.camera, o);
  for (int i = 0; i < seq.size(); ++i) {
    fpr::synth::MarkerFrame m = seq.Frame(i);
    f.images.push_back(std::move(m.image));
    f.X_CM.push_back(m.X_CM);
  }
  return cache.emplace(family, std::move(f)).first->second;
}

// A method: corners of marker 0 in a frame (nullopt when not found), in our
// convention (M's corner order, pixel centres at integers). `previous` is the
// method's own result on the previous frame.
using Method =
    std::function<std::optional<MarkerCorners>(const cv::Mat&, const std::optional<MarkerCorners>& previous)>;

Method Ours(const std::string& family, bool tracking) {
  const Frames& f = Load(family);
  std::shared_ptr<MarkerDetector> detector = MarkerDetector::Create(family, f.camera);
  return [detector, tracking](const cv::Mat& img, const std::optional<MarkerCorners>& previous) {
    const auto found = tracking && previous ? detector->Track(img, *previous, 0) : detector->Detect(img);
    std::optional<MarkerCorners> out;
    for (const auto& d : found) {
      if (d.id == 0) out = d.corners;
    }
    return out;
  };
}

Method OpenCvDetectMarkers() {
  auto dict = cv::makePtr<cv::aruco::Dictionary>();
  cv::FileStorage fs(std::string(FPR_ARUCO_MIP_36H12_YAML), cv::FileStorage::READ);
  dict->readDictionary(fs.root());
  const auto params = cv::aruco::DetectorParameters::create();
  return [dict, params](const cv::Mat& img, const std::optional<MarkerCorners>&) {
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(img, dict, corners, ids, params);
    std::optional<MarkerCorners> out;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      if (ids[k] != 0) continue;
      MarkerCorners c;
      for (int j = 0; j < 4; ++j) c[j] = {corners[k][j].x, corners[k][j].y};
      out = c;
    }
    return out;
  };
}

// libapriltag and ViSP (which passes libapriltag's corners through) list the
// corners bottom-left, bottom-right, top-right, top-left as printed, with pixel
// centres at +0.5: converted here as in vision/src/marker_detector.cc.
MarkerCorners FromAprilTag(const double u[4], const double v[4]) {
  constexpr int kFrom[4] = {3, 2, 1, 0};
  MarkerCorners c;
  for (int j = 0; j < 4; ++j) c[j] = {u[kFrom[j]] - 0.5, v[kFrom[j]] - 0.5};
  return c;
}

struct LibApriltag {
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();  // defaults: quad_decimate 2, 1 thread
  LibApriltag() { apriltag_detector_add_family(detector, family); }
  ~LibApriltag() {
    apriltag_detector_destroy(detector);
    tag36h11_destroy(family);
  }
};

Method LibApriltagDefaults() {
  auto lib = std::make_shared<LibApriltag>();
  return [lib](const cv::Mat& img, const std::optional<MarkerCorners>&) {
    image_u8_t im{img.cols, img.rows, static_cast<int32_t>(img.step[0]), img.data};
    zarray_t* dets = apriltag_detector_detect(lib->detector, &im);
    std::optional<MarkerCorners> out;
    for (int k = 0; k < zarray_size(dets); ++k) {
      apriltag_detection_t* d = nullptr;
      zarray_get(dets, k, &d);
      if (d->id != 0) continue;
      const double u[4] = {d->p[0][0], d->p[1][0], d->p[2][0], d->p[3][0]};
      const double v[4] = {d->p[0][1], d->p[1][1], d->p[2][1], d->p[3][1]};
      out = FromAprilTag(u, v);
    }
    apriltag_detections_destroy(dets);
    return out;
  };
}

Method VispDefaults() {
  auto visp = std::make_shared<fpr::bench::VispBaseline>();
  return [visp](const cv::Mat& img, const std::optional<MarkerCorners>&) {
    double u[4], v[4];
    std::optional<MarkerCorners> out;
    if (visp->DetectId0(img.data, img.cols, img.rows, static_cast<int>(img.step[0]), u, v)) out = FromAprilTag(u, v);
    return out;
  };
}

struct Accuracy {
  double detection_rate = 0, median_position_mm = 0, median_rotation_deg = 0, max_rotation_deg = 0;
};

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

Accuracy Measure(const std::string& family, const Method& method) {
  const Frames& f = Load(family);
  std::vector<double> dp, dr;
  std::optional<MarkerCorners> previous;
  std::optional<Pose> prior;
  int found = 0;
  for (std::size_t i = 0; i < f.images.size(); ++i) {
    previous = method(f.images[i], previous);
    if (!previous) {
      prior.reset();
      continue;
    }
    ++found;
    const MarkerPoseResult pose = EstimateMarkerPose(f.camera, *previous, 0.109, {}, prior);
    if (!pose.ok) continue;
    prior = pose.X_CM;
    dp.push_back(1e3 * (pose.X_CM.translation() - f.X_CM[i].translation()).norm());
    dr.push_back(
        fpr::RotationAngleBetween(Eigen::Quaterniond(pose.X_CM.linear()), Eigen::Quaterniond(f.X_CM[i].linear())) *
        180 / std::numbers::pi);
  }
  Accuracy a;
  a.detection_rate = static_cast<double>(found) / static_cast<double>(f.images.size());
  a.median_position_mm = Median(dp);
  a.median_rotation_deg = Median(dr);
  a.max_rotation_deg = dr.empty() ? std::nan("") : *std::max_element(dr.begin(), dr.end());
  return a;
}

void Run(benchmark::State& st, const std::string& family, const Method& method, bool with_pose) {
  const Frames& f = Load(family);
  std::size_t k = 0;
  std::optional<MarkerCorners> previous;
  std::optional<Pose> prior;
  for (auto _ : st) {
    const std::size_t i = k++ % f.images.size();
    if (i == 0) previous.reset();
    previous = method(f.images[i], previous);
    if (with_pose && previous) {
      const MarkerPoseResult pose = EstimateMarkerPose(f.camera, *previous, 0.109, {}, prior);
      prior = pose.X_CM;
      benchmark::DoNotOptimize(pose);
    }
  }
  const Accuracy a = Measure(family, method);
  st.counters["detection_rate"] = a.detection_rate;
  st.counters["median_mm"] = a.median_position_mm;
  st.counters["median_deg"] = a.median_rotation_deg;
  st.counters["max_deg"] = a.max_rotation_deg;
}

void BM_OursFullFrameMip(benchmark::State& st) { Run(st, kMip, Ours(kMip, false), true); }
void BM_OursTrackingMip(benchmark::State& st) { Run(st, kMip, Ours(kMip, true), true); }
void BM_OursFullFrameTag36h11(benchmark::State& st) { Run(st, kTag, Ours(kTag, false), true); }
void BM_OursTrackingTag36h11(benchmark::State& st) { Run(st, kTag, Ours(kTag, true), true); }
void BM_BaselineOpenCvDetectMarkersMip(benchmark::State& st) { Run(st, kMip, OpenCvDetectMarkers(), false); }
void BM_BaselineLibApriltagDefaults(benchmark::State& st) { Run(st, kTag, LibApriltagDefaults(), false); }
void BM_BaselineVispDefaults(benchmark::State& st) { Run(st, kTag, VispDefaults(), false); }

BENCHMARK(BM_OursFullFrameMip)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OursTrackingMip)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OursFullFrameTag36h11)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OursTrackingTag36h11)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineOpenCvDetectMarkersMip)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineLibApriltagDefaults)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineVispDefaults)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // Our one flag, --frames=N (sequence length, default 200), before Google
  // Benchmark's own.
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--frames=", 9) == 0) {
      g_frames = std::max(2, std::atoi(argv[i] + 9));
    } else {
      rest.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 1;
  std::printf("frames: %d of the prototype-like sequence (seed 1) per family\n", g_frames);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
