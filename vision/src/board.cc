#include "fpr/vision/board.h"

#include <algorithm>
#include <cmath>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>

#include "fpr/common/config.h"
#include "fpr/vision/marker_detector.h"

namespace fpr::vision {

namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = s.find(sep, start);
    out.push_back(s.substr(start, end - start));
    if (end == std::string::npos) return out;
    start = end + 1;
  }
}

[[noreturn]] void Bad(const std::string& text, const std::string& why) {
  throw ConfigError("board '" + text + "': " + why +
                    " (forms: chessboard:COLSxROWS:SQUARE, charuco:COLSxROWS:SQUARE:MARKER[:DICT], "
                    "aprilgrid:COLSxROWS:TAG[:SPACING[:FAMILY]], circles:COLSxROWS:SPACING; sizes in metres)");
}

double Number(const std::string& text, const std::string& field, const std::string& what) {
  const std::optional<double> v = ParseNumber(field);
  if (!v || *v <= 0) Bad(text, what + " '" + field + "' is not a positive number");
  return *v;
}

// OpenCV 4.6's predefined dictionaries, by name (vision's table).
int PredefinedDictionary(const std::string& text, const std::string& name) {
  const int id = PredefinedArucoDictionary(name);
  if (id < 0)
    Bad(text,
        "unknown ChArUco dictionary '" + name + "' (OpenCV's DICT_4X4_50 ... DICT_7X7_1000, DICT_ARUCO_ORIGINAL)");
  return id;
}

cv::Ptr<cv::aruco::CharucoBoard> MakeCharuco(const BoardSpec& s) {
  return cv::aruco::CharucoBoard::create(
      s.cols, s.rows, static_cast<float>(s.square), static_cast<float>(s.marker),
      cv::aruco::getPredefinedDictionary(
          static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(PredefinedDictionary(s.text, s.dictionary))));
}

// A bitmap of n x n white cells.
MarkerBitmap WhiteBitmap(int n) {
  MarkerBitmap b;
  b.modules = n;
  b.black_modules = n;
  b.cells.assign(static_cast<std::size_t>(n * n), 255);
  return b;
}

void SetCell(MarkerBitmap& b, int row, int col, std::uint8_t v) {
  b.cells[static_cast<std::size_t>(row * b.modules + col)] = v;
}

// X_GM for a bitmap of n modules whose top-left corner is at `top_left_G`;
// y_down: G's y runs down the print (z into it), else up (z out of it).
Pose PatternPose(int n, double module_m, const Eigen::Vector2d& top_left_G, bool y_down) {
  Pose X = Pose::Identity();
  const double half = 0.5 * n * module_m;
  if (y_down) {
    X.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
    X.translation() = Eigen::Vector3d(top_left_G.x() + half, top_left_G.y() + half, 0);
  } else {
    X.translation() = Eigen::Vector3d(top_left_G.x() + half, top_left_G.y() - half, 0);
  }
  return X;
}

}  // namespace

int BoardSpec::PointCount() const {
  switch (type) {
    case BoardType::kChessboard:
    case BoardType::kCircles:
      return cols * rows;
    case BoardType::kCharuco:
      return (cols - 1) * (rows - 1);
    case BoardType::kAprilGrid:
      return 4 * cols * rows;
  }
  return 0;
}

