#include "fpr/calib/hand_eye.h"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>
#include <ceres/rotation.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

#include "fpr/common/error.h"
#include "fpr/vision/marker.h"
#include "fpr/vision/marker_pose.h"
#include "fpr/vision/opencv_convert.h"

namespace fpr::calib {

namespace {

// One target point's reprojection through the camera model (pinhole +
// plumb_bob, vision::CameraModel's), templated for Ceres's automatic
// derivatives. The view's two motion-capture poses carry corrections (the
// errors in the variables): delta = [dp_B, w_B, dp_P, w_P] with X_W*' =
// (Exp(w), dp) X_W* (left perturbations, in W), held to zero by their prior;
// the time offset dt adds dt * [v_B, w_B, v_P, w_P] (the poses at t + dt, to
// first order).
struct PointCost {
  PointCost(const vision::CameraModel& camera, const TargetView& view, const Eigen::Vector3d& p_T,
            const Eigen::Vector2d& uv, double sigma)
      : camera_(camera),
        R_WB_(view.X_WB.linear()),
        p_WB_(view.X_WB.translation()),
        R_WP_(view.X_WP.linear()),
        p_WP_(view.X_WP.translation()),
        p_T_(p_T),
        uv_(uv),
        sigma_(sigma) {
    rates_ << view.V_WB, view.V_WP;
  }

  template <typename T>
  bool operator()(const T* q_BC, const T* p_BC, const T* q_PT, const T* p_PT, const T* delta_in, const T* dt,
                  T* residual) const {
    T delta[12];
    for (int k = 0; k < 12; ++k) delta[k] = delta_in[k] + dt[0] * rates_(k);
    const Eigen::Map<const Eigen::Quaternion<T>> R_BC(q_BC), R_PT(q_PT);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_BC(p_BC), t_PT(p_PT);
    const Eigen::Matrix<T, 3, 1> p_P = R_PT * p_T_.cast<T>() + t_PT;
    // In W through the corrected X_WP, back into B through the corrected X_WB.
    const Eigen::Matrix<T, 3, 1> r_P = R_WP_.cast<T>() * p_P;
    Eigen::Matrix<T, 3, 1> p_W;
    ceres::AngleAxisRotatePoint(delta + 9, r_P.data(), p_W.data());
    p_W += p_WP_.cast<T>() + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(delta + 6);
    const Eigen::Matrix<T, 3, 1> d_W = p_W - p_WB_.cast<T>() - Eigen::Map<const Eigen::Matrix<T, 3, 1>>(delta);
    const T minus_w_B[3] = {-delta[3], -delta[4], -delta[5]};
    Eigen::Matrix<T, 3, 1> u_W;
    ceres::AngleAxisRotatePoint(minus_w_B, d_W.data(), u_W.data());
    const Eigen::Matrix<T, 3, 1> p_B = R_WB_.transpose().cast<T>() * u_W;
    const Eigen::Matrix<T, 3, 1> p_C = R_BC.conjugate() * (p_B - t_BC);
    if (!(p_C.z() > T(1e-6))) return false;  // behind the camera: the step is refused
    const T x = p_C.x() / p_C.z(), y = p_C.y() / p_C.z();
    const Eigen::Matrix<T, 2, 1> xd = vision::PlumbBobDistort(camera_.distortion, x, y);
    residual[0] = (camera_.fx * xd.x() + camera_.cx - uv_.x()) / sigma_;
    residual[1] = (camera_.fy * xd.y() + camera_.cy - uv_.y()) / sigma_;
    return true;
  }

