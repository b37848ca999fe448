// The numerical (Biot-Savart) misalignment model behind the SignalModel seam.
//
// At construction the link model of ipt/physics/ipt_link.hpp (eqs. 1-8, Table 1) is evaluated on
// a regular (r, h) grid for a coplanar receiver with parallel edges, offset along x; expected()
// is then a bilinear lookup (a few ns). Outside the grid, r and h are clamped to its edges:
// beyond lateral_max_m the signal is already the far-field floor (tests check), and
// valid_distal_range() reports the h span of the grid.
#pragma once

#include <string>

#include "ipt/model/signal_model.hpp"
#include "ipt/physics/bilinear_table.hpp"
#include "ipt/physics/ipt_link.hpp"

namespace ipt::model {

struct NumericalTableSpec {
  double lateral_max_m{1.2};    // the particle filter evaluates r up to ~1.1 m (80 cm workspace diagonal)
  double lateral_step_m{0.0025};
  double distal_min_m{0.10};
  double distal_max_m{0.40};
  double distal_step_m{0.005};
};

class NumericalSignalModel : public SignalModel {
 public:
  // Building the default table takes ~0.3 s (29k flux integrals).
  explicit NumericalSignalModel(physics::LinkParams link = {}, NumericalTableSpec spec = {});

  double expected(SignalKind kind, double lateral_m, double distal_m) const override {
    return kind == SignalKind::kInputCurrent ? current_(lateral_m, distal_m)
                                             : voltage_(lateral_m, distal_m);
  }
  void valid_distal_range(double& lo_m, double& hi_m) const override;
  std::string name() const override { return "numerical"; }

  // The same signal computed directly from the flux integral, without the table (~30 us).
  double expected_direct(SignalKind kind, double lateral_m, double distal_m) const;
  const physics::LinkModel& link() const { return link_; }

 private:
  physics::LinkModel link_;
  NumericalTableSpec spec_;
  physics::BilinearTable current_;
  physics::BilinearTable voltage_;
};

}  // namespace ipt::model