BoardSpec ParseBoardSpec(const std::string& text) {
  const std::vector<std::string> f = Split(text, ':');
  BoardSpec s;
  s.text = text;
  if (f.size() < 3) Bad(text, "too few fields");
  const std::vector<std::string> size = Split(f[1], 'x');
  if (size.size() != 2) Bad(text, "size '" + f[1] + "' is not COLSxROWS");
  const auto count = [&](const std::string& v) {
    const std::optional<long long> n = ParseInteger(v);
    if (!n || *n < 1 || *n > 1000) Bad(text, "count '" + v + "' is not a whole number in 1..1000");
    return static_cast<int>(*n);
  };
  s.cols = count(size[0]);
  s.rows = count(size[1]);
  s.square = Number(text, f[2], "size");
  if (f[0] == "chessboard" || f[0] == "circles") {
    s.type = f[0] == "chessboard" ? BoardType::kChessboard : BoardType::kCircles;
    if (f.size() != 3) Bad(text, "expected 3 fields");
    if (s.cols < 3 || s.rows < 3) Bad(text, "at least 3x3 points are needed");
    if (s.type == BoardType::kChessboard && s.cols == s.rows) {
      Bad(text, "a square chessboard's orientation is ambiguous: use different column and row counts");
    }
  } else if (f[0] == "charuco") {
    s.type = BoardType::kCharuco;
    if (f.size() < 4 || f.size() > 5) Bad(text, "expected 4 or 5 fields");
    s.marker = Number(text, f[3], "marker size");
    if (s.marker >= s.square) Bad(text, "the marker must be smaller than the square");
    if (s.cols < 3 || s.rows < 3) Bad(text, "at least 3x3 squares are needed");
    s.dictionary = f.size() == 5 ? f[4] : "DICT_4X4_50";
    PredefinedDictionary(text, s.dictionary);
  } else if (f[0] == "aprilgrid") {
    s.type = BoardType::kAprilGrid;
    if (f.size() > 5) Bad(text, "expected 3 to 5 fields");
    s.spacing = f.size() >= 4 ? Number(text, f[3], "spacing") : 0.3;
    s.dictionary = f.size() == 5 ? f[4] : "tag36h11";
    if (BackendOf(s.dictionary) != MarkerBackend::kAprilTag) {
      Bad(text, "'" + s.dictionary + "' is not an AprilTag family");
    }
    if (s.cols * s.rows > FamilySize(s.dictionary)) Bad(text, "more tags than the family has ids");
  } else {
    Bad(text, "unknown type '" + f[0] + "'");
  }
  return s;
}

std::vector<Eigen::Vector3d> BoardPoints(const BoardSpec& s) {
  std::vector<Eigen::Vector3d> p;
  p.reserve(static_cast<std::size_t>(s.PointCount()));
  switch (s.type) {
    case BoardType::kChessboard:
    case BoardType::kCircles:
      for (int j = 0; j < s.rows; ++j) {
        for (int i = 0; i < s.cols; ++i) p.emplace_back(i * s.square, j * s.square, 0);
      }
      break;
    case BoardType::kCharuco: {
      const cv::Ptr<cv::aruco::CharucoBoard> board = MakeCharuco(s);  // alive through the loop
      for (const cv::Point3f& c : board->chessboardCorners) p.emplace_back(c.x, c.y, c.z);
      break;
    }
    case BoardType::kAprilGrid: {
      const std::array<Eigen::Vector3d, 4> corners = MarkerCornersInM(s.square);
      const double pitch = s.square * (1 + s.spacing);
      for (int k = 0; k < s.cols * s.rows; ++k) {
        const Eigen::Vector3d centre((k % s.cols) * pitch + s.square / 2, (k / s.cols) * pitch + s.square / 2, 0);
        for (const Eigen::Vector3d& c : corners) p.push_back(centre + c);
      }
      break;
    }
  }
  return p;
}

