// Eq. 15 of the reference paper: z(r) = a0 + a1 cos(w r + b1) + a2 cos(2 w r + b2), fitted to one
// linear sweep (one distal plane), the fit frequency w included.
//
// Method (separable nonlinear least squares): for fixed w the model is linear in
// (a0, a1 cos b1, -a1 sin b1, a2 cos b2, -a2 sin b2), so w is chosen by a grid over
// [w_min, w_max] of the profiled sum of squares (QR solve per w), refined by golden-section
// search, and all six parameters are then polished by Levenberg-Marquardt with the analytic
// Jacobian. The grid makes the result independent of a starting guess.
#pragma once

#include <vector>

namespace ipt::physics {

struct FourierTerms {
  double a0{0.0};
  double a1{0.0};  // >= 0
  double b1{0.0};  // rad, in (-pi, pi]
  double a2{0.0};  // >= 0
  double b2{0.0};  // rad, in (-pi, pi]
  double w_rad_m{1.0};

  double operator()(double r_m) const;
};

struct FourierFitOptions {
  double w_min_rad_m{2.0};
  double w_max_rad_m{40.0};
  int w_grid{381};
  int lm_iterations{100};
};

struct FourierFitResult {
  FourierTerms terms;
  double rmse{0.0};  // over the fitted points, same unit as z
  int lm_iterations{0};
};

// r_m and z must have the same size >= 6. Throws std::invalid_argument otherwise.
FourierFitResult fit_fourier(const std::vector<double>& r_m, const std::vector<double>& z,
                             const FourierFitOptions& options = {});

}  // namespace ipt::physics
