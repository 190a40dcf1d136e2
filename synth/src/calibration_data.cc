#include "fpr/synth/calibration_data.h"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <stdexcept>

#include "fpr/common/config.h"
#include "fpr/io/sequence.h"
#include "fpr/model/robot_model.h"
#include "fpr/synth/flight_sequence.h"

namespace fpr::synth {

namespace {

Eigen::Vector3d Gauss3(std::mt19937_64& rng, double sigma) {
  std::normal_distribution<double> n(0, sigma);
  return {n(rng), n(rng), n(rng)};
}

// X with a left perturbation: position + N(0, position_sigma), rotation Exp(N(0, rotation_sigma)) R.
Pose Perturbed(const Pose& X, std::mt19937_64& rng, double position_sigma, double rotation_sigma) {
  Pose out = X;
  out.translation() += Gauss3(rng, position_sigma);
  out.linear() = QuaternionExp(Gauss3(rng, rotation_sigma)).toRotationMatrix() * X.linear();
  return out;
}

bool InView(const vision::CameraModel& camera, const Eigen::Vector3d& p_C, double margin) {
  const auto px = camera.Project(p_C);
  return px && px->x() >= margin - 0.5 && px->y() >= margin - 0.5 && px->x() <= camera.width - 0.5 - margin &&
         px->y() <= camera.height - 0.5 - margin;
}

}  // namespace

Pose BoardInMarkerPlace(const vision::BoardSpec& board) {
  const std::vector<Eigen::Vector3d> points = vision::BoardPoints(board);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) centre += p / static_cast<double>(points.size());
  Pose X_MG = Pose::Identity();
  if (board.type != vision::BoardType::kAprilGrid) {
    // OpenCV's boards have z into the print: turned about x to face as M does.
    X_MG.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  }
  X_MG.translation() = -(X_MG.linear() * centre);
  return X_MG;
}

