#include "ipt/model/numerical_model.hpp"

#include <vector>

namespace ipt::model {

NumericalSignalModel::NumericalSignalModel(physics::LinkParams link, NumericalTableSpec spec)
    : link_(link), spec_(spec) {
  const physics::GridAxis r{0.0, spec.lateral_max_m, spec.lateral_step_m};
  const physics::GridAxis h{spec.distal_min_m, spec.distal_max_m, spec.distal_step_m};
  const int nr = r.count();
  const int nh = h.count();
  std::vector<double> cur(static_cast<std::size_t>(nr) * nh);
  std::vector<double> vol(cur.size());
  for (int j = 0; j < nh; ++j) {
    for (int i = 0; i < nr; ++i) {
      const physics::LinkState s = link_.evaluate(physics::RelativePose{r.at(i), 0.0, h.at(j), 0.0, 0.0});
      cur[static_cast<std::size_t>(j) * nr + i] = s.input_current_a;
      vol[static_cast<std::size_t>(j) * nr + i] = s.rectified_voltage_v;
    }
  }
  current_ = physics::BilinearTable(r, h, std::move(cur));
  voltage_ = physics::BilinearTable(r, h, std::move(vol));
}

void NumericalSignalModel::valid_distal_range(double& lo_m, double& hi_m) const {
  lo_m = voltage_.h_lo();
  hi_m = voltage_.h_hi();
}

double NumericalSignalModel::expected_direct(SignalKind kind, double lateral_m, double distal_m) const {
  const physics::LinkState s = link_.evaluate(physics::RelativePose{lateral_m, 0.0, distal_m, 0.0, 0.0});
  return kind == SignalKind::kInputCurrent ? s.input_current_a : s.rectified_voltage_v;
}

}  // namespace ipt::model
