// The onboard relative-pose filter of one quadrotor (paper section 3.2): its
// gyro propagates X_PB, the vision measurement corrects it.
//
// Two forms behind one interface, chosen by `RelativePoseFilterConfig::form`:
//   - kPaper: the additive 7-state EKF of eq. 16-21, x = [p_PB, q_PB],
//     propagated by the first-order quaternion step of eq. 18-20 (with the
//     paper's hypotheses: p_PB constant, the platform not rotating), z = x
//     (eq. 21). The measured quaternion is taken on the state's hemisphere and
//     the quaternion is normalized after each step (eq. 16 asks for a unit
//     quaternion; the additive update does not keep one).
//   - kErrorState (default): an error-state filter on [dp (P), dtheta (B),
//     gyro bias, dv (P)] (bias and velocity optional), the rotation propagated
//     by the exact exponential and corrected on the tangent space. Where the
//     paper holds p_PB constant between measurements, this form can carry its
//     rate v_PB_P (constant-velocity model): the leg angle drifts smoothly.
// Both keep a short history, so that a camera frame, stamped at its exposure
// and delivered after later gyro samples, is applied at its own time and the
// gyro re-applied after it. Measurements are gated by the paper's rule (10 cm,
// 10 degrees from the prediction) and by the Mahalanobis distance of the
// innovation; after `lost_after_s` without an accepted one the filter is
// `kLost` (prediction only, covariance growing) and re-acquires by itself on
// two consecutive measurements that agree with each other.
//
// Time comes in as stamps; nothing here reads a clock. No allocation after
// construction.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>

#include "fpr/common/pose.h"
#include "fpr/common/time.h"
#include "fpr/estimation/relative_pose_measurement.h"
#include "fpr/model/robot_description.h"

