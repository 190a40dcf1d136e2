// Kinematics and dynamics of a flying parallel robot with n >= 3 legs
// (paper section 2.1, eq. 1-8). Frames and notation: docs/frames.md; the
// derivation and its checks: docs/model.md.
//
// Generalized coordinates and velocity (docs/model.md):
//   q  = [p_WP (3), q_WP as qw qx qy qz (4), theta_1..n]        size 7 + n
//   nu = [v_WP_W (3), w_WP_P (3), thetadot_1..n]               size 6 + n
// v_WP_W is the platform centre of mass's velocity in W; w_WP_P the platform's
// angular velocity expressed in P. q_WP need not be exactly unit: it is
// normalized on use.
//
// RobotModel is const after construction; ModelWorkspace holds every buffer a
// computation needs (Pinocchio's Model / Data split), so that no function here
// allocates once the workspace exists. Nothing here reads a clock or a file.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <vector>

#include "fpr/common/pose.h"
#include "fpr/model/robot_description.h"

namespace fpr::model {

class RobotModel;

// Outcome of the forward kinematic model (eq. 6).
struct FkmResult {
  enum class Status { kOk, kSingular };
  Status status = Status::kOk;
  double sigma_min = 0.0;  // smallest singular value of J (the singularity margin)
  bool ok() const { return status == Status::kOk; }
};

// Preallocated buffers for one RobotModel. Results of the last call live here.
class ModelWorkspace {
 public:
  explicit ModelWorkspace(const RobotModel& model);

  Eigen::VectorXd p_WB;  // 3n: quadrotor centres B_i in W, stacked (eq. 3)
  Eigen::MatrixXd J;     // 3n x (6+n): v_WB = J nu (eq. 4)
  Eigen::MatrixXd M;     // (6+n) x (6+n) inertia matrix (eq. 7)
  Eigen::MatrixXd C;     // (6+n) x (6+n) Coriolis matrix, Mdot - 2C skew-symmetric
  Eigen::VectorXd g;     // 6+n gravity vector

  // Internals of ComputeFkm; sized once here.
  Eigen::MatrixXd JtJ;
  Eigen::Tridiagonalization<Eigen::MatrixXd> tridiagonal;
  Eigen::VectorXd tri_diagonal;      // contiguous copies: Eigen's diagonal views
  Eigen::VectorXd tri_sub_diagonal;  // are strided, and a Ref of them would copy
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd Jtv;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd;  // only below the margin
  Eigen::VectorXd utv;
};

class RobotModel {
 public:
  explicit RobotModel(RobotDescription description);

  const RobotDescription& description() const { return description_; }
  int num_legs() const { return n_; }
  int nq() const { return 7 + n_; }
  int nv() const { return 6 + n_; }

  // Eq. (2)-(3): p_B_i = p_P + R_WP (p_PAi + l * x_Li(theta_i)) for every leg,
  // into ws.p_WB.
  void ComputeIgm(const Eigen::Ref<const Eigen::VectorXd>& q, ModelWorkspace& ws) const;

  // Eq. (2)-(4): ws.p_WB and the analytic Jacobian ws.J with v_WB = J(q) nu.
  void ComputeKinematics(const Eigen::Ref<const Eigen::VectorXd>& q, ModelWorkspace& ws) const;

  // Eq. (6): nu = J^+ v_WB from the stacked quadrotor velocities in W (3n), using
  // ws.J from the last ComputeKinematics. Reports J's smallest singular value;
  // below description().singularity_margin the result is kSingular and nu holds
  // the truncated-SVD solution (directions with sigma below the margin dropped).
  // Above the margin J has full column rank and J^+ = (J^T J)^-1 J^T, solved by
  // Cholesky; sigma_min comes from the smallest eigenvalue of J^T J alone
  // (docs/model.md: a full SVD costs ten times more).
  FkmResult ComputeFkm(const Eigen::Ref<const Eigen::VectorXd>& v_WB, ModelWorkspace& ws,
                       Eigen::Ref<Eigen::VectorXd> nu) const;

  // Eq. (7): ws.M = M(q), ws.C = C(q, nu), ws.g = g(q), so that
  // M nudot + C nu + g = tau + tau_e. Built by spatial algebra over the platform,
  // the legs and the quadrotor point masses; C is the Christoffel-consistent
  // factorization of Echeandia and Wensing (2021).
  void ComputeDynamics(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& nu,
                       ModelWorkspace& ws) const;

  // Eq. (8): tau = J^T f, with f the stacked thrust forces in W (3n).
  static void ActuationWrench(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& f,
                              Eigen::Ref<Eigen::VectorXd> tau);

  // R_PL_i(theta): columns are leg i's x (along the leg), y (the axis) and z, in P.
  Eigen::Matrix3d LegRotation(int leg, double theta) const;
  // X_WL_i at configuration q.
  Pose LegPose(const Eigen::Ref<const Eigen::VectorXd>& q, int leg) const;

  // q at the nominal leg angles with the platform at X_WP.
  Eigen::VectorXd NominalConfiguration(const Pose& X_WP = Pose::Identity()) const;

  // q_out = q "+" nu * dt: positions and leg angles by Euler, the platform
  // rotation exactly on SO(3) (q_WP * exp(w_WP_P dt)). q_out may alias q.
  void Integrate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& nu, double dt,
                 Eigen::Ref<Eigen::VectorXd> q_out) const;

  // Kinetic energy 1/2 nu^T M nu with ws.M from the last ComputeDynamics.
  static double KineticEnergy(const Eigen::Ref<const Eigen::VectorXd>& nu, const ModelWorkspace& ws);

 private:
  struct Leg {
    Eigen::Vector3d p_PA;
    Eigen::Vector3d x0;  // leg direction at theta = 0
    Eigen::Vector3d y;   // revolute axis
    Eigen::Vector3d z0;  // x0 x y
  };

  RobotDescription description_;
  int n_ = 0;
  std::vector<Leg> legs_;
};

// Smallest eigenvalue of the symmetric tridiagonal matrix with this diagonal and
// sub-diagonal (size n and n - 1), by Sturm-sequence bisection to 1e-15 of its
// norm. Used by ComputeFkm for sigma_min; exposed for its test.
double SmallestEigenvalueOfTridiagonal(const Eigen::Ref<const Eigen::VectorXd>& diagonal,
                                       const Eigen::Ref<const Eigen::VectorXd>& sub_diagonal);

// Platform rotation of a configuration vector, normalized.
Eigen::Quaterniond PlatformQuaternion(const Eigen::Ref<const Eigen::VectorXd>& q);

}  // namespace fpr::model
