// Alignment benchmark scenarios: one YAML file per situation (nominal 19.75 cm, unknown h,
// model gain error, ...). The schema is declared once in scenario_schema(); the shipped files in
// components/estimator/bench/scenarios/ only set what differs from it. Plant knobs (plant.*,
// link.*) are the physics component's own declarations (ipt::physics::plant_schema()).
#pragma once

#include <string>

#include "ipt/common/config.hpp"
#include "ipt/estimator/alignment_session.hpp"
#include "ipt/estimator/sim/trial.hpp"
#include "ipt/physics/plant.hpp"
#include "ipt/physics/sweep.hpp"

namespace ipt::estimator::bench {

struct Scenario {
  std::string name;
  Workspace workspace;
  // Truth: the hidden receiver's distal separation, fixed or drawn per trial from [lo, hi].
  double distal_m{0.1975};
  bool distal_known{true};
  double distal_lo_m{0.1975};
  double distal_hi_m{0.1975};
  // The hidden receiver is drawn uniformly from a box of this size centred in the workspace; the
  // gantry starts uniformly anywhere in the workspace.
  double receiver_region_x_m{0.1};
  double receiver_region_y_m{0.1};
  bool receiver_yaw_random{true};
  int particles{1875};
  SignalUse signal{SignalUse::kCurrent};
  sim::SimParams sim;
  double model_gain_error{0.0};
  double model_distal_error_m{0.0};
  double distal_uncertainty_m{0.03};
  physics::SweepPlan sweeps;
  double far_field_sweep_m{0.6};  // > sweeps.lateral_max_m: far tail swept for the model's floor
  physics::PlantParams plant;
};

config::Schema scenario_schema();

// Throws config::ConfigError naming the key, the value and what was expected.
Scenario scenario_from_config(const config::Config& cfg, const std::string& fallback_name);
Scenario load_scenario(const std::string& path);

}  // namespace ipt::estimator::bench