namespace fpr::estimation {

enum class FilterForm { kPaper, kErrorState };
enum class FilterStatus { kUninitialized, kTracking, kLost };
const char* ToString(FilterStatus status);
const char* ToString(FilterForm form);

struct RelativePoseFilterConfig {
  FilterForm form = FilterForm::kErrorState;
  bool estimate_gyro_bias = true;  // error-state form only
  // Error-state form with `leg_joint` set: estimate v_PB_P and propagate
  // p_PB with it, the acceleration noise along the tangent of B's circle
  // about the joint. With the random walk of the paper's constant-p model
  // alone, the error-state form's position RMSE on paper-like flights was
  // 3-10 % above the paper form's; with this model, 35-70 % below it.
  // Without the joint the model stays constant-p: an isotropic
  // constant-velocity model was measured too, and it trades the error along
  // the leg's axis (1.4x the paper form's) for the one in the leg's plane
  // (0.4x).
  bool estimate_velocity = true;
  // Process noise, as continuous-time densities.
  double position_random_walk = 0.02;  // m / sqrt(s): p_PB drifts with the leg angle (paper: "slow")
  double rotation_random_walk = 0.02;  // rad / sqrt(s): gyro noise, unmodelled rotation
  // With the velocity state: white acceleration of p_PB along the leg's
  // circle (m / s^2 / sqrt(s); 0.1 m/s^2 held for 1 s), and the position
  // random walk above is replaced by the second one (leg flex, joint play).
  double velocity_random_walk = 0.2;
  double velocity_position_random_walk = 0.0002;  // m / sqrt(s)
  double initial_velocity_sigma = 0.05;           // m / s
  // The quadrotor's leg joint (centre A_i and unit axis y_Li in P), when
  // known: B moves on a circle about the axis (the leg is rigid).
  std::optional<model::JointDescription> leg_joint;
  // The bias state sees w_WB_B - w_PB_B: the gyro's bias and also the
  // platform's own rotation, which the paper's hypothesis neglects. A walk
  // fast enough to follow the platform (0.03) cut the rotation RMSE of a
  // 20 s paper-like flight from 0.29 / 0.19 / 0.13 to 0.18 / 0.10 / 0.07
  // degrees (roll / pitch / yaw of X_PB) against a gyro-only value of 5e-4;
  // without platform rotation the gyro-only value is the better one.
  double gyro_bias_random_walk = 0.03;    // rad / s / sqrt(s)
  double initial_gyro_bias_sigma = 0.05;  // rad / s
  // Floor added to every vision covariance (calibration and model errors the
  // corner noise does not see).
  double measurement_position_sigma = 0.003;  // m
  double measurement_rotation_sigma = 0.005;  // rad
  // Gates: the paper's rule, and chi^2 with 6 degrees of freedom (99.9 %: 22.46).
  double outlier_position_m = 0.10;
  double outlier_rotation_rad = 0.17453292519943295;  // 10 degrees
  double gate_chi2 = 22.46;
  // A measurement this much older than the newest gyro sample is dropped;
  // the history holds at least that long.
  double max_measurement_age_s = 0.3;
  double lost_after_s = 0.5;
  // Inputs beyond these are rejected as absurd.
  double max_gyro_rad_s = 35.0;
  double max_distance_m = 10.0;
};

struct FilterCounters {
  std::int64_t gyro_samples = 0;
  std::int64_t measurements = 0;  // offered
  std::int64_t accepted = 0;
  std::int64_t rejected_outliers = 0;     // the paper's 10 cm / 10 degree rule
  std::int64_t rejected_gate = 0;         // Mahalanobis gate
  std::int64_t rejected_invalid = 0;      // NaN, Inf, absurd values (gyro or vision)
  std::int64_t dropped_out_of_order = 0;  // older than the last applied measurement, or gyro going back
  std::int64_t dropped_too_old = 0;       // beyond the history
  std::int64_t reacquisitions = 0;
};

enum class MeasurementOutcome {
  kAccepted,
  kInitialized,
  kReacquired,
  kRejectedOutlier,
  kRejectedGate,
  kRejectedInvalid,
  kDroppedOutOfOrder,
  kDroppedTooOld,
  kPendingReacquisition,  // lost: held as a candidate until a second one agrees
};

struct FilterEstimate {
  TimeNs t_ns = 0;
  FilterStatus status = FilterStatus::kUninitialized;
  Pose X_PB = Pose::Identity();
  Matrix6d covariance = Matrix6d::Identity();  // [dp (P), dtheta (B)]
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_PB_P = Eigen::Vector3d::Zero();  // zero unless estimated
};

// The error-state form's motion model and its Jacobians, named J_out_in
// (manif), on the error dx = [dp (P), dtheta (B), dbias, dv (P)] with the
// state injected as p + dp, R exp(dtheta), b + dbias, v + dv. Each is
// checked against finite differences of the model it linearizes
// (relative_pose_filter_test).
//
// One gyro interval dt at the rate w with the bias b: R1 = R0 exp((w - b) dt)
// and, with the leg joint known, B turns on its circle about the joint's axis
// a at the leg rate that v gives, omega = a . (r x v) / |r_perp|^2 with
// r = p - p_PA: p1 = p_PA + Q r, v1 = Q v, Q = exp(omega dt a). A rigid leg
// moves B on that circle, and its velocity turns with it: a velocity held
// constant in P (a straight line) leaves the circle, and the filter, which
// can only move v along the tangent, then carries a radial bias that grows
// with the leg's travel. Without the joint: p1 = p0 + v0 dt.
struct ErrorStateTransition {
  Eigen::Matrix3d J_dp1_dp0 = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d J_dp1_dv0 = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d J_dv1_dp0 = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d J_dv1_dv0 = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d J_dtheta1_dtheta0 = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d J_dtheta1_dbias0 = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 12, 12> Dense() const;  // for tests; the filter applies the blocks
};
// Advances p, q and v over dt (b is constant) and returns J_dx1_dx0 at the
// values before the step. `joint` null: the straight line.
ErrorStateTransition ErrorStateMotion(Eigen::Vector3d& p_PB, Eigen::Quaterniond& q_PB, Eigen::Vector3d& v_PB_P,
                                      const Eigen::Vector3d& bias, const Eigen::Vector3d& w_WB_B, double dt,
                                      const model::JointDescription* joint);

// The vision residual r = [p_m - p (P), log(R^T R_m) (B)] of a measured X_PB
// against the state (p, R), and J_r_dx (6 x 6 on [dp, dtheta]; the bias and
// velocity do not enter): [-I, 0; 0, -J_l^-1(r_theta)]. The update uses
// H = -J_r_dx, which is the identity only at r = 0.
Eigen::Matrix<double, 6, 1> VisionResidual(const Pose& X_PB_measured, const Eigen::Vector3d& p_PB,
                                           const Eigen::Quaterniond& q_PB);
Matrix6d VisionResidualJacobian(const Eigen::Matrix<double, 6, 1>& r);

// The paper form's transition (eq. 19): J_q1_q0 = I + Omega(w) Ts, the
// Jacobian of eq. 18's step before normalization.
Eigen::Matrix4d PaperTransition(const Eigen::Vector3d& w, double dt);

class RelativePoseFilter {
 public:
  explicit RelativePoseFilter(const RelativePoseFilterConfig& config = {});

