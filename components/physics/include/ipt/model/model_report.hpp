// Model-versus-sweep report of `ipt-model report`: RMSE per distal plane in the layout of the
// reference paper's Tables 2 (numerical) and 3 (empirical), and hand-written SVG plots in the
// manner of its Figures 5 and 6. No plotting dependency.
#pragma once

#include <string>
#include <vector>

#include "ipt/model/signal_model.hpp"
#include "ipt/physics/sweep.hpp"

namespace ipt::model {

struct PlaneRmse {
  double distal_m{0.0};
  int points{0};
  int repeats{0};
  double numerical_voltage_v{0.0};
  double numerical_current_a{0.0};
  double empirical_voltage_v{0.0};
  double empirical_current_a{0.0};
};

// RMSE of each model against each averaged plane over 0 <= r <= lateral_max_m.
std::vector<PlaneRmse> compute_rmse(const std::vector<physics::SweepPlane>& planes,
                                    const SignalModel& numerical, const SignalModel& empirical,
                                    double lateral_max_m = 0.30);

// Markdown: Table 2 layout, Table 3 layout, the ratio, and `preamble`/`appendix` verbatim.
std::string render_markdown(const std::vector<PlaneRmse>& rows, const std::string& preamble,
                            const std::string& appendix);

// Small multiples, one panel per plane: measured (averaged) vs numerical vs empirical over r.
void write_planes_svg(const std::string& path, SignalKind kind,
                      const std::vector<physics::SweepPlane>& planes, const SignalModel& numerical,
                      const SignalModel& empirical, double lateral_max_m = 0.30);

// Measured vs predicted (Figure 6a/b): one point per sample, a colour per plane, the y = x line.
void write_measured_vs_predicted_svg(const std::string& path, SignalKind kind,
                                     const std::vector<physics::SweepPlane>& planes,
                                     const SignalModel& model, const std::string& model_label,
                                     double lateral_max_m = 0.30);

}  // namespace ipt::model
