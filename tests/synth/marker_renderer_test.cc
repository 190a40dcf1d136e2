// The synthetic camera's geometry against the exact projection. A black square
// on white is rendered; the image's "darkness" (white minus grey, normalized)
// summed over all pixels is the area of the square's image, and its first
// moments give the centroid, both exactly under area sampling. They are
// compared with the area and centroid of the projected square's outline
// (densely sampled through the camera model: edges are curved under
// distortion). An edge offset of e px changes the area by about e times the
// perimeter, and a half-pixel convention error shifts the centroid by 0.5 px,
// so these checks resolve corner placement far below the 0.05 px bound.
#include "fpr/synth/marker_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fpr/io/camera_io.h"

namespace fpr::synth {
namespace {

vision::CameraModel Camera() {
  return io::LoadCameraInfoYaml(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
}

// One black module in a 3x3 grid with a white quiet zone: a plain black square.
vision::MarkerBitmap BlackSquare() {
  vision::MarkerBitmap bm;
  bm.modules = 3;
  bm.black_modules = 1;
  bm.cells.assign(9, 255);
  bm.cells[4] = 0;
  return bm;
}

Pose MarkerPose(double tilt_deg, double yaw_deg, const Eigen::Vector3d& p_CM) {
  // Facing the camera (z_M towards -z_C), then tilted and turned.
  const Eigen::Matrix3d facing = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Pose X = Pose::Identity();
  X.linear() = facing * Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()) *
               Eigen::AngleAxisd(tilt_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitY());
  X.translation() = p_CM;
  return X;
}

struct Moments {
  double area = 0.0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double perimeter = 0.0;
};

// Area, centroid and perimeter of the projected outline of the square, edges sampled densely.
Moments OutlineMoments(const vision::CameraModel& cam, const Pose& X_CM, double size) {
  const double h = 0.5 * size;
  const Eigen::Vector3d c[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  std::vector<Eigen::Vector2d> poly;
  for (int e = 0; e < 4; ++e) {
    for (int k = 0; k < 400; ++k) {
      const Eigen::Vector3d p = c[e] + (c[(e + 1) % 4] - c[e]) * (k / 400.0);
      poly.push_back(*cam.Project(X_CM * p));
    }
  }
  Moments m;
  double a2 = 0.0;
  Eigen::Vector2d cs = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& p = poly[i];
    const Eigen::Vector2d& q = poly[(i + 1) % poly.size()];
    const double cross = p.x() * q.y() - q.x() * p.y();
    a2 += cross;
    cs += (p + q) * cross;
    m.perimeter += (q - p).norm();
  }
  m.area = std::abs(0.5 * a2);
  m.centroid = cs / (3.0 * a2);
  return m;
}

Moments ImageMoments(const cv::Mat& radiance, double white) {
  Moments m;
  for (int j = 0; j < radiance.rows; ++j) {
    for (int i = 0; i < radiance.cols; ++i) {
      const double d = (white - radiance.at<float>(j, i)) / white;
      m.area += d;
      m.centroid += d * Eigen::Vector2d(i, j);  // pixel centres at integers
    }
  }
  m.centroid /= m.area;
  return m;
}

void CheckGeometry(const vision::CameraModel& cam, const Pose& X_CM, double size, int supersampling = 16,
                   double bound = 0.01) {
  MarkerRenderer renderer(cam, BlackSquare(), size);
  RenderOptions o;
  o.background = 255;
  o.white_level = 255;
  o.black_level = 0;
  o.supersampling = supersampling;
  const Moments image = ImageMoments(renderer.RenderRadiance(X_CM, o), 255.0);
  const Moments truth = OutlineMoments(cam, X_CM, size);
  const double edge_offset = (image.area - truth.area) / truth.perimeter;
  EXPECT_LT(std::abs(edge_offset), bound) << "px; area " << image.area << " vs " << truth.area;
  std::printf("square of %.0f px^2: edge offset %.4f px, centroid error %.4f px\n", truth.area, edge_offset,
              (image.centroid - truth.centroid).norm());
  EXPECT_LT((image.centroid - truth.centroid).norm(), bound) << "px";
}

TEST(MarkerRenderer, FrontoParallelGeometryIsExact) {
  vision::CameraModel cam = Camera();
  cam.distortion = {0, 0, 0, 0, 0};
  CheckGeometry(cam, MarkerPose(0, 0, {0.0, 0.0, 1.0}), 0.109);
  CheckGeometry(cam, MarkerPose(0, 17, {0.13, -0.07, 0.9}), 0.109);       // off-centre, turned
  CheckGeometry(cam, MarkerPose(0, 0, {0.0, 0.0, 1.0}), 0.109, 8, 0.02);  // the default supersampling
}

TEST(MarkerRenderer, TiltedAndDistortedGeometryIsExact) {
  const vision::CameraModel cam = Camera();  // nominal distortion
  CheckGeometry(cam, MarkerPose(50, 30, {0.05, 0.03, 1.0}), 0.109);
  CheckGeometry(cam, MarkerPose(60, -20, {-0.25, 0.15, 0.8}), 0.109);  // near the image corner
  CheckGeometry(cam, MarkerPose(10, 5, {0.0, 0.0, 3.5}), 0.109);       // about 16 px wide
}

TEST(MarkerRenderer, CornersAreTopLeftTopRightBottomRightBottomLeft) {
  const vision::CameraModel cam = Camera();
  MarkerRenderer renderer(cam, BlackSquare(), 0.1);
  // Fronto-parallel and upright: printed x right and y up appear as image right and up.
  const auto c = renderer.ProjectCorners(MarkerPose(0, 0, {0, 0, 1}));
  ASSERT_TRUE(c.has_value());
  EXPECT_LT((*c)[0].x(), (*c)[1].x());  // TL left of TR
  EXPECT_LT((*c)[0].y(), (*c)[3].y());  // TL above BL (image v grows downwards)
  EXPECT_NEAR((*c)[1].x() - (*c)[0].x(), 0.1 * cam.fx, 1.0);
  // Behind the camera: no corners.
  EXPECT_FALSE(renderer.ProjectCorners(MarkerPose(0, 0, {0, 0, -1})).has_value());
}

TEST(MarkerRenderer, RealMarkersShowTheirModules) {
  const vision::CameraModel cam = Camera();
  for (const char* family : {"tag36h11", "aruco:DICT_6X6_250"}) {
    vision::MarkerSpec spec;
    spec.family = family;
    spec.id = 3;
    const vision::MarkerBitmap bm = vision::MakeMarkerBitmap(spec);
    MarkerRenderer renderer(cam, bm, 0.109);
    RenderOptions o;
    const cv::Mat img = renderer.Render(MarkerPose(0, 0, {0, 0, 0.6}), o);
    // Sample each module's centre through the camera: its grey level is the bitmap's.
    const double ms = 0.109 / bm.black_modules;
    const double half = 0.5 * ms * bm.modules;
    int mismatches = 0;
    for (int r = 0; r < bm.modules; ++r) {
      for (int col = 0; col < bm.modules; ++col) {
        const Eigen::Vector3d p_M(-half + (col + 0.5) * ms, half - (r + 0.5) * ms, 0);
        const auto px = cam.Project(MarkerPose(0, 0, {0, 0, 0.6}) * p_M);
        const int v =
            img.at<std::uint8_t>(static_cast<int>(std::lround(px->y())), static_cast<int>(std::lround(px->x())));
        const bool white = v > 125;
        if (white != (bm.At(r, col) != 0)) ++mismatches;
      }
    }
    EXPECT_EQ(mismatches, 0) << family;
  }
}

TEST(MarkerRenderer, SensorEffectsAreSeededAndBounded) {
  const vision::CameraModel cam = Camera();
  vision::MarkerSpec spec;
  MarkerRenderer renderer(cam, vision::MakeMarkerBitmap(spec), 0.109);
  const Pose X = MarkerPose(20, 10, {0, 0, 1});
  RenderOptions o;
  o.noise_sigma = 8;
  o.seed = 42;
  const cv::Mat a = renderer.Render(X, o);
  const cv::Mat b = renderer.Render(X, o);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);  // same seed, same image
  o.seed = 43;
  EXPECT_GT(cv::norm(a, renderer.Render(X, o), cv::NORM_L1), 0.0);