  const vision::CameraModel& camera_;
  Eigen::Matrix3d R_WB_;
  Eigen::Vector3d p_WB_;
  Eigen::Matrix3d R_WP_;
  Eigen::Vector3d p_WP_, p_T_;
  Eigen::Vector2d uv_;
  double sigma_;
  Eigen::Matrix<double, 12, 1> rates_;
};

// A Gaussian prior on a pose: r = U [p - p0; 2 vec(q q0^-1)] with U^T U the
// inverse covariance (left perturbation, as the covariances are reported).
struct PosePrior {
  PosePrior(const Pose& X0, const Matrix6d& covariance)
      : q0_(X0.linear()), p0_(X0.translation()), U_(covariance.inverse().llt().matrixU()) {}
  template <typename T>
  bool operator()(const T* q, const T* p, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> Q(q);
    const Eigen::Quaternion<T> dq = Q * q0_.conjugate().cast<T>();
    Eigen::Matrix<T, 6, 1> e;
    for (int k = 0; k < 3; ++k) e(k) = p[k] - T(p0_(k));
    const T sign = dq.w() < T(0) ? T(-1) : T(1);
    e.template tail<3>() = T(2) * sign * dq.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(residual);
    out = U_.cast<T>() * e;
    return true;
  }
  Eigen::Quaterniond q0_;
  Eigen::Vector3d p0_;
  Matrix6d U_;
};

// A pose's [dp, dtheta] covariance from Ceres's blocks, taken in the
// quaternion's ambient space and mapped to the left rotation vector
// (dtheta = 2 vec(dq q^-1)), whatever the manifold's own tangent convention.
Matrix6d PoseCovariance(const ceres::Covariance& cov, const double* q, const double* p) {
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> qq;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> pp;
  Eigen::Matrix<double, 3, 4, Eigen::RowMajor> pq;
  cov.GetCovarianceBlock(q, q, qq.data());
  cov.GetCovarianceBlock(p, p, pp.data());
  cov.GetCovarianceBlock(p, q, pq.data());
  const Eigen::Quaterniond q_inv = Eigen::Map<const Eigen::Quaterniond>(q).conjugate();
  Eigen::Matrix<double, 3, 4> G;  // d(dtheta) / d(q's x, y, z, w)
  for (int k = 0; k < 4; ++k) {
    Eigen::Quaterniond e(0, 0, 0, 0);
    e.coeffs()(k) = 1;
    G.col(k) = 2 * (e * q_inv).vec();
  }
  Matrix6d out;
  out.topLeftCorner<3, 3>() = pp;
  out.bottomRightCorner<3, 3>() = G * qq * G.transpose();
  out.topRightCorner<3, 3>() = pq * G.transpose();
  out.bottomLeftCorner<3, 3>() = out.topRightCorner<3, 3>().transpose();
  return out;
}

// The motion capture's pose advanced by dt at velocity V (first order, as in PointCost).
Pose Advanced(const Pose& X, const Vector6d& V, double dt) {
  if (dt == 0) return X;
  Pose out = X;
  out.translation() += dt * V.head<3>();
  out.linear() = QuaternionExp(dt * V.tail<3>()).toRotationMatrix() * X.linear();
  return out;
}

double ReprojectionRms(const vision::CameraModel& camera, std::span<const TargetView> views,
                       const std::vector<std::size_t>& used, const Pose& X_BC, const Pose& X_PT, double dt = 0) {
  double sq = 0;
  std::size_t n = 0;
  for (std::size_t k : used) {
    const TargetView& v = views[k];
    const Pose X_CT = Compose(
        Compose(Inverse(X_BC), Compose(Inverse(Advanced(v.X_WB, v.V_WB, dt)), Advanced(v.X_WP, v.V_WP, dt))), X_PT);
    for (std::size_t j = 0; j < v.points_T.size(); ++j) {
      const auto px = camera.Project(X_CT * v.points_T[j]);
      sq += px ? (*px - v.pixels[j]).squaredNorm() : 1e6;
      ++n;
    }
  }
  return std::sqrt(sq / static_cast<double>(std::max<std::size_t>(1, n)));
}

TargetView ToTarget(const HandEyeView& v, const std::array<Eigen::Vector3d, 4>& corners_M) {
  TargetView t;
  t.X_WB = v.X_WB;
  t.X_WP = v.X_WP;
  t.V_WB = v.V_WB;
  t.V_WP = v.V_WP;
  for (int j = 0; j < 4; ++j) {
    t.points_T.push_back(corners_M[static_cast<std::size_t>(j)]);
    t.pixels.push_back(v.corners[j]);
  }
  return t;
}

// The joint refinement from a start: X_BC free (or under a prior), X_PT
// free, per-view mocap corrections, optionally the time offset.
void Refine(const vision::CameraModel& camera, std::span<const TargetView> views, const std::vector<std::size_t>& used,
            const HandEyeOptions& options, const Matrix6d* prior_BC, HandEyeResult& result) {
  Eigen::Quaterniond q_BC(result.closed_form.X_BC.linear()), q_PT(result.closed_form.X_PM.linear());
  Eigen::Vector3d p_BC = result.closed_form.X_BC.translation(), p_PT = result.closed_form.X_PM.translation();
  double dt = 0;
  ceres::Problem problem;
  const double sigma = options.corner_sigma_px;
  std::vector<Eigen::Matrix<double, 12, 1>> deltas(used.size(), Eigen::Matrix<double, 12, 1>::Zero());
  Eigen::Matrix<double, 12, 12> prior = Eigen::Matrix<double, 12, 12>::Zero();
  for (int k = 0; k < 12; ++k) {
    prior(k, k) = 1.0 / ((k % 6) < 3 ? options.mocap_position_sigma_m : options.mocap_rotation_sigma_rad);
  }
  auto* ordering = new ceres::ParameterBlockOrdering;
  std::size_t points = 0;
  for (std::size_t i = 0; i < used.size(); ++i) {
    const TargetView& v = views[used[i]];
    double* delta = deltas[i].data();
    for (std::size_t j = 0; j < v.points_T.size(); ++j) {
      auto* cost = new ceres::AutoDiffCostFunction<PointCost, 2, 4, 3, 4, 3, 12, 1>(
          new PointCost(camera, v, v.points_T[j], v.pixels[j], sigma));
      problem.AddResidualBlock(cost, new ceres::HuberLoss(options.huber_px / sigma), q_BC.coeffs().data(), p_BC.data(),
                               q_PT.coeffs().data(), p_PT.data(), delta, &dt);
      ++points;
    }
    problem.AddResidualBlock(new ceres::NormalPrior(ceres::Matrix(prior), ceres::Vector::Zero(12)), nullptr, delta);
    ordering->AddElementToGroup(delta, 0);  // eliminated first (Schur)
  }
  for (double* b : {q_BC.coeffs().data(), p_BC.data(), q_PT.coeffs().data(), p_PT.data(), &dt}) {
    ordering->AddElementToGroup(b, 1);
  }
  problem.SetManifold(q_BC.coeffs().data(), new ceres::EigenQuaternionManifold);
  problem.SetManifold(q_PT.coeffs().data(), new ceres::EigenQuaternionManifold);
  if (prior_BC) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PosePrior, 6, 4, 3>(new PosePrior(result.closed_form.X_BC, *prior_BC)), nullptr,
        q_BC.coeffs().data(), p_BC.data());
  }
  if (options.estimate_time_offset) {
    ceres::Matrix a(1, 1);
    a(0, 0) = 1.0 / options.time_offset_prior_s;
    problem.AddResidualBlock(new ceres::NormalPrior(a, ceres::Vector::Zero(1)), nullptr, &dt);
  } else {
    problem.SetParameterBlockConstant(&dt);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  struct Callback : ceres::IterationCallback {
    explicit Callback(const std::function<void(int, double)>& f) : fn(f) {}
    ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
      fn(s.iteration, s.cost);
      return ceres::SOLVER_CONTINUE;
    }
    const std::function<void(int, double)>& fn;
  };
  Callback callback(options.on_iteration);
  if (options.on_iteration) so.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  HandEyeSolution& r = result.refined;
  r.X_BC = PoseFromPositionQuaternion(p_BC, q_BC.normalized());
  r.X_PM = PoseFromPositionQuaternion(p_PT, q_PT.normalized());
  r.reprojection_rms_px = ReprojectionRms(camera, views, used, r.X_BC, r.X_PM, dt);
  result.time_offset_s = dt;

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;  // full rank (the priors): no SVD needed
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {
      {q_BC.coeffs().data(), q_BC.coeffs().data()}, {p_BC.data(), p_BC.data()}, {p_BC.data(), q_BC.coeffs().data()},
      {q_PT.coeffs().data(), q_PT.coeffs().data()}, {p_PT.data(), p_PT.data()}, {p_PT.data(), q_PT.coeffs().data()}};
  if (options.estimate_time_offset) blocks.emplace_back(&dt, &dt);
  if (covariance.Compute(blocks, &problem)) {
    // A posteriori: the residuals' own variance when above the assumed one.
    // The priors add as many residuals as their parameters: the degrees of
    // freedom are the points' 2 per point less the 12 parameters solved.
    const double dof = std::max(1.0, 2.0 * static_cast<double>(points) - 12.0);
    const double scale = std::max(1.0, 2.0 * summary.final_cost / dof);
    r.covariance_BC = scale * PoseCovariance(covariance, q_BC.coeffs().data(), p_BC.data());
    r.covariance_PM = scale * PoseCovariance(covariance, q_PT.coeffs().data(), p_PT.data());
    if (options.estimate_time_offset) {
      double var = 0;
      covariance.GetCovarianceBlock(&dt, &dt, &var);
      result.time_offset_sd_s = std::sqrt(scale * var);
    }
  }
}

