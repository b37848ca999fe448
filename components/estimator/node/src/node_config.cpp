#include "ipt/estimator_node/node_config.hpp"

#include <stdexcept>

#include "ipt/model/model_factory.hpp"

namespace ipt::estimator::node {

config::Schema estimator_node_schema() {
  config::Schema s;
  s.add_string("vehicle_id", "vehicle-1", "Vehicle this estimator serves (@key of every topic it reads and writes)");
  s.add_string("model", "empirical:default",
               "Signal model z = f(r, h) the filter weighs particles with: numerical (eqs. 1-8), "
               "empirical:default (components/physics/data/empirical_default.yaml) or empirical:<file.yaml>");
  s.add_string("signal", "current", "Signal(s) measured at each settled pose: current = transmitter I_in from "
               "ipt-sensor; voltage = receiver V_Rout via the bridge; combined = both",
               {"current", "voltage", "combined"});
  s.add_double("workspace.size_x_m", 0.8, 0.05, 5.0, "m", "Gantry travel in x (particles are drawn over it)");
  s.add_double("workspace.size_y_m", 0.8, 0.05, 5.0, "m", "Gantry travel in y");
  s.add_string("filter.init", "low_discrepancy", "Prior layout of the particles", {"uniform", "low_discrepancy"});
  s.add_int("filter.particles", 1875, 10, 200000, "", "Particles (the paper: 1875 over 0.8 x 0.8 m)");
  s.add_string("filter.distal_mode", "continuous", "h of the particles: fixed uses filter.distal_m (the mission's h "
               "when it gives one); planes splits them over filter.distal_planes planes; continuous draws h and "
               "moves it with the particles (a mission's single h becomes h +- filter.known_distal_uncertainty_m)",
               {"fixed", "planes", "continuous"});
  s.add_double("filter.distal_m", 0.1975, 0.05, 0.5, "m", "Distal separation assumed when the mission gives none");
  s.add_double("filter.distal_lo_m", 0.16, 0.05, 0.5, "m", "Lower end of the h prior for planes/continuous");
  s.add_double("filter.distal_hi_m", 0.30, 0.05, 0.5, "m", "Upper end of the h prior for planes/continuous");
  s.add_int("filter.distal_planes", 8, 1, 64, "", "Planes of the planes mode (Section 2.2.3)");
  s.add_double("filter.known_distal_uncertainty_m", 0.03, 0.0, 0.2, "m",
               "planes/continuous: half-width of the h prior around the h a mission gives (a rig's h is known "
               "to a few cm, like ipt-bench's filter.distal_uncertainty_m); 0 = the 2D filter at that h");
  s.add_string("filter.likelihood", "gaussian", "Measurement likelihood", {"gaussian", "student_t"});
  s.add_string("filter.resampling", "ess", "never = SIS; once_above_threshold = the paper's SIR; ess = whenever ESS < half the particles",
               {"never", "once_above_threshold", "ess"});
  s.add_string("filter.scheme", "systematic", "Resampling scheme", {"multinomial", "systematic", "stratified", "residual"});
  s.add_string("filter.move", "metropolis", "Rejuvenation after resampling", {"none", "jitter", "metropolis"});
  s.add_double("filter.gain_prior_sigma", 0.1, 0.0, 1.0, "", "Prior std of an unknown model gain, marginalised (0 trusts the model)").advanced();
  s.add_string("planner.kind", "entropy", "Next-pose planner: mls = the paper's rule", {"mls", "expected_moves", "entropy"});
  s.add_double("planner.mls_stop_m", 0.01, 0.0005, 0.1, "m", "mls: aligned when the best particle is this close");
  s.add_double("planner.path_cost_per_m", 3.0, 0.0, 100.0, "1/m",
               "Information planners: score per metre of travel (entropy: nats/m; expected_moves: moves/m)");
  s.add_double("planner.align_bonus", 2.0, 0.0, 100.0, "",
               "entropy: nats credited per unit chance that a move ends aligned (0 = pure information)");
  s.add_double("planner.stop_radius_m", 0.009, 0.0005, 0.05, "m", "Information planners: posterior mass radius of the stopping rule");
  s.add_double("planner.stop_mass", 0.9, 0.1, 0.999, "", "Information planners: mass within stop_radius_m that stops");
  s.add_double("planner.stop_mode_m", 0.0045, 0.0, 0.05, "m", "Information planners: the stop also needs the posterior mode (the published estimate) this close to the gantry, else a last short move goes to it (0 = off)");
  s.add_bool("planner.mirror_aware", true,
             "entropy: count the mirror ambiguity a straight move leaves (a hypothesis and its image across the path read alike)");
  s.add_double("planner.remaining_path_weight", 0.5, 0.0, 10.0, "",
               "entropy: share of a candidate's expected remaining distance to the receiver charged as path (0 = this move only)");
  s.add_int("planner.via_candidates", 6, 0, 64, "",
            "entropy: also plan bent moves (one command through a via point) for this many best straight candidates; "
            "they pay off with on-move samples (0 = straight moves only)");
  s.add_double("noise.current_sigma_a", 0.003, 1e-6, 1.0, "A", "Std of a settled (averaged) I_in reading");
  s.add_double("noise.voltage_sigma_v", 0.3, 1e-4, 50.0, "V", "Std of a settled V_Rout reading");
  s.add_double("noise.on_move_current_sigma_a", 0.005, 1e-6, 1.0, "A", "Std of one I_in stream sample");
  s.add_bool("on_move.enabled", true, "Fuse TransmitterSample stream samples taken while the gantry moves, each "
             "stamped with the pose interpolated from GantryState at its source time");
  s.add_double("on_move.rate_hz", 20.0, 0.1, 1000.0, "Hz", "Stream rate the planner assumes");
  s.add_double("on_move.max_gap_s", 0.5, 0.01, 5.0, "s", "GantryState poses further apart than this cannot stamp a sample").advanced();
  s.add_int("max_moves", 30, 1, 1000, "", "Moves before the run gives up (FAILED: no convergence)");
  s.add_double("gantry.speed_m_s", 0.03, 0.001, 2.0, "m/s", "Feed speed the planner assumes for path costs");
  s.add_double("gantry.command_speed_m_s", 0.0, 0.0, 2.0, "m/s", "Speed requested in GantryCommand; 0 = the actuator's default");
  s.add_bool("gantry.home_if_unknown", true, "Send GANTRY_HOME first when the gantry reports UNKNOWN");
  s.add_double("protocol.measurement_window_s", 0.5, 0.01, 30.0, "s", "Averaging window asked of the sensor");
  s.add_double("protocol.measurement_timeout_s", 2.0, 0.1, 60.0, "s", "Wait beyond the window before re-sending a request (same id)");
  s.add_int("protocol.measurement_tries", 3, 1, 20, "", "Tries of one measurement before FAILED (sensor silent)");
  s.add_double("protocol.command_ack_timeout_s", 1.0, 0.05, 30.0, "s", "Wait for a GantryState naming the command before re-sending it");
  s.add_int("protocol.command_tries", 3, 1, 20, "", "Tries of one gantry command before FAILED");
  s.add_double("protocol.move_timeout_s", 90.0, 1.0, 3600.0, "s", "Acknowledged move until SETTLED (80 cm diagonal at 3 cm/s is 38 s; a bent move at most ~57 s)");
  s.add_double("protocol.gantry_silent_s", 6.0, 0.2, 600.0, "s", "No GantryState at all for this long -> FAILED (the actuator heartbeats at >= 1 Hz; covers a supervised restart of ipt-actuator)");
  s.add_double("protocol.settle_timeout_s", 30.0, 0.5, 3600.0, "s", "Wait for the first SETTLED state of a run (includes homing)");
  s.add_double("protocol.converge_min_fraction", 0.5, 0.0, 1.0, "",
               "A declared alignment whose final reading (above the far-field floor) is below this share of what "
               "the model expects there fails as inconsistent instead of charging off the coil; 0 = no check");
  s.add_double("protocol.heartbeat_s", 1.0, 0.05, 60.0, "s", "AlignmentEstimate re-published at least this often");
  s.add_int("cloud.points", 300, 0, 2000, "", "Particles per ParticleCloud sample (0 = none)");
  return s;
}

namespace {
template <class F>
auto checked(const std::string& key, F f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(key + ": " + e.what());
  }
}
}  // namespace