BoardPattern MakeBoardPattern(const BoardSpec& s) {
  BoardPattern out;
  switch (s.type) {
    case BoardType::kChessboard: {
      // One module per square, the top-left square black, a square of white around.
      const int pad = 1, sq_c = s.cols + 1, sq_r = s.rows + 1;
      const int n = std::max(sq_c, sq_r) + 2 * pad;
      out.bitmap = WhiteBitmap(n);
      for (int r = 0; r < sq_r; ++r) {
        for (int c = 0; c < sq_c; ++c) {
          if ((r + c) % 2 == 0) SetCell(out.bitmap, pad + r, pad + c, 0);
        }
      }
      out.module_m = s.square;
      // Inner corner 0 is the bottom-right corner of the first square.
      out.X_GM = PatternPose(n, s.square, Eigen::Vector2d(-(pad + 1) * s.square, -(pad + 1) * s.square), true);
      return out;
    }
    case BoardType::kCharuco: {
      // Modules per square such that the marker is a whole number of cells
      // per bit and centred on whole cells (OpenCV then draws it exactly).
      const cv::Ptr<cv::aruco::CharucoBoard> board = MakeCharuco(s);
      const int bits = board->dictionary->markerSize + 2;
      int k = 0, marker_px = 0;
      for (int cand = bits + 2; cand <= 400 && k == 0; ++cand) {
        const double m = s.marker / s.square * cand;
        const int mi = static_cast<int>(std::lround(m));
        if (std::abs(m - mi) < 1e-6 && mi % bits == 0 && (cand - mi) % 2 == 0) k = cand, marker_px = mi;
      }
      if (k == 0 || marker_px == 0) {
        throw ConfigError("board '" + s.text +
                          "': cannot be rendered exactly (the marker over square ratio must be a fraction "
                          "with a small denominator, e.g. 0.75)");
      }
      cv::Mat drawn;
      board->draw(cv::Size(s.cols * k, s.rows * k), drawn, 0, 1);
      const int pad = k;
      const int n = std::max(drawn.cols, drawn.rows) + 2 * pad;
      out.bitmap = WhiteBitmap(n);
      for (int r = 0; r < drawn.rows; ++r) {
        for (int c = 0; c < drawn.cols; ++c)
          SetCell(out.bitmap, pad + r, pad + c, drawn.at<std::uint8_t>(r, c) > 127 ? 255 : 0);
      }
      out.module_m = s.square / k;
      out.X_GM = PatternPose(n, out.module_m, Eigen::Vector2d(-pad * out.module_m, -pad * out.module_m), true);
      return out;
    }
    case BoardType::kAprilGrid: {
      // Sub-modules per tag module such that the gap is whole.
      MarkerSpec tag;
      tag.family = s.dictionary;
      const MarkerBitmap first = MakeMarkerBitmap(tag, 0);
      const int black = first.black_modules, off = (first.modules - first.black_modules) / 2;
      int k = 0, gap = 0;
      for (int cand = 1; cand <= 20 && k == 0; ++cand) {
        const double g = s.spacing * black * cand;
        if (std::abs(g - std::round(g)) < 1e-6) k = cand, gap = static_cast<int>(std::lround(g));
      }
      if (k == 0) {
        throw ConfigError("board '" + s.text + "': cannot be rendered exactly (spacing times " + std::to_string(black) +
                          " modules must be a multiple of 1/20)");
      }
      const int tag_cells = black * k, pitch = tag_cells + gap, pad = 2 * k;
      const int w = s.cols * pitch - gap, h = s.rows * pitch - gap;
      const int n = std::max(w, h) + 2 * pad;
      out.bitmap = WhiteBitmap(n);
      for (int id = 0; id < s.cols * s.rows; ++id) {
        tag.id = id;
        const MarkerBitmap b = MakeMarkerBitmap(tag, 0);
        // Row 0 of tags at the bottom (Kalibr).
        const int row0 = pad + (s.rows - 1 - id / s.cols) * pitch, col0 = pad + (id % s.cols) * pitch;
        for (int r = 0; r < tag_cells; ++r) {
          for (int c = 0; c < tag_cells; ++c) SetCell(out.bitmap, row0 + r, col0 + c, b.At(off + r / k, off + c / k));
        }
      }
      out.module_m = s.square / tag_cells;
      // Tag 0's bottom-left corner is G's origin.
      const double top = (pad + (s.rows - 1) * pitch + tag_cells) * out.module_m;
      out.X_GM = PatternPose(n, out.module_m, Eigen::Vector2d(-pad * out.module_m, top), false);
      return out;
    }
    case BoardType::kCircles:
      break;
  }
  throw ConfigError("board '" + s.text + "': circle grids are not rendered (module bitmaps cannot draw circles)");
}

struct BoardDetector::Impl {
  cv::Ptr<cv::aruco::CharucoBoard> charuco;
  cv::Ptr<cv::aruco::DetectorParameters> aruco_params;
  std::unique_ptr<MarkerDetector> tags;
};