std::string AxisText(const Eigen::Vector3d& a) {
  static const char* kNames[3] = {"x", "y", "z"};
  int k = 0;
  a.cwiseAbs().maxCoeff(&k);
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.2f, %.2f, %.2f] (nearest B's %s)", a.x(), a.y(), a.z(), kNames[k]);
  return buf;
}

}  // namespace

DegenerateMotionError::DegenerateMotionError(MotionDiagnostics diagnostics)
    : InsufficientData([&] {
        std::string m = "degenerate hand-eye data: ";
        for (std::size_t i = 0; i < diagnostics.problems.size(); ++i) m += (i ? "; " : "") + diagnostics.problems[i];
        return m;
      }()),
      diagnostics_(std::move(diagnostics)) {}

MotionDiagnostics AnalyzeHandEyeMotions(std::span<const Pose> X_BP, const HandEyeOptions& options) {
  MotionDiagnostics d;
  d.views = static_cast<int>(X_BP.size());
  if (X_BP.empty()) {
    d.problems.push_back("no views");
    return d;
  }
  // The mean rotation (Karcher: a few fixed-point steps), then the spread
  // of the rotation vectors about it, as left perturbations (in B).
  std::vector<Eigen::Quaterniond> q;
  q.reserve(X_BP.size());
  for (const Pose& X : X_BP) q.emplace_back(X.linear());
  Eigen::Quaterniond mean = q.front();
  std::vector<Eigen::Vector3d> w(q.size());
  for (int it = 0; it < 10; ++it) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < q.size(); ++i) sum += (w[i] = QuaternionLog(q[i] * mean.conjugate()));
    const Eigen::Vector3d step = sum / static_cast<double>(q.size());
    mean = (QuaternionExp(step) * mean).normalized();
    if (step.norm() < 1e-12) break;
  }
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector3d wi = QuaternionLog(q[i] * mean.conjugate());
    S += wi * wi.transpose();
  }
  S /= static_cast<double>(q.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S);  // ascending
  for (int k = 0; k < 3; ++k) {
    d.spread_deg(k) = std::sqrt(std::max(0.0, eig.eigenvalues()(2 - k))) / kDeg;
    d.axes_B.col(k) = eig.eigenvectors().col(2 - k);
  }
  // Pairs.
  std::size_t pairs = 0, informative = 0, half_turn = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    for (std::size_t j = i + 1; j < q.size(); ++j) {
      const double a = RotationAngleBetween(q[i], q[j]) / kDeg;
      d.max_pair_deg = std::max(d.max_pair_deg, a);
      ++pairs;
      informative += a >= options.min_pair_deg && a <= 180 - options.min_pair_deg;
      half_turn += a > 180 - options.min_pair_deg;
    }
  }
  if (pairs > 0) {
    d.informative_pair_fraction = static_cast<double>(informative) / static_cast<double>(pairs);
    d.near_half_turn_pair_fraction = static_cast<double>(half_turn) / static_cast<double>(pairs);
  }
  char buf[512];
  if (d.spread_deg(0) < options.min_rotation_spread_deg) {
    std::snprintf(buf, sizeof buf,
                  "too little rotation: the views turn the platform relative to the drone by %.1f deg rms "
                  "(at least %.1f needed); add views with the drone turned about its joint and the platform "
                  "tilted, +-15 degrees or more about two different axes",
                  d.spread_deg(0), options.min_rotation_spread_deg);
    d.problems.emplace_back(buf);
  } else if (d.spread_deg(1) < options.min_second_axis_spread_deg) {
    std::snprintf(buf, sizeof buf,
                  "near-parallel rotation axes: the views turn about one axis, %s, by %.1f deg rms and about "
                  "any other by %.1f (at least %.1f needed); add views turned about %s and %s",
                  AxisText(d.axes_B.col(0)).c_str(), d.spread_deg(0), d.spread_deg(1),
                  options.min_second_axis_spread_deg, AxisText(d.axes_B.col(1)).c_str(),
                  AxisText(d.axes_B.col(2)).c_str());
    d.problems.emplace_back(buf);
  } else if (d.spread_deg(2) < options.min_second_axis_spread_deg) {
    std::snprintf(buf, sizeof buf,
                  "weak third rotation axis: %.1f deg rms about %s; views turned about it would tighten "
                  "the result",
                  d.spread_deg(2), AxisText(d.axes_B.col(2)).c_str());
    d.warnings.emplace_back(buf);
  }
  if (pairs > 0 && d.informative_pair_fraction < options.min_informative_pair_fraction) {
    std::snprintf(buf, sizeof buf,
                  "%.0f %% of view pairs are near-zero (< %.1f deg) or near-180 degree relative motions (at "
                  "most %.0f %% allowed); add views at intermediate turns (10-90 degrees from the others)",
                  100 * (1 - d.informative_pair_fraction), options.min_pair_deg,
                  100 * (1 - options.min_informative_pair_fraction));
    d.problems.emplace_back(buf);
  }
  if (d.near_half_turn_pair_fraction > 0.1) {
    std::snprintf(buf, sizeof buf,
                  "%.0f %% of view pairs are near-180 degree relative motions, whose axes are ill-defined",
                  100 * d.near_half_turn_pair_fraction);
    d.warnings.emplace_back(buf);
  }
  return d;
}

