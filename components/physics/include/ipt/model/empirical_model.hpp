// The empirical misalignment model (Section 3.3 of the reference paper) behind the SignalModel
// seam: one eq. 15 Fourier fit per measured distal plane and signal, interpolated in h.
//
// Behaviour, stated once:
//  - within a plane: z(r) of eq. 15 for 0 <= r <= fit_lateral_max_m (0.30 m, the fitted range).
//  - beyond fit_lateral_max_m: the value at fit_lateral_max_m, held constant. The fit says nothing
//    there; holding its edge value keeps the model continuous, and at 0.30 m the coupling has
//    already collapsed to the far-field floor the sweeps measured (V_Rout ~ 0 behind the diodes,
//    I_in ~ the inverter's idle current), which is what the particle filter (r up to ~1.1 m) needs.
//    A Fourier series continued past its data would oscillate instead.
//  - results are clipped at 0: neither signal can be negative.
//  - between planes: cubic Hermite interpolation in h of the planes' values at r, slopes from
//    the neighbouring planes (Catmull-Rom; linear with only two planes), clipped at 0. A straight
//    line between planes misses the strong curvature near 16 cm (see the report's between-planes
//    table).
//  - outside [first plane, last plane]: the nearest plane's curve (no extrapolation);
//    valid_distal_range() reports that span.
// For speed, each plane's curve is tabulated at construction on a 0.5 mm grid and interpolated
// linearly (error < 1e-4 of the signal; fourier_value() gives the untabulated value).
//
// YAML file (save_yaml/load_yaml):
//   format: ipt-empirical-model/1
//   fit_lateral_max_m: 0.30
//   source: <free text: what it was fitted from>
//   planes:                     # by increasing distal_m, at least one
//     - distal_m: 0.16
//       repeats: 5
//       current: {a0: ..., a1: ..., b1: ..., a2: ..., b2: ..., w_rad_m: ..., rmse: ...}  # A, rad
//       voltage: {a0: ..., a1: ..., b1: ..., a2: ..., b2: ..., w_rad_m: ..., rmse: ...}  # V, rad
#pragma once

#include <string>
#include <vector>

#include "ipt/model/signal_model.hpp"
#include "ipt/physics/fourier_fit.hpp"
#include "ipt/physics/sweep.hpp"

namespace ipt::model {

struct EmpiricalPlane {
  double distal_m{0.0};
  int repeats{0};
  physics::FourierTerms current;  // A
  physics::FourierTerms voltage;  // V
  double current_rmse_a{0.0};     // fit residual on the averaged sweep
  double voltage_rmse_v{0.0};
};

class EmpiricalSignalModel : public SignalModel {
 public:
  static constexpr double kDefaultFitLateralMaxM = 0.30;

  // Planes are sorted by distal_m; throws std::invalid_argument if empty or two share a distal.
  explicit EmpiricalSignalModel(std::vector<EmpiricalPlane> planes,
                                double fit_lateral_max_m = kDefaultFitLateralMaxM,
                                std::string source = "");

  double expected(SignalKind kind, double lateral_m, double distal_m) const override;
  void valid_distal_range(double& lo_m, double& hi_m) const override;
  std::string name() const override;

  // Same rules as expected() but evaluating eq. 15 directly (no tabulation).
  double fourier_value(SignalKind kind, double lateral_m, double distal_m) const;

  const std::vector<EmpiricalPlane>& planes() const { return planes_; }
  double fit_lateral_max_m() const { return fit_lateral_max_m_; }
  const std::string& source() const { return source_; }

  // Throws std::runtime_error naming the file and the offending key.
  static EmpiricalSignalModel load_yaml(const std::string& path);
  void save_yaml(const std::string& path) const;

 private:
  template <typename PlaneFn>
  double blend(double lateral_m, double distal_m, PlaneFn fn) const;

  std::vector<EmpiricalPlane> planes_;
  std::vector<double> distal_;  // planes_[k].distal_m, for the search
  double fit_lateral_max_m_;
  std::string source_;
  double inv_step_{0.0};
  int samples_{0};
  std::vector<double> table_current_;  // per plane, samples_ values
  std::vector<double> table_voltage_;
};

// Averages the sweeps' repeats per plane and fits eq. 15 to I_in and V_Rout over
// 0 <= r <= fit_lateral_max_m. Throws std::invalid_argument if a plane has fewer than 6 points.
EmpiricalSignalModel fit_empirical_model(const std::vector<physics::SweepSample>& samples,
                                         double fit_lateral_max_m = EmpiricalSignalModel::kDefaultFitLateralMaxM,
                                         const std::string& source = "");

}  // namespace ipt::model
