#include "ipt/estimator/bench/scenario.hpp"

#include <algorithm>
#include <filesystem>
#include <sstream>

namespace ipt::estimator::bench {

config::Schema scenario_schema() {
  config::Schema s;
  s.add_string("name", "", "Scenario name in reports (default: the file name without .yaml)");
  s.add_double_list("workspace_m", {0.8, 0.8}, 2, 2, 0.1, 5.0, "m",
                    "Gantry workspace [x, y]; particles and starts cover all of it");
  s.add_double("distal_m", 0.1975, 0.05, 1.0, "m",
               "True distal separation h of the hidden receiver (paper: 19.75 cm), and the h the "
               "2D filters assume");
  s.add_double_list("distal_range_m", {}, 0, 2, 0.05, 1.0, "m",
                    "If set, [lo, hi]: h is unknown, drawn uniformly per trial, and every filter's "
                    "prior on h covers this range (2D filters assume its middle)");
  s.add_double_list("receiver_region_m", {0.1, 0.1}, 2, 2, 0.0, 5.0, "m",
                    "Size [x, y] of the box centred in the workspace from which the hidden receiver "
                    "is drawn. The paper's transmitter sat near the centre of the gantry and the "
                    "gantry started at random (44 % of its starts coupled); use the workspace size "
                    "for a receiver anywhere");
  s.add_bool("receiver_yaw_random", true,
             "Turn the square receiver coil by a random yaw per trial (the models assume symmetry)");
  s.add_int("particles", 1875, 16, 10000000, "", "Particles per filter (paper: 1875)");
  s.add_string("signal", "current", "Signal of the `ours` variant: current | voltage | combined",
               {"current", "voltage", "combined"});
  s.add_int("sensing.settled_samples", 10, 1, 100000, "",
            "Sensor samples averaged into one settled reading");
  s.add_double("sensing.sample_rate_hz", 10.0, 0.1, 10000.0, "Hz",
               "Transmitter-current sample rate while the gantry travels");
  s.add_double("sensing.speed_m_s", 0.03, 0.001, 2.0, "m/s", "Gantry speed (paper: 3 cm/s)");
  s.add_double("sensing.dwell_s", 0.5, 0.0, 60.0, "s", "Settle and average time per settled reading");
  s.add_double("sensing.via_stop_s", 0.5, 0.0, 10.0, "s",
               "Time a bent move stands at its via point (stop, Idle seen, start again); samples continue there");
  s.add_double("sensing.pose_latency_s", 0.0, 0.0, 1.0, "s",
               "On-move samples are stamped with the pose this long before they were taken");
  s.advanced();
  s.add_double("sensing.voltage_loss_probability", 0.0, 0.0, 1.0, "",
               "Chance that a settled V_Rout reading is lost on the radio link");
  s.advanced();
  s.add_double("model.gain_error", 0.0, -0.5, 0.5, "",
               "The filter's model is the fitted one times (1 + gain_error)");
  s.add_double("model.distal_error_m", 0.0, -0.05, 0.05, "m",
               "The filter's model at h is the fitted one at h + distal_error_m (a wrong belief "
               "about the distal separation)");
  s.add_int("model.sweep_repeats", 5, 1, 100, "", "Repeats averaged per sweep plane (paper 3.1)");
  s.add_double("model.sweep_step_m", 0.001, 0.0002, 0.01, "m", "Lateral step of the sweeps");
  s.add_double_list("model.sweep_distal_m", {0.16, 0.18, 0.20, 0.22, 0.24, 0.26, 0.28, 0.30}, 1,
                    64, 0.05, 1.0, "m", "Distal planes swept to fit the empirical model (eq. 15)");
  s.add_double("model.far_field_sweep_m", 0.6, 0.0, 1.5, "m",
               "Also sweep from the fit range (0.30 m) out to here, 5 mm steps, and let the model taper "
               "to the far-field floor measured there; 0 = no tail, the model holds its 0.30 m value");
  s.add_double("filter.distal_uncertainty_m", 0.03, 0.0, 0.2, "m",
               "Half-width of the h prior of the 3D filters when distal_range_m is not set");
  s.include("", physics::plant_schema());
  return s;
}

namespace {
[[noreturn]] void bad(const std::string& key, const std::string& value, const std::string& expected) {
  throw config::ConfigError(key + " = " + value + ": expected " + expected);
}
std::string list_text(const std::vector<double>& v) {
  std::ostringstream o;
  o << "[";
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
  o << "]";
  return o.str();
}
}  // namespace

Scenario scenario_from_config(const config::Config& cfg, const std::string& fallback_name) {
  Scenario sc;
  sc.name = cfg.get_string("name").empty() ? fallback_name : cfg.get_string("name");
  const auto& ws = cfg.get_double_list("workspace_m");
  sc.workspace = {ws[0], ws[1]};
  sc.distal_m = cfg.get_double("distal_m");
  const auto& range = cfg.get_double_list("distal_range_m");
  if (range.size() == 1 || (range.size() == 2 && !(range[0] < range[1]))) {
    bad("distal_range_m", list_text(range), "empty or [lo, hi] with lo < hi");
  }
  sc.distal_known = range.empty();
  sc.distal_lo_m = sc.distal_known ? sc.distal_m : range[0];
  sc.distal_hi_m = sc.distal_known ? sc.distal_m : range[1];
  if (!sc.distal_known) sc.distal_m = 0.5 * (range[0] + range[1]);
  const auto& region = cfg.get_double_list("receiver_region_m");
  if (region[0] > ws[0] || region[1] > ws[1]) {
    bad("receiver_region_m", list_text(region), "inside workspace_m " + list_text(ws));
  }
  sc.receiver_region_x_m = region[0];
  sc.receiver_region_y_m = region[1];
  sc.receiver_yaw_random = cfg.get_bool("receiver_yaw_random");
  sc.particles = static_cast<int>(cfg.get_int("particles"));
  sc.signal = parse_signal_use(cfg.get_string("signal"));
  sc.sim.settled_samples = static_cast<int>(cfg.get_int("sensing.settled_samples"));
  sc.sim.sample_rate_hz = cfg.get_double("sensing.sample_rate_hz");
  sc.sim.speed_m_s = cfg.get_double("sensing.speed_m_s");
  sc.sim.dwell_s = cfg.get_double("sensing.dwell_s");
  sc.sim.pose_latency_s = cfg.get_double("sensing.pose_latency_s");
  sc.sim.via_stop_s = cfg.get_double("sensing.via_stop_s");
  sc.sim.voltage_loss_probability = cfg.get_double("sensing.voltage_loss_probability");
  sc.model_gain_error = cfg.get_double("model.gain_error");
  sc.model_distal_error_m = cfg.get_double("model.distal_error_m");
  sc.sweeps.repeats = static_cast<int>(cfg.get_int("model.sweep_repeats"));
  sc.sweeps.lateral_step_m = cfg.get_double("model.sweep_step_m");
  sc.sweeps.distal_m = cfg.get_double_list("model.sweep_distal_m");
  sc.far_field_sweep_m = cfg.get_double("model.far_field_sweep_m");
  sc.distal_uncertainty_m = cfg.get_double("filter.distal_uncertainty_m");
  sc.plant = physics::plant_params_from_config(cfg);
  sc.sim.current_noise_a = sc.plant.current_noise_a;
  sc.sim.voltage_noise_v = sc.plant.voltage_noise_v;
  const double sweep_lo = *std::min_element(sc.sweeps.distal_m.begin(), sc.sweeps.distal_m.end());
  const double sweep_hi = *std::max_element(sc.sweeps.distal_m.begin(), sc.sweeps.distal_m.end());
  if (sc.distal_lo_m < sweep_lo - 1e-9 || sc.distal_hi_m > sweep_hi + 1e-9) {
    bad(sc.distal_known ? "distal_m" : "distal_range_m",
        sc.distal_known ? std::to_string(sc.distal_m) : list_text(range),
        "inside the swept planes model.sweep_distal_m " + list_text(sc.sweeps.distal_m) +
            " (the empirical model does not extrapolate)");
  }
  return sc;
}

Scenario load_scenario(const std::string& path) {
  static const config::Schema schema = scenario_schema();
  const config::Config cfg = config::Config::load_file(schema, path);
  return scenario_from_config(cfg, std::filesystem::path(path).stem().string());
}

}  // namespace ipt::estimator::bench