  // Noise of sigma 8 on a flat background: measured sigma close to 8.
  RenderOptions flat;
  flat.noise_sigma = 8;
  const cv::Mat noisy = renderer.Render(MarkerPose(0, 0, {0, 0, -1}), flat);  // marker behind: background only
  cv::Scalar mean, sd;
  cv::meanStdDev(noisy, mean, sd);
  EXPECT_NEAR(sd[0], 8.0, 0.2);
  EXPECT_NEAR(mean[0], flat.background, 0.2);
  flat.fast_noise = true;  // OpenCV's generator: the same statistics, its own seeded realization
  const cv::Mat fast = renderer.Render(MarkerPose(0, 0, {0, 0, -1}), flat);
  cv::meanStdDev(fast, mean, sd);
  EXPECT_NEAR(sd[0], 8.0, 0.2);
  EXPECT_NEAR(mean[0], flat.background, 0.2);
  EXPECT_EQ(cv::norm(fast, renderer.Render(MarkerPose(0, 0, {0, 0, -1}), flat), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(fast, noisy, cv::NORM_L1), 0.0);

  // Vignetting darkens the corners, not the centre.
  RenderOptions vig;
  vig.vignetting = 0.4;
  const cv::Mat v = renderer.Render(MarkerPose(0, 0, {0, 0, -1}), vig);
  EXPECT_EQ(v.at<std::uint8_t>(240, 320), 150);
  EXPECT_NEAR(v.at<std::uint8_t>(0, 0), 150 * 0.6, 1.5);

  // Motion blur spreads edges: fewer pure black or white pixels than a still frame.
  const cv::Mat still = renderer.Render(X, RenderOptions{});
  Pose X_end = X;
  X_end.translation().x() += 0.02;
  const cv::Mat blurred = renderer.Render(X, X_end, RenderOptions{});
  const auto extreme = [](const cv::Mat& m) { return cv::countNonZero(m <= 30) + cv::countNonZero(m >= 220); };
  EXPECT_LT(extreme(blurred), extreme(still));

  // An occluder covers its polygon.
  RenderOptions occ;
  occ.occluder = {{300, 200}, {340, 200}, {340, 260}, {300, 260}};
  const cv::Mat o_img = renderer.Render(X, occ);
  EXPECT_EQ(o_img.at<std::uint8_t>(230, 320), 60);
}

// Sampling only around the marker's image changes no pixel: the region
// against every pixel sampled, for poses in the middle, at the image border
// (partly out of view), tilted under distortion and far out of view.
TEST(MarkerRenderer, RegionRenderingMatchesTheWholeImage) {
  const vision::CameraModel cam = Camera();
  vision::MarkerSpec spec;
  MarkerRenderer renderer(cam, vision::MakeMarkerBitmap(spec), 0.109);
  RenderOptions region, whole;
  whole.skip_background = false;
  for (const Pose& X :
       {MarkerPose(20, 10, {0, 0, 1}), MarkerPose(60, -20, {-0.25, 0.15, 0.8}), MarkerPose(5, 40, {0.33, 0.0, 0.7}),
        MarkerPose(0, 0, {2.0, 0.0, 0.5}), MarkerPose(30, 0, {0.0, -0.24, 0.5})}) {
    const cv::Mat a = renderer.RenderRadiance(X, region), b = renderer.RenderRadiance(X, whole);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << X.translation().transpose();
  }
}

// Adaptive blur: a still exposure renders as the still frame; a moving one
// uses more poses, up to blur_steps (then it is the fixed-step image).
TEST(MarkerRenderer, AdaptiveBlurFollowsTheImageMotion) {
  const vision::CameraModel cam = Camera();
  vision::MarkerSpec spec;
  MarkerRenderer renderer(cam, vision::MakeMarkerBitmap(spec), 0.109);
  const Pose X = MarkerPose(20, 10, {0, 0, 1});
  RenderOptions fixed, adaptive;
  adaptive.blur_step_px = 0.5;
  EXPECT_EQ(cv::norm(renderer.Render(X, X, adaptive), renderer.Render(X, fixed), cv::NORM_INF), 0.0);
  Pose X_end = X;
  X_end.translation().x() += 0.02;  // about 10 px: capped at blur_steps
  EXPECT_EQ(cv::norm(renderer.Render(X, X_end, adaptive), renderer.Render(X, X_end, fixed), cv::NORM_INF), 0.0);
  Pose X_small = X;
  X_small.translation().x() += 0.0005;  // about 0.27 px: one pose, the mid-exposure one is not needed
  const cv::Mat small = renderer.Render(X, X_small, adaptive);
  EXPECT_LE(cv::norm(small, renderer.Render(X, fixed), cv::NORM_INF), 60.0);
  EXPECT_GT(cv::norm(renderer.Render(X, X_small, fixed), small, cv::NORM_L1), 0.0);
}

}  // namespace
}  // namespace fpr::synth
