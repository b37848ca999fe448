#include "ipt/physics/fourier_fit.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

namespace ipt::physics {

double FourierTerms::operator()(double r_m) const {
  return a0 + a1 * std::cos(w_rad_m * r_m + b1) + a2 * std::cos(2.0 * w_rad_m * r_m + b2);
}

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

Eigen::MatrixXd design(const Eigen::VectorXd& r, double w) {
  Eigen::MatrixXd x(r.size(), 5);
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    x(i, 0) = 1.0;
    x(i, 1) = std::cos(w * r[i]);
    x(i, 2) = std::sin(w * r[i]);
    x(i, 3) = std::cos(2.0 * w * r[i]);
    x(i, 4) = std::sin(2.0 * w * r[i]);
  }
  return x;
}

// Linear coefficients and residual sum of squares for a fixed w.
double profiled_sse(const Eigen::VectorXd& r, const Eigen::VectorXd& z, double w,
                    Eigen::Matrix<double, 5, 1>* coef) {
  const Eigen::MatrixXd x = design(r, w);
  const Eigen::Matrix<double, 5, 1> c = x.colPivHouseholderQr().solve(z);
  if (coef) *coef = c;
  return (x * c - z).squaredNorm();
}

Eigen::VectorXd residual(const Eigen::VectorXd& r, const Eigen::VectorXd& z, const Vec6& p) {
  Eigen::VectorXd f(r.size());
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    const double t = p[5] * r[i];
    f[i] = p[0] + p[1] * std::cos(t) + p[2] * std::sin(t) + p[3] * std::cos(2 * t) +
           p[4] * std::sin(2 * t) - z[i];
  }
  return f;
}

Eigen::MatrixXd jacobian(const Eigen::VectorXd& r, const Vec6& p) {
  Eigen::MatrixXd j(r.size(), 6);
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    const double t = p[5] * r[i];
    const double c1 = std::cos(t), s1 = std::sin(t), c2 = std::cos(2 * t), s2 = std::sin(2 * t);
    j(i, 0) = 1.0;
    j(i, 1) = c1;
    j(i, 2) = s1;
    j(i, 3) = c2;
    j(i, 4) = s2;
    j(i, 5) = r[i] * (-p[1] * s1 + p[2] * c1) + 2.0 * r[i] * (-p[3] * s2 + p[4] * c2);
  }
  return j;
}

}  // namespace

FourierFitResult fit_fourier(const std::vector<double>& r_m, const std::vector<double>& z_in,
                             const FourierFitOptions& opt) {
  if (r_m.size() != z_in.size()) throw std::invalid_argument("fit_fourier: r and z differ in size");
  if (r_m.size() < 6) throw std::invalid_argument("fit_fourier: need at least 6 points");
  if (!(opt.w_max_rad_m > opt.w_min_rad_m) || opt.w_min_rad_m <= 0.0 || opt.w_grid < 3) {
    throw std::invalid_argument("fit_fourier: bad w search range");
  }
  const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(r_m.data(), r_m.size());
  const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(z_in.data(), z_in.size());

  // 1. Grid over w of the profiled sum of squares.
  const double dw = (opt.w_max_rad_m - opt.w_min_rad_m) / (opt.w_grid - 1);
  int best = 0;
  double best_sse = profiled_sse(r, z, opt.w_min_rad_m, nullptr);
  for (int k = 1; k < opt.w_grid; ++k) {
    const double sse = profiled_sse(r, z, opt.w_min_rad_m + dw * k, nullptr);
    if (sse < best_sse) {
      best_sse = sse;
      best = k;
    }
  }
  // 2. Golden section between the neighbours of the best node.
  double lo = opt.w_min_rad_m + dw * std::max(0, best - 1);
  double hi = opt.w_min_rad_m + dw * std::min(opt.w_grid - 1, best + 1);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
  double fa = profiled_sse(r, z, a, nullptr), fb = profiled_sse(r, z, b, nullptr);
  for (int it = 0; it < 60 && hi - lo > 1e-9; ++it) {
    if (fa < fb) {
      hi = b; b = a; fb = fa; a = hi - g * (hi - lo); fa = profiled_sse(r, z, a, nullptr);
    } else {
      lo = a; a = b; fa = fb; b = lo + g * (hi - lo); fb = profiled_sse(r, z, b, nullptr);
    }
  }
  const double w0 = 0.5 * (lo + hi);
  Eigen::Matrix<double, 5, 1> c;
  profiled_sse(r, z, w0, &c);
  Vec6 p;
  p << c[0], c[1], c[2], c[3], c[4], w0;

  // 3. Levenberg-Marquardt polish of all six parameters.
  double lambda = 1e-3;
  Eigen::VectorXd f = residual(r, z, p);
  double cost = f.squaredNorm();
  int it = 0;
  for (; it < opt.lm_iterations; ++it) {
    const Eigen::MatrixXd jm = jacobian(r, p);
    const Eigen::Matrix<double, 6, 6> jtj = jm.transpose() * jm;
    const Vec6 jtf = jm.transpose() * f;
    bool improved = false;
    for (int tries = 0; tries < 20; ++tries) {
      Eigen::Matrix<double, 6, 6> a_mat = jtj;
      for (int d = 0; d < 6; ++d) a_mat(d, d) += lambda * std::max(jtj(d, d), 1e-12);
      const Vec6 step = a_mat.ldlt().solve(-jtf);
      const Vec6 trial = p + step;
      if (!(trial[5] > 0.0)) {
        lambda *= 10.0;
        continue;
      }
      const Eigen::VectorXd ft = residual(r, z, trial);
      const double ct = ft.squaredNorm();
      if (ct < cost) {
        const double rel = (cost - ct) / std::max(cost, 1e-300);
        p = trial;
        f = ft;
        cost = ct;
        lambda = std::max(lambda * 0.3, 1e-12);
        improved = true;
        if (rel < 1e-12) it = opt.lm_iterations;  // converged
        break;
      }
      lambda *= 10.0;
    }
    if (!improved) break;
  }

  FourierFitResult out;
  out.terms.a0 = p[0];
  out.terms.a1 = std::hypot(p[1], p[2]);
  out.terms.b1 = std::atan2(-p[2], p[1]);
  out.terms.a2 = std::hypot(p[3], p[4]);
  out.terms.b2 = std::atan2(-p[4], p[3]);
  out.terms.w_rad_m = p[5];
  out.rmse = std::sqrt(cost / static_cast<double>(r.size()));
  out.lm_iterations = std::min(it, opt.lm_iterations);
  return out;
}

}  // namespace ipt::physics
