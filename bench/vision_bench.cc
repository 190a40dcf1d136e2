// Per-frame cost of marker detection + pose on a rendered 640x480 sequence like
// the prototype's (f = 530 px, the 0.109 m marker at 0.8-1.2 m, tilt up to 50
// degrees, noise sigma 4), with the baselines in the same run: raw libapriltag
// (its default parameters), raw OpenCV detectMarkers, and ViSP's detector
// without our refinement. Detection rate is reported as a counter.
//
// Run: build/release/bin/fpr-bench-vision --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <benchmark/benchmark.h>

#include <numbers>
#include <opencv2/aruco.hpp>
#include <random>
#include <vector>

#include "fpr/sim/marker_renderer.h"
#include "fpr/vision/camera_io.h"
#include "fpr/vision/marker_detector.h"
#include "fpr/vision/marker_pose.h"

namespace {

using fpr::Pose;
using namespace fpr::vision;

struct Sequence {
  CameraModel camera;
  std::vector<cv::Mat> frames;
  std::vector<MarkerCorners> truth;
};

const Sequence& Frames(const std::string& family) {
  static std::map<std::string, Sequence> cache;
  auto it = cache.find(family);
  if (it != cache.end()) return it->second;
  Sequence s;
  s.camera = LoadCameraInfoYaml(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
  fpr::sim::MarkerRenderer renderer(s.camera, MakeMarkerBitmap({family, 0, 0.109, ""}), 0.109);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  const double pi = std::numbers::pi;
  for (int f = 0; f < 30; ++f) {
    Pose X = Pose::Identity();
    const double axis = 2 * pi * u(rng);
    X.linear() = (Eigen::AngleAxisd(pi, Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(2 * pi * u(rng), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(50 * pi / 180 * u(rng), Eigen::Vector3d(std::cos(axis), std::sin(axis), 0)))
                     .toRotationMatrix();
    X.translation() = Eigen::Vector3d(0.1 * (u(rng) - 0.5), 0.08 * (u(rng) - 0.5), 0.8 + 0.4 * u(rng));
    fpr::sim::RenderOptions o;
    o.noise_sigma = 4;
    o.seed = static_cast<std::uint64_t>(f + 1);
    s.frames.push_back(renderer.Render(X, o));
    s.truth.push_back(*renderer.ProjectCorners(X));
  }
  return cache.emplace(family, std::move(s)).first->second;
}

void Ours(benchmark::State& st, const std::string& family, bool tracking, bool refine) {
  const Sequence& s = Frames(family);
  DetectorOptions options;
  options.refine_corners = refine;
  const auto detector = MarkerDetector::Create(family, s.camera, options);
  std::size_t k = 0;
  long found = 0, frames = 0;
  for (auto _ : st) {
    const std::size_t i = k++ % s.frames.size();
    // Tracking's prediction: the true corners moved by a few pixels, as the
    // previous frame or the filter would give.
    MarkerCorners predicted = s.truth[i];
    for (auto& c : predicted) c += Eigen::Vector2d(3, -2);
    const auto det = tracking ? detector->Track(s.frames[i], predicted, 0) : detector->Detect(s.frames[i]);
    for (const auto& d : det) {
      if (d.id == 0) {
        const auto pose = EstimateMarkerPose(s.camera, d.corners, 0.109);
        benchmark::DoNotOptimize(pose);
        ++found;
      }
    }
    ++frames;
  }
  st.counters["detection_rate"] = static_cast<double>(found) / static_cast<double>(frames);
}

void BM_OursFullFrameAruco(benchmark::State& st) { Ours(st, "aruco:DICT_6X6_250", false, true); }
void BM_OursTrackingAruco(benchmark::State& st) { Ours(st, "aruco:DICT_6X6_250", true, true); }
void BM_OursFullFrameAprilTag(benchmark::State& st) { Ours(st, "tag36h11", false, true); }
void BM_OursTrackingAprilTag(benchmark::State& st) { Ours(st, "tag36h11", true, true); }
void BM_BaselineVispAprilTagNoRefinement(benchmark::State& st) { Ours(st, "tag36h11", false, false); }

void BM_BaselineOpenCvDetectMarkers(benchmark::State& st) {
  const Sequence& s = Frames("aruco:DICT_6X6_250");
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_6X6_250);
  const auto params = cv::aruco::DetectorParameters::create();
  std::size_t k = 0;
  long found = 0, frames = 0;
  for (auto _ : st) {
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(s.frames[k++ % s.frames.size()], dict, corners, ids, params);
    found += static_cast<long>(std::count(ids.begin(), ids.end(), 0));
    ++frames;
  }
  st.counters["detection_rate"] = static_cast<double>(found) / static_cast<double>(frames);
}

void BM_BaselineLibApriltagDefaults(benchmark::State& st) {
  const Sequence& s = Frames("tag36h11");
  apriltag_family_t* tf = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();  // defaults: quad_decimate 2, 1 thread
  apriltag_detector_add_family(td, tf);
  std::size_t k = 0;
  long found = 0, frames = 0;
  for (auto _ : st) {
    const cv::Mat& f = s.frames[k++ % s.frames.size()];
    image_u8_t im{f.cols, f.rows, static_cast<int32_t>(f.step[0]), f.data};
    zarray_t* dets = apriltag_detector_detect(td, &im);
    found += zarray_size(dets);
    apriltag_detections_destroy(dets);
    ++frames;
  }
  st.counters["detection_rate"] = static_cast<double>(found) / static_cast<double>(frames);
  apriltag_detector_destroy(td);
  tag36h11_destroy(tf);
}

BENCHMARK(BM_OursFullFrameAruco)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OursTrackingAruco)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OursFullFrameAprilTag)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OursTrackingAprilTag)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineVispAprilTagNoRefinement)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineOpenCvDetectMarkers)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineLibApriltagDefaults)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