namespace {

// One line per transform (X_BC, then the target's) from its covariance.
std::vector<std::string> Advice(const Matrix6d& covariance_BC, const char* target_name,
                                const Matrix6d& covariance_target, int views, const MotionDiagnostics& motions,
                                double target_position_m, double target_rotation_deg) {
  std::vector<std::string> out;
  const std::pair<const char*, const Matrix6d*> items[] = {{"X_BC", &covariance_BC}, {target_name, &covariance_target}};
  for (const auto& [name, cov] : items) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ep(cov->topLeftCorner<3, 3>());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> er(cov->bottomRightCorner<3, 3>());
    const double sp = std::sqrt(std::max(0.0, ep.eigenvalues()(2)));
    const double sr = std::sqrt(std::max(0.0, er.eigenvalues()(2)));
    const char* frame = name[3] == 'C' ? "B" : "P";
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%s: 1-sigma %.2f mm (along [%.2f, %.2f, %.2f] in %s), %.3f deg (about [%.2f, %.2f, %.2f])", name,
                  1e3 * sp, ep.eigenvectors()(0, 2), ep.eigenvectors()(1, 2), ep.eigenvectors()(2, 2), frame, sr / kDeg,
                  er.eigenvectors()(0, 2), er.eigenvectors()(1, 2), er.eigenvectors()(2, 2));
    std::string line = buf;
    const double ratio = std::max(sp / target_position_m, sr / (target_rotation_deg * kDeg));
    if (ratio <= 1.0) {
      std::snprintf(buf, sizeof buf, ": within the target (%.1f mm, %.2f deg)", 1e3 * target_position_m,
                    target_rotation_deg);
      line += buf;
    } else {
      const int needed = static_cast<int>(std::ceil(views * ratio * ratio));
      std::snprintf(buf, sizeof buf,
                    ": above the target (%.1f mm, %.2f deg); about %d views of the same kind would reach it (the "
                    "sigma falls as 1/sqrt(views)), or wider turns",
                    1e3 * target_position_m, target_rotation_deg, needed);
      line += buf;
      if (motions.spread_deg(2) < 0.5 * motions.spread_deg(0)) {
        std::snprintf(buf, sizeof buf, ", above all about [%.2f, %.2f, %.2f] in B (%.1f deg rms against %.1f)",
                      motions.axes_B(0, 2), motions.axes_B(1, 2), motions.axes_B(2, 2), motions.spread_deg(2),
                      motions.spread_deg(0));
        line += buf;
      }
    }
    out.push_back(line);
  }
  return out;
}

}  // namespace