std::vector<BoardView> MakeBoardViews(const vision::CameraModel& camera, const vision::BoardSpec& board,
                                      const BoardViewsOptions& o, bool render) {
  const std::vector<Eigen::Vector3d> points = vision::BoardPoints(board);
  // The board's extent (from its points) and centre, in G.
  Eigen::Vector3d lo = points.front(), hi = points.front();
  for (const Eigen::Vector3d& p : points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector3d centre_G = 0.5 * (lo + hi);
  const double width_m = (hi - lo).head<2>().maxCoeff();
  // Facing the camera: G's z along the optical axis when it points into the
  // print (OpenCV's boards), against it when out of the print (Kalibr's).
  const bool z_into_print = board.type != vision::BoardType::kAprilGrid;
  const Eigen::Matrix3d R_face = z_into_print
                                     ? Eigen::Matrix3d::Identity()
                                     : Eigen::Matrix3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  std::unique_ptr<MarkerRenderer> renderer;
  vision::BoardPattern pattern;
  if (render) {
    pattern = vision::MakeBoardPattern(board);
    renderer = std::make_unique<MarkerRenderer>(camera, pattern.bitmap, pattern.Side());
  }
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  std::vector<BoardView> out;
  for (int tries = 0; static_cast<int>(out.size()) < o.views; ++tries) {
    if (tries > 1000 * o.views) throw std::runtime_error("board views: cannot fit the board in the image");
    const double fill = o.min_fill + (o.max_fill - o.min_fill) * u01(rng);
    const double distance = width_m * camera.fx / (fill * camera.width);
    const Eigen::Vector2d target(camera.width * (0.5 + 0.4 * u(rng)), camera.height * (0.5 + 0.4 * u(rng)));
    const Eigen::Vector2d ray = camera.UndistortToNormalized(target);
    const Eigen::Matrix3d R_CG = (Eigen::AngleAxisd(o.max_roll_deg * kDeg * u(rng), Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(o.max_tilt_deg * kDeg * u(rng), Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(o.max_tilt_deg * kDeg * u(rng), Eigen::Vector3d::UnitY()))
                                     .toRotationMatrix() *
                                 R_face;
    BoardView v;
    v.X_CG.linear() = R_CG;
    v.X_CG.translation() = distance * Eigen::Vector3d(ray.x(), ray.y(), 1) - R_CG * centre_G;
    bool ok = true;
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d p_C = v.X_CG * p;
      ok = ok && InView(camera, p_C, o.margin_px);
      if (!ok) break;
      v.truth_px.push_back(*camera.Project(p_C));
    }
    if (!ok) continue;
    if (render) {
      RenderOptions r = o.render;
      r.seed = o.seed * 1000 + out.size();
      v.image = renderer->Render(Compose(v.X_CG, pattern.X_GM), r);
    }
    out.push_back(std::move(v));
  }
  return out;
}

HandEyeSynthData MakeHandEyeViews(const model::RobotDescription& robot, const vision::CameraModel& camera,
                                  const HandEyeSynthOptions& o) {
  const model::RobotModel model(robot);
  model::ModelWorkspace ws(model);
  if (o.leg < 0 || o.leg >= static_cast<int>(robot.joints.size())) {
    throw std::invalid_argument("hand-eye synthesis: leg " + std::to_string(o.leg) + " out of range");
  }
  std::mt19937_64 rng(o.seed);
  HandEyeSynthData d;
  const io::Extrinsics nominal = FlightExtrinsics(robot, o.leg);
  d.truth.X_BC = Perturbed(nominal.X_BC, rng, o.mount_error_m, o.mount_error_deg * kDeg);
  d.truth.X_PM = Perturbed(nominal.X_PM, rng, o.mount_error_m, o.mount_error_deg * kDeg);
  // The points that must stay in view: the marker's corners, or the board's points (in M).
  std::vector<Eigen::Vector3d> check_M;
  for (const Eigen::Vector3d& c : vision::MarkerCornersInM(o.marker.size)) check_M.push_back(c);
  if (!o.board.empty()) {
    const Pose X_MG = BoardInMarkerPlace(vision::ParseBoardSpec(o.board));
    check_M.clear();
    for (const Eigen::Vector3d& p : vision::BoardPoints(vision::ParseBoardSpec(o.board))) check_M.push_back(X_MG * p);
  }
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  const Eigen::Vector3d& p_PA = robot.joints[static_cast<std::size_t>(o.leg)].p_PA;
  const double face = std::atan2(-p_PA.y(), -p_PA.x());
  for (int tries = 0; static_cast<int>(d.views.size()) < o.views; ++tries) {
    if (tries > 100 * o.views) {
      throw std::runtime_error("hand-eye synthesis: only " + std::to_string(d.views.size()) + " of " +
                               std::to_string(o.views) + " poses keep the marker in view; reduce turn_deg");
    }
    // The leg over its range with the platform at the origin: X_PB.
    Eigen::VectorXd q = model.NominalConfiguration();
    q.head<3>().setZero();
    q.segment<4>(3) << 1, 0, 0, 0;
    q(7 + o.leg) = (o.leg_min_deg + (o.leg_max_deg - o.leg_min_deg) * u01(rng)) * kDeg;
    model.ComputeIgm(q, ws);
    Pose X_PB = Pose::Identity();
    X_PB.translation() = ws.p_WB.segment<3>(3 * o.leg);
    X_PB.linear() =
        (Eigen::AngleAxisd(face, Eigen::Vector3d::UnitZ()) *
         QuaternionExp(Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(o.turn_axes) * o.turn_deg * kDeg))
            .toRotationMatrix();
    Pose X_WP = Pose::Identity();
    X_WP.translation() = Eigen::Vector3d(u(rng), u(rng), 1.5 + 0.3 * u(rng));
    X_WP.linear() = (Eigen::AngleAxisd(std::numbers::pi * u(rng), Eigen::Vector3d::UnitZ()) *
                     QuaternionExp(Eigen::Vector3d(u(rng), u(rng), 0) * o.platform_tilt_deg * kDeg))
                        .toRotationMatrix();
    HandEyeSynthView v;
    v.X_WP_true = X_WP;
    v.X_WB_true = Compose(X_WP, X_PB);
    v.X_CM = Compose(Compose(Inverse(d.truth.X_BC), Inverse(X_PB)), d.truth.X_PM);
    bool ok = v.X_CM.linear().col(2).dot(v.X_CM.translation()) < 0;  // the printed face towards C
    for (const Eigen::Vector3d& c : check_M) ok = ok && InView(camera, v.X_CM * c, o.margin_px);
    if (!ok) continue;
    v.X_WB = Perturbed(v.X_WB_true, rng, o.mocap_position_sigma_m, o.mocap_rotation_sigma_deg * kDeg);
    v.X_WP = Perturbed(v.X_WP_true, rng, o.mocap_position_sigma_m, o.mocap_rotation_sigma_deg * kDeg);
    d.views.push_back(v);
  }
  return d;
}

HandEyeSynthData WriteHandEyeDataset(const std::string& dir, const model::RobotDescription& robot,
                                     const vision::CameraModel& camera, const HandEyeSynthOptions& o,
                                     const std::string& robot_file) {
  const HandEyeSynthData d = MakeHandEyeViews(robot, camera, o);
  io::SequenceMeta meta;
  meta.marker = o.marker;
  meta.camera_rate_hz = 1.0;
  if (!robot_file.empty()) meta.leg = o.leg;
  meta.description = "synthetic hand-eye dataset, seed " + std::to_string(o.seed) + "; truth in truth/extrinsics.yaml";
  io::SequenceWriter writer(dir, meta, camera, std::nullopt);
  if (!robot_file.empty()) writer.CopyRobotFile(robot_file);
  // The rendered pattern and where it is in M: the marker itself, or the board in its place.
  std::unique_ptr<MarkerRenderer> renderer;
  Pose X_M_pattern = Pose::Identity();
  io::Extrinsics truth = d.truth;
  if (o.board.empty()) {
    renderer = std::make_unique<MarkerRenderer>(camera, vision::MakeMarkerBitmap(o.marker), o.marker.size);
  } else {
    const vision::BoardSpec board = vision::ParseBoardSpec(o.board);
    const vision::BoardPattern pattern = vision::MakeBoardPattern(board);
    renderer = std::make_unique<MarkerRenderer>(camera, pattern.bitmap, pattern.Side());
    const Pose X_MG = BoardInMarkerPlace(board);
    X_M_pattern = Compose(X_MG, pattern.X_GM);
    truth.X_PM = Compose(d.truth.X_PM, X_MG);  // the board's frame G in P
  }
  for (std::size_t k = 0; k < d.views.size(); ++k) {
    const TimeNs t = NsFromSeconds(1.0 + static_cast<double>(k));
    RenderOptions r = o.render;
    r.seed = o.seed * 100000 + k;
    writer.AddFrame(t, renderer->Render(Compose(d.views[k].X_CM, X_M_pattern), r));
    writer.AddMocap(t, d.views[k].X_WB, d.views[k].X_WP);
  }
  writer.Finish();
  std::filesystem::create_directories(dir + "/truth");
  io::SaveExtrinsics(truth, dir + "/truth/extrinsics.yaml");
  return d;
}

}  // namespace fpr::synth
