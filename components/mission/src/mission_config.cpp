#include "ipt/mission/mission_config.hpp"

#include "ipt/mission/command_check.hpp"

#include <filesystem>
#include <memory>
#include <sstream>

#include "ipt/model/empirical_model.hpp"
#include "ipt/model/model_factory.hpp"
#include "ipt/physics/sweep.hpp"

namespace ipt::mission {

config::Schema mission_schema() {
  config::Schema s;
  s.add_string("vehicle_id", "vehicle-1", "Vehicle this mission controller runs on (@key of its topics)");
  s.add_string("node_id", "node-1", "Node a command without node_id is for");
  s.add_double("target_energy_j", 30.0, 0.0, kMaxTargetEnergyJ, "J", "Energy to deliver when the command gives 0");
  s.add_double("distal_min_m", 0.0, 0.0, 0.5, "m", "Default h prior for the estimator (0,0 = the estimator's own)");
  s.add_double("distal_max_m", 0.0, 0.0, 0.5, "m", "Upper end of the default h prior");
  s.add_int("seed", 1, 0, 2147483647, "", "Estimator seed of the first mission; mission k of this process uses seed + k - 1");
  s.add_string("state.path", "",
               "Journal of the running mission (JSON, replaced atomically on every change): a restarted "
               "ipt-mission resumes it; relative = in the working folder (the site's IPT_STATE_DIR); empty = off");
  s.add_double("status_period_s", 1.0, 0.05, 60.0, "s", "MissionStatus heartbeat (it is also published on every change)");
  s.add_double("faults.startup_wait_s", 10.0, 0.5, 600.0, "s", "Wait for actuator, estimator and sensor to appear after a command");
  s.add_double("faults.actuator_silent_s", 6.0, 0.2, 600.0, "s", "No GantryState this long -> FAILED (actuator heartbeats >= 1 Hz; covers a supervised restart of ipt-actuator)");
  s.add_double("faults.sensor_silent_s", 6.0, 0.1, 600.0, "s", "No TransmitterSample this long -> FAILED (20 Hz stream; covers a supervised restart of ipt-sensor)");
  s.add_double("faults.estimator_silent_s", 8.0, 0.2, 600.0, "s", "No AlignmentEstimate this long while aligning -> FAILED (covers a supervised restart of ipt-estimator)");
  s.add_double("faults.control_retry_s", 2.0, 0.1, 60.0, "s", "Re-send AlignmentControl START until the estimator reports the mission").advanced();
  s.add_double("aligning.timeout_s", 600.0, 1.0, 86400.0, "s", "Alignment must converge within this");
  s.add_double("charging.load_ohm", 200.0, 1.0, 1e5, "ohm", "Receiver load R_out: P_out = V_Rout^2 / R_out");
  s.add_double("charging.input_voltage_v", 40.0, 1.0, 1000.0, "V", "Nominal inverter input voltage for the model efficiency");
  s.add_double("charging.receiver_stale_s", 1.0, 0.05, 60.0, "s", "A ReceiverSample older than this is not used for power");
  s.add_double("charging.receiver_stale_max_s", 30.0, 0.05, 600.0, "s", "A slower node's sample taken while charging stays the power reading for 1.5 report periods, up to this");
  s.add_double("charging.max_sample_gap_s", 0.5, 0.01, 60.0, "s", "Gaps between TransmitterSamples longer than this are not integrated");
  s.add_double("charging.timeout_s", 600.0, 1.0, 864000.0, "s", "Target energy must be reached within this");
  s.add_double("charging.assumed_efficiency", 0.408, 0.001, 1.0, "", "P_out / P_in used when no model is loaded (the paper's 40.8 %)");
  s.add_double("charging.default_distal_m", 0.1975, 0.05, 0.5, "m", "h for the model efficiency when no estimate gives one");
  s.add_string("model", "empirical:default",
               "Signal model for the charging efficiency without ReceiverSample (model_factory spec: numerical, "
               "empirical:default, empirical:<file.yaml>); empty = charging.assumed_efficiency");
  s.add_bool("collect.bridge", false, "A telemetry bridge is deployed: collect the node's stored data after charging");
  s.add_double("collect.timeout_s", 60.0, 1.0, 86400.0, "s", "The node must report 0 stored readings within this -> else FAILED with the counts left and arrived");
  s.add_double("collect.idle_s", 5.0, 0.5, 3600.0, "s", "No new NodeData this long after some arrived: DONE if the node last reported 0 stored, else wait for it (timeout_s)");
  s.add_double("characterize.half_length_m", 0.30, 0.01, 0.6, "m", "Sweep from -L to +L through the peak (the paper: 0..30 cm)");
  s.add_double("characterize.step_m", 0.01, 0.0005, 0.1, "m", "Distance between sweep points (the paper: 1 mm)");
  s.add_int("characterize.repeats", 3, 1, 100, "", "Sweeps per run, averaged per offset");
  s.add_string("characterize.axis", "x", "Gantry axis the sweep runs along", {"x", "y"});
  s.add_double("characterize.window_s", 0.3, 0.01, 30.0, "s", "Averaging window of each sweep reading");
  s.add_double("characterize.distal_m", 0.1975, 0.05, 0.5, "m", "Distal separation of the rig during this run (in sim: the sensor's plant.distal_m)");
  s.add_string("characterize.output", "empirical_characterized.yaml", "Model file written when the command gives no output_path");
  s.add_string("characterize.data", "", "CSV that accumulates sweeps across runs at different h (fit uses all of it); empty = this run only");
  s.add_double("protocol.command_ack_timeout_s", 1.0, 0.05, 30.0, "s", "Sweep moves: re-send when unacknowledged this long");
  s.add_int("protocol.command_tries", 3, 1, 20, "", "Sweep moves: tries before FAILED");
  s.add_double("protocol.move_timeout_s", 90.0, 1.0, 3600.0, "s", "Sweep moves: acknowledged move until SETTLED");
  s.add_double("protocol.measurement_timeout_s", 2.0, 0.1, 60.0, "s", "Sweep readings: wait beyond the window before re-sending");
  s.add_int("protocol.measurement_tries", 3, 1, 20, "", "Sweep readings: tries before FAILED");
  return s;
}

MissionConfig mission_config_from(const config::Config& c) {
  MissionConfig m;
  m.node_id = c.get_string("node_id");
  m.target_energy_j = c.get_double("target_energy_j");
  m.distal_min_m = c.get_double("distal_min_m");
  m.distal_max_m = c.get_double("distal_max_m");
  if (m.distal_max_m < m.distal_min_m) {
    throw config::ConfigError("distal_max_m = " + std::to_string(m.distal_max_m) + ": expected >= distal_min_m (" +
                              std::to_string(m.distal_min_m) + ")");
  }
  m.seed = static_cast<std::uint64_t>(c.get_int("seed"));
  m.status_period_s = c.get_double("status_period_s");
  m.startup_wait_s = c.get_double("faults.startup_wait_s");
  m.actuator_silent_s = c.get_double("faults.actuator_silent_s");
  m.sensor_silent_s = c.get_double("faults.sensor_silent_s");
  m.estimator_silent_s = c.get_double("faults.estimator_silent_s");
  m.control_retry_s = c.get_double("faults.control_retry_s");
  m.aligning_timeout_s = c.get_double("aligning.timeout_s");
  m.load_ohm = c.get_double("charging.load_ohm");
  m.receiver_stale_s = c.get_double("charging.receiver_stale_s");
  m.receiver_stale_max_s = c.get_double("charging.receiver_stale_max_s");
  m.max_sample_gap_s = c.get_double("charging.max_sample_gap_s");
  m.charging_timeout_s = c.get_double("charging.timeout_s");
  m.assumed_efficiency = c.get_double("charging.assumed_efficiency");
  m.default_distal_m = c.get_double("charging.default_distal_m");
  m.bridge = c.get_bool("collect.bridge");
  m.collect_timeout_s = c.get_double("collect.timeout_s");
  m.collect_idle_s = c.get_double("collect.idle_s");
  m.sweep_half_length_m = c.get_double("characterize.half_length_m");
  m.sweep_step_m = c.get_double("characterize.step_m");
  m.sweep_repeats = static_cast<int>(c.get_int("characterize.repeats"));
  m.sweep_axis = c.get_string("characterize.axis");
  m.sweep_window_s = c.get_double("characterize.window_s");
  m.sweep_distal_m = c.get_double("characterize.distal_m");
  m.characterize_output = c.get_string("characterize.output");
  m.characterize_data = c.get_string("characterize.data");
  m.command_ack_timeout_s = c.get_double("protocol.command_ack_timeout_s");
  m.command_tries = static_cast<int>(c.get_int("protocol.command_tries"));
  m.move_timeout_s = c.get_double("protocol.move_timeout_s");
  m.measurement_timeout_s = c.get_double("protocol.measurement_timeout_s");
  m.measurement_tries = static_cast<int>(c.get_int("protocol.measurement_tries"));
  return m;
}

ModelHooks make_model_hooks(const config::Config& cfg) {
  ModelHooks hooks;
  const std::string spec = cfg.get_string("model");
  if (!spec.empty()) {
    std::shared_ptr<const model::SignalModel> m;
    try {
      m = std::shared_ptr<const model::SignalModel>(model::make_signal_model(spec));
    } catch (const std::exception& e) {
      throw config::ConfigError("model = '" + spec + "': " + e.what());
    }
    const double load = cfg.get_double("charging.load_ohm");
    const double v_in = cfg.get_double("charging.input_voltage_v");
    hooks.efficiency_at = [m, load, v_in](double h) -> std::optional<double> {
      const double v = m->expected(model::SignalKind::kRectifiedVoltage, 0.0, h);
      const double i = m->expected(model::SignalKind::kInputCurrent, 0.0, h);
      if (!(i > 0) || !(v > 0)) return std::nullopt;
      return std::min(1.0, v * v / load / (v_in * i));
    };
  }
  hooks.fit_and_save = [](const std::vector<SweepPoint>& points, const std::string& output,
                          const std::string& data_path) {
    std::vector<physics::SweepSample> samples;
    std::error_code ec;
    if (!data_path.empty() && std::filesystem::exists(data_path, ec)) samples = physics::read_sweep_csv(data_path);
    const bool voltage_measured = std::any_of(points.begin(), points.end(), [](const SweepPoint& p) { return p.rectified_voltage_v > 0; });
    for (const auto& p : points) {
      samples.push_back({p.distal_m, p.lateral_m, p.input_current_a, p.rectified_voltage_v, p.repeat});
    }
    const std::string note = std::string("ipt-mission characterisation sweeps") +
                             (voltage_measured ? "" : "; V_Rout not measured (no bridge): voltage fit is zero");
    if (!data_path.empty()) physics::write_sweep_csv(data_path, samples, note);
    const model::EmpiricalSignalModel fitted =
        model::fit_empirical_model(samples, model::EmpiricalSignalModel::kDefaultFitLateralMaxM, note);
    fitted.save_yaml(output);
    std::ostringstream s;
    s << samples.size() << " samples over " << fitted.planes().size() << " plane(s) fitted into " << output;
    for (const auto& pl : fitted.planes()) s << "; h " << pl.distal_m << " m current rmse " << pl.current_rmse_a << " A";
    return s.str();
  };
  return hooks;
}

}  // namespace ipt::mission