std::vector<std::string> HandEyeAdvice(const HandEyeResult& r, double target_position_m, double target_rotation_deg) {
  return Advice(r.refined.covariance_BC, "X_PM", r.refined.covariance_PM, r.views, r.motions, target_position_m,
                target_rotation_deg);
}

std::vector<std::string> HandEyeAdvice(const TargetHandEyeResult& r, double target_position_m,
                                       double target_rotation_deg) {
  return Advice(r.refined.covariance_BC, "X_PT", r.refined.covariance_PT, r.views, r.motions, target_position_m,
                target_rotation_deg);
}

vision::MarkerCorners ProjectMarkerCorners(const vision::CameraModel& camera, double marker_size,
                                           const HandEyeView& view, const Pose& X_BC, const Pose& X_PM) {
  const Pose X_CM = Compose(Compose(Inverse(X_BC), Compose(Inverse(view.X_WB), view.X_WP)), X_PM);
  const std::array<Eigen::Vector3d, 4> p_M = vision::MarkerCornersInM(marker_size);
  vision::MarkerCorners out = vision::ZeroCorners();
  for (int j = 0; j < 4; ++j) {
    const auto px = camera.Project(X_CM * p_M[static_cast<std::size_t>(j)]);
    out[j] = px ? *px : Eigen::Vector2d::Constant(std::nan(""));
  }
  return out;
}