SessionConfig session_config_from(const config::Config& cfg) {
  SessionConfig s;
  FilterConfig& f = s.filter;
  f.workspace.size_x_m = cfg.get_double("workspace.size_x_m");
  f.workspace.size_y_m = cfg.get_double("workspace.size_y_m");
  f.particles = static_cast<int>(cfg.get_int("filter.particles"));
  f.init = checked("filter.init", [&] { return parse_init_layout(cfg.get_string("filter.init")); });
  f.distal_mode = checked("filter.distal_mode", [&] { return parse_distal_mode(cfg.get_string("filter.distal_mode")); });
  f.distal_m = cfg.get_double("filter.distal_m");
  f.distal_lo_m = cfg.get_double("filter.distal_lo_m");
  f.distal_hi_m = cfg.get_double("filter.distal_hi_m");
  f.distal_planes = static_cast<int>(cfg.get_int("filter.distal_planes"));
  f.likelihood = checked("filter.likelihood", [&] { return parse_likelihood_kind(cfg.get_string("filter.likelihood")); });
  f.resampling = checked("filter.resampling", [&] { return parse_resampling_policy(cfg.get_string("filter.resampling")); });
  f.scheme = checked("filter.scheme", [&] { return parse_resampling_scheme(cfg.get_string("filter.scheme")); });
  f.move = checked("filter.move", [&] { return parse_move_step(cfg.get_string("filter.move")); });
  f.gain_prior_sigma = cfg.get_double("filter.gain_prior_sigma");
  s.planner.kind = cfg.get_string("planner.kind");
  s.planner.mls_stop_m = cfg.get_double("planner.mls_stop_m");
  s.planner.path_cost_per_m = cfg.get_double("planner.path_cost_per_m");
  s.planner.align_bonus = cfg.get_double("planner.align_bonus");
  s.planner.stop_radius_m = cfg.get_double("planner.stop_radius_m");
  s.planner.stop_mass = cfg.get_double("planner.stop_mass");
  s.planner.stop_mode_m = cfg.get_double("planner.stop_mode_m");
  s.planner.mirror_aware = cfg.get_bool("planner.mirror_aware");
  s.planner.remaining_path_weight = cfg.get_double("planner.remaining_path_weight");
  s.planner.via_candidates = static_cast<int>(cfg.get_int("planner.via_candidates"));
  s.signal = checked("signal", [&] { return parse_signal_use(cfg.get_string("signal")); });
  s.current_sigma_a = cfg.get_double("noise.current_sigma_a");
  s.voltage_sigma_v = cfg.get_double("noise.voltage_sigma_v");
  s.on_move_current_sigma_a = cfg.get_double("noise.on_move_current_sigma_a");
  s.fuse_on_move = cfg.get_bool("on_move.enabled");
  s.on_move_rate_hz = cfg.get_double("on_move.rate_hz");
  s.gantry_speed_m_s = cfg.get_double("gantry.speed_m_s");
  s.max_moves = static_cast<int>(cfg.get_int("max_moves"));
  checked("filter/planner", [&] { validate(s); return 0; });
  return s;
}