  // Gyro sample w_WB_B at t_ns (250 Hz in flight). Samples must increase in
  // time; NaN/Inf/absurd ones and ones going back are counted and ignored.
  void AddGyro(TimeNs t_ns, const Eigen::Vector3d& w_WB_B);

  // A relative-pose measurement (RelativePoseFromMarker) stamped at its
  // exposure time. Applied at that time when it lies within the history.
  MeasurementOutcome AddMeasurement(TimeNs t_ns, const RelativePose& measurement);

  // The estimate at t_ns (normally "now", the newest gyro time or a little
  // after: the last rate is held for the extrapolation).
  FilterEstimate Estimate(TimeNs t_ns) const;

  // The prediction of X_PB at a past or present t_ns (a frame's exposure,
  // delivered late): the state before t_ns in the history, moved to t_ns by
  // the gyro. nullopt before initialization or beyond the history. Also
  // while lost: the gyro's rotation stays good long after the position has
  // drifted, which is what the planar-ambiguity choice needs.
  std::optional<Pose> PredictionAt(TimeNs t_ns) const;

  FilterStatus Status(TimeNs t_ns) const;
  const FilterCounters& counters() const { return counters_; }
  // The normalized innovation squared r^T S^-1 r (6 degrees of freedom) of
  // the last measurement that reached the update (accepted, or rejected by
  // the gate), for consistency checks; NaN before any.
  double last_nis() const { return last_nis_; }
  // The estimate at the stamp of the last measurement applied (accepted,
  // initializing or re-acquiring), right after it: the filter's own answer
  // at its input's time, to compare with that input.
  const FilterEstimate& last_posterior() const { return last_posterior_; }
  const RelativePoseFilterConfig& config() const { return config_; }

  // Internal state, public for the history buffer and tests.
  struct State {
    TimeNs t_ns = 0;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();            // p_PB
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // q_PB
    Eigen::Vector3d bias = Eigen::Vector3d::Zero();
    Eigen::Vector3d v = Eigen::Vector3d::Zero();  // v_PB_P
    // kPaper: the 7x7 covariance of [p, q] in the top-left corner;
    // kErrorState: of [dp, dtheta, dbias, dv] (unused blocks stay zero).
    Eigen::Matrix<double, 12, 12> P = Eigen::Matrix<double, 12, 12>::Identity();
  };

 private:
  struct GyroRecord {
    TimeNs t_ns = 0;
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    State after;  // the state at t_ns, this sample applied
  };
  static constexpr int kHistory = 256;  // > 1 s at 250 Hz

  void Predict(State& s, const Eigen::Vector3d& w, TimeNs t_to) const;
  // False: rejected (counted by the caller from `outcome`).
  bool Update(State& s, const RelativePose& m, MeasurementOutcome& outcome);
  void ResetTo(State& s, TimeNs t_ns, const RelativePose& m) const;
  // The measurement's covariance with the configured floor added.
  Matrix6d MeasurementCovariance(const RelativePose& m) const;
  Matrix6d Covariance6(const State& s) const;
  FilterEstimate EstimateOf(const State& s, TimeNs t_ns, FilterStatus status) const;
  // The state just before t_ns (newest if none is newer), how many gyro
  // records follow it, and the rate held up to t_ns. False beyond the history.
  bool StateBefore(TimeNs t_ns, State& s, int& newer, Eigen::Vector3d& w_at) const;
  const GyroRecord& Record(int age) const;  // 0 = newest
  GyroRecord& Record(int age);

  RelativePoseFilterConfig config_;
  bool velocity_ = false;  // the velocity state is in use
  FilterCounters counters_;
  State state_;  // at the newest of: last gyro sample, last measurement
  bool initialized_ = false;
  std::array<GyroRecord, kHistory> history_;
  int history_size_ = 0;
  int history_head_ = -1;  // index of the newest record
  TimeNs last_gyro_t_ = 0;
  Eigen::Vector3d last_gyro_ = Eigen::Vector3d::Zero();
  bool any_gyro_ = false;
  TimeNs last_accepted_t_ = 0;
  double last_nis_ = std::numeric_limits<double>::quiet_NaN();
  FilterEstimate last_posterior_;
  bool has_candidate_ = false;
  TimeNs candidate_t_ = 0;
  RelativePose candidate_;
};

}  // namespace fpr::estimation