namespace {

cv::Mat ToCvT(const Pose& X, bool rotation) {
  return rotation ? vision::ToCv(Eigen::Matrix3d(X.linear())) : vision::ToCv(Eigen::Vector3d(X.translation()));
}

// Shah's closed form on the views' target poses, the motions checked first.
HandEyeResult SolveFromPoses(const vision::CameraModel& camera, std::span<const TargetView> views,
                             const std::vector<std::size_t>& used, const std::vector<Pose>& X_CT,
                             const HandEyeOptions& options) {
  HandEyeResult result;
  result.views = static_cast<int>(used.size());
  result.used = used;
  std::vector<Pose> X_BP;
  for (std::size_t k : used) X_BP.push_back(Compose(Inverse(views[k].X_WB), views[k].X_WP));
  result.motions = AnalyzeHandEyeMotions(X_BP, options);
  if (result.motions.Degenerate() && !options.allow_degenerate) throw DegenerateMotionError(result.motions);
  // OpenCV's AX = ZB: cTw wTb = cTg gTb with w = T, b = P, g = B (cTw = X_CT,
  // gTb = X_BP): it returns wTb = X_TP and cTg = X_CB.
  std::vector<cv::Mat> R_CT, t_CT, R_BP, t_BP;
  for (std::size_t i = 0; i < used.size(); ++i) {
    R_CT.push_back(ToCvT(X_CT[i], true));
    t_CT.push_back(ToCvT(X_CT[i], false));
    R_BP.push_back(ToCvT(X_BP[i], true));
    t_BP.push_back(ToCvT(X_BP[i], false));
  }
  cv::Mat R_TP, t_TP, R_CB, t_CB;
  cv::calibrateRobotWorldHandEye(R_CT, t_CT, R_BP, t_BP, R_TP, t_TP, R_CB, t_CB, cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH);
  result.closed_form.X_PM = Inverse(vision::PoseFromCv(R_TP, t_TP));
  result.closed_form.X_BC = Inverse(vision::PoseFromCv(R_CB, t_CB));
  result.closed_form.reprojection_rms_px =
      ReprojectionRms(camera, views, used, result.closed_form.X_BC, result.closed_form.X_PM);
  Refine(camera, views, used, options, nullptr, result);
  return result;
}

void RequireViews(std::size_t used, std::size_t total, const char* what) {
  if (used < 3) {
    throw InsufficientData(std::string("hand-eye calibration needs at least 3 views with a trusted ") + what +
                           " pose, got " + std::to_string(used) + " of " + std::to_string(total));
  }
}

}  // namespace

HandEyeResult CalibrateHandEye(const vision::CameraModel& camera, double marker_size,
                               std::span<const HandEyeView> views, const HandEyeOptions& options) {
  const std::array<Eigen::Vector3d, 4> corners_M = vision::MarkerCornersInM(marker_size);
  std::vector<TargetView> targets;
  std::vector<std::size_t> used;
  std::vector<Pose> X_CM;
  for (std::size_t k = 0; k < views.size(); ++k) {
    targets.push_back(ToTarget(views[k], corners_M));
    const vision::MarkerPoseResult pose = vision::EstimateMarkerPose(camera, views[k].corners, marker_size);
    if (!pose.Trusted()) continue;
    used.push_back(k);
    X_CM.push_back(pose.X_CM);
  }
  RequireViews(used.size(), views.size(), "marker");
  return SolveFromPoses(camera, targets, used, X_CM, options);
}