namespace {

// A pinhole guess without distortion, before the intrinsics are known.
CameraModel PinholeGuess(int width, int height) {
  CameraModel guess;
  guess.width = width;
  guess.height = height;
  guess.fx = guess.fy = std::max(width, height);
  guess.cx = 0.5 * (width - 1);
  guess.cy = 0.5 * (height - 1);
  return guess;
}

}  // namespace

BoardDetector::BoardDetector(BoardSpec spec, int width, int height)
    : BoardDetector(std::move(spec), PinholeGuess(width, height)) {}

BoardDetector::BoardDetector(BoardSpec spec, const CameraModel& camera)
    : spec_(std::move(spec)), impl_(std::make_unique<Impl>()) {
  if (spec_.type == BoardType::kCharuco) {
    impl_->charuco = MakeCharuco(spec_);
    impl_->aruco_params = cv::aruco::DetectorParameters::create();
  } else if (spec_.type == BoardType::kAprilGrid) {
    DetectorOptions o;
    o.decimation = 1;
    impl_->tags = MarkerDetector::Create(spec_.dictionary, camera, o);
  }
}

BoardDetector::~BoardDetector() = default;

BoardObservation BoardDetector::Detect(const cv::Mat& gray) const {
  if (gray.empty() || gray.type() != CV_8UC1) throw std::invalid_argument("board detection needs an 8-bit grey image");
  BoardObservation o;
  std::vector<cv::Point2f> pts;
  std::vector<int> ids;
  switch (spec_.type) {
    case BoardType::kChessboard: {
      if (cv::findChessboardCornersSB(gray, cv::Size(spec_.cols, spec_.rows), pts,
                                      cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY)) {
        for (int k = 0; k < static_cast<int>(pts.size()); ++k) ids.push_back(k);
      }
      break;
    }
    case BoardType::kCircles: {
      if (cv::findCirclesGrid(gray, cv::Size(spec_.cols, spec_.rows), pts, cv::CALIB_CB_SYMMETRIC_GRID)) {
        for (int k = 0; k < static_cast<int>(pts.size()); ++k) ids.push_back(k);
      }
      break;
    }
    case BoardType::kCharuco: {
      std::vector<std::vector<cv::Point2f>> marker_corners;
      std::vector<int> marker_ids;
      cv::aruco::detectMarkers(gray, impl_->charuco->dictionary, marker_corners, marker_ids, impl_->aruco_params);
      if (!marker_ids.empty()) {
        cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, impl_->charuco, pts, ids);
      }
      // OpenCV 4.6's interpolated corners sit about (+0.5, +0.5) px off the
      // true ones on rendered boards (vision_board_test): its own
      // sub-pixel pass does not move them. A saddle-point refinement over a
      // window well inside a square does.
      if (!pts.empty()) {
        cv::cornerSubPix(gray, pts, cv::Size(4, 4), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
      }
      break;
    }
    case BoardType::kAprilGrid: {
      for (const MarkerDetection& d : impl_->tags->Detect(gray)) {
        if (d.id < 0 || d.id >= spec_.cols * spec_.rows) continue;
        for (int j = 0; j < 4; ++j) {
          ids.push_back(4 * d.id + j);
          pts.emplace_back(static_cast<float>(d.corners[j].x()), static_cast<float>(d.corners[j].y()));
        }
      }
      break;
    }
  }
  if (pts.empty()) {
    o.reason = "board not found";
    return o;
  }
  o.found = true;
  o.ids = ids;
  for (const cv::Point2f& p : pts) o.pixels.emplace_back(p.x, p.y);
  // Sharpness over the points' bounding box.
  const cv::Rect box = cv::boundingRect(pts) & cv::Rect(0, 0, gray.cols, gray.rows);
  if (box.area() > 0) {
    cv::Mat lap;
    cv::Laplacian(gray(box), lap, CV_64F);
    cv::Scalar mean, sd;
    cv::meanStdDev(lap, mean, sd);
    o.sharpness = sd[0] * sd[0];
  }
  return o;
}

}  // namespace fpr::vision