ProtocolConfig protocol_config_from(const config::Config& cfg) {
  ProtocolConfig p;
  p.measurement_window_s = cfg.get_double("protocol.measurement_window_s");
  p.measurement_timeout_s = cfg.get_double("protocol.measurement_timeout_s");
  p.measurement_tries = static_cast<int>(cfg.get_int("protocol.measurement_tries"));
  p.command_ack_timeout_s = cfg.get_double("protocol.command_ack_timeout_s");
  p.command_tries = static_cast<int>(cfg.get_int("protocol.command_tries"));
  p.move_timeout_s = cfg.get_double("protocol.move_timeout_s");
  p.gantry_silent_s = cfg.get_double("protocol.gantry_silent_s");
  p.settle_timeout_s = cfg.get_double("protocol.settle_timeout_s");
  p.home_if_unknown = cfg.get_bool("gantry.home_if_unknown");
  p.speed_m_s = cfg.get_double("gantry.command_speed_m_s");
  p.heartbeat_s = cfg.get_double("protocol.heartbeat_s");
  p.converge_min_fraction = cfg.get_double("protocol.converge_min_fraction");
  p.cloud_points = static_cast<int>(cfg.get_int("cloud.points"));
  p.on_move_max_gap_s = cfg.get_double("on_move.max_gap_s");
  p.known_distal_uncertainty_m = cfg.get_double("filter.known_distal_uncertainty_m");
  const std::string sig = cfg.get_string("signal");
  p.request_current = sig == "current" || sig == "combined";
  p.request_voltage = sig == "voltage" || sig == "combined";
  return p;
}

std::shared_ptr<const model::SignalModel> load_model(const config::Config& cfg) {
  const std::string spec = cfg.get_string("model");
  try {
    return std::shared_ptr<const model::SignalModel>(model::make_signal_model(spec));
  } catch (const std::exception& e) {
    throw config::ConfigError("model = '" + spec + "': " + e.what());
  }
}

}  // namespace ipt::estimator::node
