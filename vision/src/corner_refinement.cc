#include "fpr/vision/corner_refinement.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

namespace fpr::vision {

namespace {

// Bilinear grey level at (u, v), pixel centres at integers; false outside.
bool Sample(const cv::Mat& gray, double u, double v, double& out) {
  if (u < 0.0 || v < 0.0 || u > gray.cols - 1.0 || v > gray.rows - 1.0) return false;
  const int i = std::min(static_cast<int>(u), gray.cols - 2);
  const int j = std::min(static_cast<int>(v), gray.rows - 2);
  const double fx = u - i;
  const double fy = v - j;
  const std::uint8_t* r0 = gray.ptr<std::uint8_t>(j);
  const std::uint8_t* r1 = gray.ptr<std::uint8_t>(j + 1);
  out = (1 - fy) * ((1 - fx) * r0[i] + fx * r0[i + 1]) + fy * ((1 - fx) * r1[i] + fx * r1[i + 1]);
  return true;
}

// A line n . x = c with |n| = 1, fitted by total least squares.
struct Line {
  Eigen::Vector2d n;
  double c = 0.0;
};

bool FitLine(const std::vector<Eigen::Vector2d>& pts, Line& line) {
  if (pts.size() < 3) return false;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) S += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(S);
  line.n = eig.eigenvectors().col(0);  // smallest eigenvalue: the normal
  line.c = line.n.dot(mean);
  return true;
}

bool Intersect(const Line& a, const Line& b, Eigen::Vector2d& x) {
  Eigen::Matrix2d A;
  A << a.n.transpose(), b.n.transpose();
  if (std::abs(A.determinant()) < 1e-12) return false;
  x = A.inverse() * Eigen::Vector2d(a.c, b.c);
  return true;
}

}  // namespace

CornerRefinementResult RefineMarkerCorners(const cv::Mat& gray, const CameraModel& camera, const MarkerCorners& initial,
                                           int modules, const CornerRefinementOptions& o) {
  CornerRefinementResult result;
  result.corners = initial;
  if (gray.empty() || gray.type() != CV_8UC1 || modules <= 0) return result;
  MarkerCorners corners = initial;
  for (int iteration = 0; iteration < std::max(1, o.iterations); ++iteration) {
    // Centre of the quadrilateral: "inside" is towards it.
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const auto& c : corners) centre += 0.25 * c;
    std::array<Line, 4> lines;
    int total_points = 0;
    double sum_sq = 0.0;
    for (int side = 0; side < 4; ++side) {
      const Eigen::Vector2d a = corners[static_cast<std::size_t>(side)];
      const Eigen::Vector2d b = corners[static_cast<std::size_t>((side + 1) % 4)];
      const double length = (b - a).norm();
      if (!(length > 4.0)) return result;
      const Eigen::Vector2d t = (b - a) / length;
      Eigen::Vector2d n(-t.y(), t.x());
      if (n.dot(centre - a) > 0) n = -n;  // n points outward
      const double search = std::min(o.max_search_px, o.search_fraction * length / modules);
      const double step = 0.05;  // px along the profile
      std::vector<Eigen::Vector2d> edge_pixels;
      for (int k = 0; k < o.stations_per_side; ++k) {
        // Stations between 15 % and 85 % of the side: corners blur two edges together.
        const double s = 0.15 + 0.7 * (k + 0.5) / o.stations_per_side;
        const Eigen::Vector2d base = a + s * (b - a);
        // Profile from inside (-search) to outside (+search).
        const int m = static_cast<int>(std::ceil(2 * search / step)) + 1;
        std::vector<double> prof(static_cast<std::size_t>(m));
        bool inside_image = true;
        for (int q = 0; q < m && inside_image; ++q) {
          const Eigen::Vector2d p = base + (-search + q * step) * n;
          inside_image = Sample(gray, p.x(), p.y(), prof[static_cast<std::size_t>(q)]);
        }
        if (!inside_image) continue;
        // Dark and bright levels from the profile's ends (a quarter each).
        const int quarter = std::max(1, m / 4);
        double dark = 0.0, bright = 0.0;
        for (int q = 0; q < quarter; ++q) {
          dark += prof[static_cast<std::size_t>(q)];
          bright += prof[static_cast<std::size_t>(m - 1 - q)];
        }
        dark /= quarter;
        bright /= quarter;
        if (bright - dark < 10.0) continue;  // no edge contrast here
        const double half = 0.5 * (dark + bright);
        // The crossing nearest the middle of the profile.
        double best = -1.0;
        double best_distance = 1e9;
        for (int q = 0; q + 1 < m; ++q) {
          const double p0 = prof[static_cast<std::size_t>(q)];
          const double p1 = prof[static_cast<std::size_t>(q + 1)];
          if ((p0 - half) * (p1 - half) <= 0.0 && p0 != p1) {
            const double x = -search + (q + (half - p0) / (p1 - p0)) * step;
            if (std::abs(x) < best_distance) {
              best_distance = std::abs(x);
              best = x;
            }
          }
        }
        if (best_distance > search) continue;
        edge_pixels.push_back(base + best * n);
      }
      if (edge_pixels.size() < 4) return result;
      std::vector<Eigen::Vector2d> edge_normalized(edge_pixels.size());
      camera.UndistortToNormalized(edge_pixels, edge_normalized);
      if (!FitLine(edge_normalized, lines[static_cast<std::size_t>(side)])) return result;
      for (const auto& p : edge_normalized) {
        const double d = lines[static_cast<std::size_t>(side)].n.dot(p) - lines[static_cast<std::size_t>(side)].c;
        sum_sq += d * d * camera.fx * camera.fy;  // normalized -> px^2 (approximately)
      }
      total_points += static_cast<int>(edge_pixels.size());
    }
    MarkerCorners refined;
    for (int k = 0; k < 4; ++k) {
      // Corner k joins side k-1 (ending at it) and side k (starting at it).
      Eigen::Vector2d xy;
      if (!Intersect(lines[static_cast<std::size_t>((k + 3) % 4)], lines[static_cast<std::size_t>(k)], xy)) {
        return result;
      }
      const auto px = camera.Project(Eigen::Vector3d(xy.x(), xy.y(), 1.0));
      if (!px) return result;
      refined[static_cast<std::size_t>(k)] = *px;
    }
    corners = refined;
    result.edge_points = total_points;
    result.edge_rms_px = std::sqrt(sum_sq / std::max(1, total_points));
  }
  result.ok = true;
  result.corners = corners;
  return result;
}

}  // namespace fpr::vision
