#include "fpr/calib/intrinsics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "fpr/common/error.h"
#include "fpr/vision/opencv_convert.h"

namespace fpr::calib {

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::string Fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

// The regions of a 3 x 3 split of the image without a used point, by name.
std::vector<std::string> EmptyRegions(const std::vector<Eigen::Vector2d>& points, int width, int height) {
  static const char* kNames[3][3] = {{"top-left corner", "top edge", "top-right corner"},
                                     {"left edge", "centre", "right edge"},
                                     {"bottom-left corner", "bottom edge", "bottom-right corner"}};
  bool hit[3][3] = {};
  for (const Eigen::Vector2d& p : points) {
    const int c = std::clamp(static_cast<int>(3 * (p.x() + 0.5) / width), 0, 2);
    const int r = std::clamp(static_cast<int>(3 * (p.y() + 0.5) / height), 0, 2);
    hit[r][c] = true;
  }
  std::vector<std::string> out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      if (!hit[r][c]) out.emplace_back(kNames[r][c]);
    }
  }
  return out;
}

}  // namespace

namespace {

// Each view kept or left out with its reason: not found, too few points,
// blurred against the others.
void SelectViews(std::span<const BoardObservation> views, std::span<const std::string> names,
                 const IntrinsicsOptions& options, IntrinsicsResult& result) {
  result.views.resize(views.size());
  std::vector<double> sharpness;
  for (std::size_t k = 0; k < views.size(); ++k) {
    ViewReport& r = result.views[k];
    r.name = k < names.size() ? names[k] : "view " + std::to_string(k);
    r.points = static_cast<int>(views[k].pixels.size());
    r.sharpness = views[k].sharpness;
    if (!views[k].found) {
      r.reason = views[k].reason.empty() ? "board not found" : views[k].reason;
    } else if (r.points < options.min_points) {
      r.reason = "too few points (" + std::to_string(r.points) + " < " + std::to_string(options.min_points) + ")";
    } else {
      r.used = true;
      sharpness.push_back(r.sharpness);
    }
  }
  const double median_sharpness = Median(sharpness);
  for (ViewReport& r : result.views) {
    if (r.used && r.sharpness < options.blur_ratio * median_sharpness) {
      r.used = false;
      r.reason = Fmt("blurred (sharpness %.0f, %.0f %% of the views' median)", r.sharpness,
                     100 * r.sharpness / median_sharpness);
    }
  }
}

// OpenCV's solve on the kept views.
struct CvSolution {
  cv::Mat K, dist, std_intr, std_extr, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<std::size_t> used;  // the views solved on, in the order of rvecs / per_view
};

// Solves, drops the worst view while its residuals are outliers against the
// median, and solves again. Throws InsufficientData below min_views.
CvSolution SolveRejectingOutliers(const BoardSpec& board, int width, int height,
                                  std::span<const BoardObservation> views, const IntrinsicsOptions& options,
                                  IntrinsicsResult& result) {
  const std::vector<Eigen::Vector3d> object = BoardPoints(board);
  CvSolution s;
  int flags = 0;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (options.fix_k2) flags |= cv::CALIB_FIX_K2;
  if (options.fix_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  for (;;) {
    s.used.clear();
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    for (std::size_t k = 0; k < views.size(); ++k) {
      if (!result.views[k].used) continue;
      s.used.push_back(k);
      obj.emplace_back();
      img.emplace_back();
      for (std::size_t i = 0; i < views[k].ids.size(); ++i) {
        const Eigen::Vector3d& P = object.at(static_cast<std::size_t>(views[k].ids[i]));
        obj.back().emplace_back(static_cast<float>(P.x()), static_cast<float>(P.y()), static_cast<float>(P.z()));
        img.back().emplace_back(static_cast<float>(views[k].pixels[i].x()), static_cast<float>(views[k].pixels[i].y()));
      }
    }
    if (static_cast<int>(s.used.size()) < options.min_views) {
      std::string why = "intrinsics need at least " + std::to_string(options.min_views) + " usable views, got " +
                        std::to_string(s.used.size()) + " of " + std::to_string(views.size());
      int listed = 0;
      for (const ViewReport& r : result.views) {
        if (!r.used && listed++ < 5) why += "; " + r.name + ": " + r.reason;
      }
      throw InsufficientData(why);
    }
    result.rms_px = cv::calibrateCamera(obj, img, cv::Size(width, height), s.K, s.dist, s.rvecs, s.tvecs, s.std_intr,
                                        s.std_extr, s.per_view, flags,
                                        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
    std::vector<double> rms;
    for (std::size_t i = 0; i < s.used.size(); ++i) rms.push_back(s.per_view.at<double>(static_cast<int>(i)));
    const double median = Median(rms);
    const auto worst = std::max_element(rms.begin(), rms.end());
    const double limit = std::max(options.outlier_factor * median, options.outlier_min_px);
    if (*worst <= limit || static_cast<int>(s.used.size()) <= options.min_views) return s;
    ViewReport& r = result.views[s.used[static_cast<std::size_t>(worst - rms.begin())]];
    r.used = false;
    r.rms_px = *worst;
    r.reason = Fmt("outlier residuals (rms %.2f px against a median of %.2f)", *worst, median);
  }
}

// Each used view's residual, board pose and tilt, and the points' coverage
// of the image; returns the points.
std::vector<Eigen::Vector2d> ViewGeometry(int width, int height, std::span<const BoardObservation> views,
                                          const CvSolution& s, const IntrinsicsOptions& options,
                                          IntrinsicsResult& result) {
  result.coverage_map = cv::Mat::zeros(options.coverage_rows, options.coverage_cols, CV_32S);
  std::vector<Eigen::Vector2d> all_points;
  for (std::size_t i = 0; i < s.used.size(); ++i) {
    ViewReport& r = result.views[s.used[i]];
    r.rms_px = s.per_view.at<double>(static_cast<int>(i));
    r.X_CG = vision::PoseFromCv(s.rvecs[i], s.tvecs[i]);
    Eigen::Vector3d n = r.X_CG.linear().col(2);
    if (n.z() < 0) n = -n;
    r.tilt_deg = Eigen::Vector2d(std::atan2(n.y(), n.z()), std::atan2(n.x(), n.z())) / kDeg;
    result.max_tilt_deg = result.max_tilt_deg.cwiseMax(r.tilt_deg.cwiseAbs());
    for (const Eigen::Vector2d& p : views[s.used[i]].pixels) {
      all_points.push_back(p);
      const int c =
          std::clamp(static_cast<int>(options.coverage_cols * (p.x() + 0.5) / width), 0, options.coverage_cols - 1);
      const int rr =
          std::clamp(static_cast<int>(options.coverage_rows * (p.y() + 0.5) / height), 0, options.coverage_rows - 1);
      ++result.coverage_map.at<int>(rr, c);
    }
  }
  result.coverage =
      static_cast<double>(cv::countNonZero(result.coverage_map)) / static_cast<double>(result.coverage_map.total());
  return all_points;
}

// What the data lacks, with the views that would supply it: coverage, the
// parameters' own uncertainty, tilt about each image axis.
void AddWarnings(const std::vector<Eigen::Vector2d>& points, int width, int height, const IntrinsicsOptions& options,
                 IntrinsicsResult& result) {
  if (result.coverage < options.min_coverage) {
    std::string w =
        Fmt("the points cover %.0f %% of the image (%.0f %% wanted): the distortion is extrapolated "
            "where there are none",
            100 * result.coverage, 100 * options.min_coverage);
    const std::vector<std::string> empty = EmptyRegions(points, width, height);
    if (!empty.empty()) {
      w += "; add views with the board in the image's";
      for (std::size_t i = 0; i < empty.size(); ++i) w += (i ? ", " : " ") + empty[i];
    }
    result.warnings.push_back(w);
  }
  // The parameters' own uncertainty, against the targets a flight needs
  // (focal length to 0.1 %, principal point to 0.5 px).
  const vision::CameraModel& cam = result.camera;
  const double sd_pp = std::max(result.std_dev[2], result.std_dev[3]);
  const double sd_f = std::max(result.std_dev[0] / cam.fx, result.std_dev[1] / cam.fy);
  if (sd_pp > 0.5 || sd_f > 0.001) {
    result.warnings.push_back(
        Fmt("the principal point is known to +-%.2f px and the focal length to +-%.3f %% (1 "
            "sigma; 0.5 px and 0.1 %% wanted): add views that fill the image, tilted 30-45 "
            "degrees",
            sd_pp, 100 * sd_f));
  }
  if (result.max_tilt_deg.x() < options.min_tilt_deg) {
    result.warnings.push_back(
        Fmt("the board is tilted at most %.0f degrees about the image's horizontal axis "
            "(%.0f wanted): add views with it tilted 30-45 degrees top towards and away "
            "from the camera, to separate the focal length from the distance",
            result.max_tilt_deg.x(), options.min_tilt_deg));
  }
  if (result.max_tilt_deg.y() < options.min_tilt_deg) {
    result.warnings.push_back(
        Fmt("the board is tilted at most %.0f degrees about the image's vertical axis "
            "(%.0f wanted): add views with it turned 30-45 degrees left and right",
            result.max_tilt_deg.y(), options.min_tilt_deg));
  }
}

}  // namespace

IntrinsicsResult CalibrateIntrinsics(const BoardSpec& board, int width, int height,
                                     std::span<const BoardObservation> views, std::span<const std::string> names,
                                     const IntrinsicsOptions& options) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("image size must be positive");
  IntrinsicsResult result;
  SelectViews(views, names, options, result);
  const CvSolution s = SolveRejectingOutliers(board, width, height, views, options, result);
  vision::CameraModel& cam = result.camera;
  cam.width = width;
  cam.height = height;
  vision::SetIntrinsicsFromCv(s.K, s.dist, cam);
  // OpenCV's order: fx, fy, cx, cy, k1, k2, p1, p2, k3, ...
  for (int i = 0; i < 9; ++i) result.std_dev[static_cast<std::size_t>(i)] = s.std_intr.at<double>(i);
  result.used_views = static_cast<int>(s.used.size());
  const std::vector<Eigen::Vector2d> points = ViewGeometry(width, height, views, s, options, result);
  // Identical views add no information, but OpenCV's covariance counts each
  // as new: 12 copies of one view gave +-0.34 % on fx while fx was 1.5 %
  // off. Views whose board poses agree within 1 degree and 1 % of the
  // distance are one; fewer than 3 distinct poses are refused (Zhang's
  // method needs 3 for the intrinsics), and the standard deviations are
  // those of the distinct views (sqrt(used / distinct) times OpenCV's).
  std::vector<Pose> distinct;
  for (std::size_t i = 0; i < s.used.size(); ++i) {
    const Pose& X = result.views[s.used[i]].X_CG;
    const bool seen = std::any_of(distinct.begin(), distinct.end(), [&](const Pose& Y) {
      const double angle = Eigen::AngleAxisd(Eigen::Matrix3d(X.linear().transpose() * Y.linear())).angle();
      return angle < 1.0 * kDeg && (X.translation() - Y.translation()).norm() < 0.01 * Y.translation().norm();
    });
    if (!seen) distinct.push_back(X);
  }
  result.distinct_views = static_cast<int>(distinct.size());
  if (distinct.size() < 3) {
    throw InsufficientData("the " + std::to_string(s.used.size()) + " views hold only " +
                           std::to_string(distinct.size()) +
                           " distinct board poses (views within 1 degree and 1 % of the distance are one): the "
                           "intrinsics need 3 at least, tilted 30-45 degrees and placed over the image; take new "
                           "views");
  }
  const double inflate = std::sqrt(static_cast<double>(s.used.size()) / static_cast<double>(distinct.size()));
  for (double& sd : result.std_dev) sd *= inflate;
  AddWarnings(points, width, height, options, result);
  return result;
}

double BoardViewResidualRms(const vision::CameraModel& camera, const BoardSpec& board, const BoardObservation& view) {
  if (view.ids.size() < 4) throw std::invalid_argument("a board view needs at least 4 points for its pose");
  const std::vector<Eigen::Vector3d> object = BoardPoints(board);
  std::vector<Eigen::Vector3d> points;
  for (int id : view.ids) points.push_back(object.at(static_cast<std::size_t>(id)));
  const std::optional<vision::TargetPose> pose = vision::SolvePlanarTargetPose(camera, points, view.pixels);
  if (!pose) throw std::invalid_argument("no pose for this board view");
  return pose->rms_px;
}

}  // namespace fpr::calib