namespace {

// The solver's marker M is any target T: the same numbers under T's names.
TargetHandEyeSolution AsTarget(const HandEyeSolution& s) {
  TargetHandEyeSolution t;
  t.X_BC = s.X_BC;
  t.X_PT = s.X_PM;
  t.covariance_BC = s.covariance_BC;
  t.covariance_PT = s.covariance_PM;
  t.reprojection_rms_px = s.reprojection_rms_px;
  return t;
}

}  // namespace

TargetHandEyeResult CalibrateHandEyeTarget(const vision::CameraModel& camera, std::span<const TargetView> views,
                                           const HandEyeOptions& options) {
  std::vector<std::size_t> used;
  std::vector<Pose> X_CT;
  for (std::size_t k = 0; k < views.size(); ++k) {
    const std::optional<vision::TargetPose> pose =
        vision::SolvePlanarTargetPose(camera, views[k].points_T, views[k].pixels);
    if (!pose || pose->rms_px > 2.0) continue;
    used.push_back(k);
    X_CT.push_back(pose->X_CT);
  }
  RequireViews(used.size(), views.size(), "target");
  const HandEyeResult r = SolveFromPoses(camera, views, used, X_CT, options);
  TargetHandEyeResult t;
  t.closed_form = AsTarget(r.closed_form);
  t.refined = AsTarget(r.refined);
  t.views = r.views;
  t.used = r.used;
  t.converged = r.converged;
  t.motions = r.motions;
  t.time_offset_s = r.time_offset_s;
  t.time_offset_sd_s = r.time_offset_sd_s;
  return t;
}

HandEyeResult CalibrateMarkerWithKnownCamera(const vision::CameraModel& camera, double marker_size,
                                             std::span<const HandEyeView> views, const Pose& X_BC,
                                             const Matrix6d& covariance_BC, const HandEyeOptions& options) {
  const std::array<Eigen::Vector3d, 4> corners_M = vision::MarkerCornersInM(marker_size);
  std::vector<TargetView> targets;
  std::vector<std::size_t> used;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector4d q = Eigen::Vector4d::Zero();
  Eigen::Quaterniond first = Eigen::Quaterniond::Identity();
  for (std::size_t k = 0; k < views.size(); ++k) {
    targets.push_back(ToTarget(views[k], corners_M));
    const vision::MarkerPoseResult pose = vision::EstimateMarkerPose(camera, views[k].corners, marker_size);
    if (!pose.Trusted()) continue;
    // The start: X_PM = X_PB X_BC X_CM, averaged (quaternions sign-aligned).
    const Pose X = Compose(Compose(Compose(Inverse(views[k].X_WP), views[k].X_WB), X_BC), pose.X_CM);
    Eigen::Quaterniond qk(X.linear());
    if (used.empty()) first = qk;
    if (qk.dot(first) < 0) qk.coeffs() *= -1;
    q += qk.coeffs();
    p += X.translation();
    used.push_back(k);
  }
  if (used.empty()) throw InsufficientData("no view with a trusted marker pose");
  HandEyeResult result;
  result.views = static_cast<int>(used.size());
  result.used = used;
  {
    std::vector<Pose> X_BP;  // for the report only: X_BC is not solved for, no diversity is required
    for (std::size_t k : used) X_BP.push_back(Compose(Inverse(views[k].X_WB), views[k].X_WP));
    result.motions = AnalyzeHandEyeMotions(X_BP, options);
  }
  Eigen::Quaterniond mean;
  mean.coeffs() = q.normalized();
  result.closed_form.X_BC = X_BC;
  result.closed_form.X_PM = PoseFromPositionQuaternion(p / static_cast<double>(used.size()), mean);
  result.closed_form.reprojection_rms_px =
      ReprojectionRms(camera, targets, used, result.closed_form.X_BC, result.closed_form.X_PM);
  Refine(camera, targets, used, options, &covariance_BC, result);
  return result;
}

}  // namespace fpr::calib
