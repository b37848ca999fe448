// A small analytic stand-in for the IPT signal models, used only by the estimator tests so that
// the filter's maths can be checked without the physics library: a bell in r that is flat at the
// peak and reaches ~0 beyond 0.30 m, lower and wider as h grows, like Figures 3 and 5.
//   I_in(r, h)   = 0.20 A + 0.45 A * g(r, h)   (idle draw plus the reflected load)
//   V_Rout(r, h) = 45 V * g(r, h)
//   g(r, h)      = (0.2 / h)^2 * exp(-(r / w(h))^2),  w(h) = 0.10 m + 0.3 (h - 0.16 m)
#pragma once

#include <cmath>
#include <string>

#include "ipt/model/signal_model.hpp"

namespace ipt::estimator::testing {

class AnalyticModel : public model::SignalModel {
 public:
  explicit AnalyticModel(double gain = 1.0) : gain_(gain) {}
  static double bell(double r, double h) {
    const double w = 0.10 + 0.3 * (h - 0.16);
    const double a = (0.2 / h) * (0.2 / h);
    return a * std::exp(-(r / w) * (r / w));
  }
  double expected(model::SignalKind kind, double r, double h) const override {
    const double g = bell(r, h);
    return gain_ * (kind == model::SignalKind::kInputCurrent ? 0.20 + 0.45 * g : 45.0 * g);
  }
  void valid_distal_range(double& lo, double& hi) const override {
    lo = 0.10;
    hi = 0.40;
  }
  std::string name() const override { return "analytic"; }

 private:
  double gain_;
};

}  // namespace ipt::estimator::testing
