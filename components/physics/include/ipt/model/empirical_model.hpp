// The empirical misalignment model (Section 3.3 of the reference paper) behind the SignalModel
// seam: one eq. 15 Fourier fit per measured distal plane and signal, interpolated in h.
//
// Behaviour, stated once:
//  - within a plane: z(r) of eq. 15 for 0 <= r <= fit_lateral_max_m (0.30 m, the fitted range).
//  - beyond fit_lateral_max_m, without a far field (old files): the value at fit_lateral_max_m,
//    held constant. A Fourier series continued past its data would oscillate instead.
//  - beyond fit_lateral_max_m, with a far field (the signal with no coupling: V_Rout 0 behind the
//    diodes, I_in the inverter's idle draw): a quadratic taper from the edge value to the floor,
//    z = floor + (edge - floor) (1 - (r - r_fit) / w)^2 for r - r_fit < w, the floor beyond. w is
//    set per plane and signal so that the slope at the edge matches the fit's slope over its last
//    centimetre (continuous value and slope), clamped to [kTaperMinM, kTaperMaxM]. At 0.30 m the
//    coupling has not yet collapsed (at 19.75 cm V_Rout is still ~2 V, I_in ~34 mA against 30 mA
//    idle); holding it would tell the particle filter (r up to ~1.1 m) that the far field still
//    carries the 0.30 m signal.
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
//   far_field: {current_a: ..., voltage_v: ...}   # optional; absent = hold the edge value
#pragma once

#include <optional>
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

// The signals with no coupling, far beyond the fit range.
struct FarField {
  double current_a{0.0};
  double voltage_v{0.0};
};

class EmpiricalSignalModel : public SignalModel {
 public:
  static constexpr double kDefaultFitLateralMaxM = 0.30;
  static constexpr double kTaperMinM = 0.01;
  static constexpr double kTaperMaxM = 0.10;

  // Planes are sorted by distal_m; throws std::invalid_argument if empty or two share a distal.
  explicit EmpiricalSignalModel(std::vector<EmpiricalPlane> planes,
                                double fit_lateral_max_m = kDefaultFitLateralMaxM,
                                std::string source = "",
                                std::optional<FarField> far_field = std::nullopt);

  double expected(SignalKind kind, double lateral_m, double distal_m) const override;
  void valid_distal_range(double& lo_m, double& hi_m) const override;
  std::string name() const override;

  // Same rules as expected() but evaluating eq. 15 directly (no tabulation).
  double fourier_value(SignalKind kind, double lateral_m, double distal_m) const;

  const std::vector<EmpiricalPlane>& planes() const { return planes_; }
  double fit_lateral_max_m() const { return fit_lateral_max_m_; }
  const std::string& source() const { return source_; }
  const std::optional<FarField>& far_field() const { return far_field_; }

  // Throws std::runtime_error naming the file and the offending key.
  static EmpiricalSignalModel load_yaml(const std::string& path);
  void save_yaml(const std::string& path) const;

 private:
  template <typename PlaneFn>
  double blend(double lateral_m, double distal_m, PlaneFn fn) const;
  // Plane k beyond the fit range (far field set).
  double tail(SignalKind kind, int k, double lateral_m) const;

  std::vector<EmpiricalPlane> planes_;
  std::vector<double> distal_;  // planes_[k].distal_m, for the search
  double fit_lateral_max_m_;
  std::string source_;
  double inv_step_{0.0};
  int samples_{0};
  std::vector<double> table_current_;  // per plane, samples_ values
  std::vector<double> table_voltage_;
  std::optional<FarField> far_field_;
  std::vector<double> taper_current_m_;  // per plane: taper width w
  std::vector<double> taper_voltage_m_;
};

// Averages the sweeps' repeats per plane and fits eq. 15 to I_in and V_Rout over
// 0 <= r <= fit_lateral_max_m. Throws std::invalid_argument if a plane has fewer than 6 points.
// When the sweeps reach at least kFarFieldSpanM past the fit range, the far field is the mean of
// the (averaged) samples in the outer half of that tail, over every plane, clipped at 0; otherwise
// the model has no far field and holds its edge value.
constexpr double kFarFieldSpanM = 0.10;
EmpiricalSignalModel fit_empirical_model(const std::vector<physics::SweepSample>& samples,
                                         double fit_lateral_max_m = EmpiricalSignalModel::kDefaultFitLateralMaxM,
                                         const std::string& source = "");

}  // namespace ipt::model
