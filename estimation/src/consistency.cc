#include "fpr/estimation/consistency.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <numbers>

namespace fpr::estimation {

namespace {

// The standard normal quantile, by Acklam's rational approximation refined
// with one Halley step (relative error below 1e-12).
double NormalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - 0.02425) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

// Wilson-Hilferty: chi2_p(k) ~ k (1 - 2 / (9k) + z_p sqrt(2 / (9k)))^3.
double ChiSquareQuantile(double p, double k) {
  const double h = 2.0 / (9.0 * k);
  return k * std::pow(1 - h + NormalQuantile(p) * std::sqrt(h), 3);
}

}  // namespace

double NormalizedErrorSquared(const Eigen::Matrix<double, 6, 1>& e, const Matrix6d& P) {
  const Eigen::LDLT<Matrix6d> ldlt(P);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || (ldlt.vectorD().array() <= 0).any()) {
    return std::numeric_limits<double>::infinity();
  }
  return e.dot(ldlt.solve(e));
}

ChiSquareBounds MeanChiSquareBounds(int dof, int samples, double confidence) {
  // The sum of N chi-square(dof) variables is chi-square(N dof).
  const double k = static_cast<double>(dof) * samples, tail = 0.5 * (1 - confidence);
  return {ChiSquareQuantile(tail, k) / samples, ChiSquareQuantile(1 - tail, k) / samples};
}

double BestTimeShift(const std::vector<TimeNs>& t, const std::vector<Eigen::Vector3d>& est,
                     const std::function<Eigen::Vector3d(TimeNs)>& truth, double max_shift_s, double resolution_s) {
  double best_tau = 0, best = std::numeric_limits<double>::infinity();
  const int steps = static_cast<int>(std::lround(max_shift_s / resolution_s));
  for (int s = -steps; s <= steps; ++s) {
    const double tau = s * resolution_s;
    const TimeNs shift = NsFromSeconds(tau);
    double sum = 0;
    for (std::size_t k = 0; k < t.size(); ++k) sum += (est[k] - truth(t[k] - shift)).squaredNorm();
    if (sum < best) {
      best = sum;
      best_tau = tau;
    }
  }
  return best_tau;
}

Eigen::Matrix<double, 6, 1> AxisErrors(const Pose& estimate, const Pose& truth) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = estimate.translation() - truth.translation();
  const Eigen::Vector3d a = RollPitchYawFromRotation(estimate.linear()), b = RollPitchYawFromRotation(truth.linear());
  for (int k = 0; k < 3; ++k) e(3 + k) = std::remainder(a(k) - b(k), 2 * std::numbers::pi);
  return e;
}

}  // namespace fpr::estimation
