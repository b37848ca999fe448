#include "ipt/fleet/sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "ipt/fleet/monitor_core.hpp"  // thin_cloud

namespace ipt::fleet {

namespace {
using namespace wire;  // the IDL enum values (records.hpp; checked against the generated types)
constexpr double kIQuiescentA = 0.2;
constexpr double kICoupledA = 1.0;
constexpr std::int64_t kNsPerS = 1000000000LL;
}  // namespace

ipt::config::Schema sim_schema() {
  ipt::config::Schema s;
  const SimParams d;
  s.add_int("fleet.vehicles", d.vehicles, 1, 1000, "", "Simulated vehicles (one DDS participant, keyed instances)");
  s.add_int("fleet.nodes", d.nodes, 1, 100000, "", "Simulated buried nodes");
  s.add_int("fleet.seed", 1, 0, INT64_MAX, "", "Seed of the simulator's generator (printed at start)");
  s.add_string("fleet.vehicle_prefix", d.vehicle_prefix, "Vehicle ids are prefix + index");
  s.add_string("fleet.node_prefix", d.node_prefix, "Node ids are prefix + index");
  s.add_int("fleet.missions_per_vehicle", d.missions_per_vehicle, 0, 1000000, "",
            "Missions each vehicle runs before idling (0 = no limit)");
  s.add_double("fleet.tick_s", 0.05, 0.005, 1.0, "s", "Simulation step (wall clock)");
  s.add_double("fleet.duration_s", 0.0, 0.0, 1e9, "s", "Stop after this long (0 = until SIGINT/SIGTERM)");
  s.add_double("fleet.linger_s", 0.0, 0.0, 3600.0, "s",
               "After missions_per_vehicle is reached, keep publishing this long, then exit (0 = stay)");
  s.add_string("fleet.truth_path", "", "When set, a JSON summary of what was simulated is written here at exit");
  s.add_double("vehicle.workspace_m", d.workspace_m, 0.1, 5.0, "m", "Gantry workspace edge (x and y)");
  s.add_double("vehicle.travel_min_s", d.travel_min_s, 0.0, 3600.0, "s", "Shortest drive between nodes");
  s.add_double("vehicle.travel_max_s", d.travel_max_s, 0.0, 3600.0, "s", "Longest drive between nodes");
  s.add_double("vehicle.gantry_speed_m_s", d.gantry_speed_m_s, 0.001, 2.0, "m/s", "Gantry feed speed");
  s.add_double("vehicle.settle_s", d.settle_s, 0.0, 60.0, "s", "Dwell after a move before a reading");
  s.add_double("vehicle.reading_s", d.reading_s, 0.0, 60.0, "s", "Averaging window of one reading");
  s.add_int("vehicle.particles", d.particles, 50, 20000, "", "Particles of each vehicle's filter");
  s.add_int("vehicle.cloud_particles", d.cloud_particles, 10, 2000, "", "Particles per published ParticleCloud");
  s.add_int("vehicle.max_readings", d.max_readings, 2, 1000, "", "Readings before the alignment gives up");
  s.add_double("vehicle.converge_spread_m", d.converge_spread_m, 0.001, 0.2, "m",
               "Posterior lateral spread that counts as converged");
  s.add_double("vehicle.distal_min_m", d.distal_min_m, 0.01, 1.0, "m", "Smallest hidden distal separation h");
  s.add_double("vehicle.distal_max_m", d.distal_max_m, 0.01, 1.0, "m", "Largest hidden distal separation h");
  s.add_double("vehicle.signal_noise_a", d.signal_noise_a, 0.0, 1.0, "A", "Std of the I_in reading noise");
  s.add_double("vehicle.charge_power_w", d.charge_power_w, 0.01, 1000.0, "W", "Received power when aligned");
  s.add_double("vehicle.target_energy_j", d.target_energy_j, 0.1, 1e7, "J", "Energy delivered per mission");
  s.add_double("vehicle.charge_timeout_s", d.charge_timeout_s, 0.1, 864000.0, "s",
               "Target energy must be reached within this (a wrong estimate charges at near-zero coupling)");
  s.add_double("vehicle.failure_probability", d.failure_probability, 0.0, 1.0, "",
               "Chance that a mission hits an injected fault (silent sensor, refused move, GRBL alarm)");
  s.add_double("vehicle.status_period_s", d.status_period_s, 0.05, 60.0, "s", "MissionStatus heartbeat");
  s.add_double("vehicle.gantry_rest_period_s", d.gantry_rest_period_s, 0.05, 60.0, "s", "GantryState heartbeat at rest");
  s.add_double("vehicle.gantry_move_period_s", d.gantry_move_period_s, 0.02, 10.0, "s", "GantryState period while moving");
  s.add_double("node.status_period_s", d.node_status_period_s, 0.1, 86400.0, "s", "NodeStatus period per node");
  s.add_double("node.reading_period_s", d.node_reading_period_s, 0.1, 86400.0, "s", "A soil reading every period");
  s.add_int("node.initial_records", d.node_initial_records, 0, 100000, "", "Readings stored on each node at start");
  s.add_int("node.records_per_visit", d.node_records_per_visit, 0, 100000, "", "Most readings uploaded per visit");
  s.add_double("node.capacity_j", d.node_capacity_j, 1.0, 1e9, "J", "Node battery capacity");
  s.add_double("node.drain_w", d.node_drain_w, 0.0, 100.0, "W", "Node's average consumption");
  s.add_double("node.chunk_period_s", d.chunk_period_s, 0.01, 60.0, "s", "One NodeData chunk per period while collecting");
  s.add_double("node.ack_timeout_s", d.ack_timeout_s, 0.0, 3600.0, "s",
               "An unacknowledged chunk is re-sent after this long (0 = never)");
  return s;
}

SimParams sim_params(const ipt::config::Config& c) {
  SimParams p;
  p.vehicles = static_cast<int>(c.get_int("fleet.vehicles"));
  p.nodes = static_cast<int>(c.get_int("fleet.nodes"));
  p.vehicle_prefix = c.get_string("fleet.vehicle_prefix");
  p.node_prefix = c.get_string("fleet.node_prefix");
  p.missions_per_vehicle = static_cast<int>(c.get_int("fleet.missions_per_vehicle"));
  p.workspace_m = c.get_double("vehicle.workspace_m");
  p.travel_min_s = c.get_double("vehicle.travel_min_s");
  p.travel_max_s = c.get_double("vehicle.travel_max_s");
  p.gantry_speed_m_s = c.get_double("vehicle.gantry_speed_m_s");
  p.settle_s = c.get_double("vehicle.settle_s");
  p.reading_s = c.get_double("vehicle.reading_s");
  p.particles = static_cast<int>(c.get_int("vehicle.particles"));
  p.cloud_particles = static_cast<int>(c.get_int("vehicle.cloud_particles"));
  p.max_readings = static_cast<int>(c.get_int("vehicle.max_readings"));
  p.converge_spread_m = c.get_double("vehicle.converge_spread_m");
  p.distal_min_m = c.get_double("vehicle.distal_min_m");
  p.distal_max_m = c.get_double("vehicle.distal_max_m");
  p.signal_noise_a = c.get_double("vehicle.signal_noise_a");
  p.charge_power_w = c.get_double("vehicle.charge_power_w");
  p.target_energy_j = c.get_double("vehicle.target_energy_j");
  p.charge_timeout_s = c.get_double("vehicle.charge_timeout_s");
  p.failure_probability = c.get_double("vehicle.failure_probability");
  p.status_period_s = c.get_double("vehicle.status_period_s");
  p.gantry_rest_period_s = c.get_double("vehicle.gantry_rest_period_s");
  p.gantry_move_period_s = c.get_double("vehicle.gantry_move_period_s");
  p.node_status_period_s = c.get_double("node.status_period_s");
  p.node_reading_period_s = c.get_double("node.reading_period_s");
  p.node_initial_records = static_cast<int>(c.get_int("node.initial_records"));
  p.node_records_per_visit = static_cast<int>(c.get_int("node.records_per_visit"));
  p.node_capacity_j = c.get_double("node.capacity_j");
  p.node_drain_w = c.get_double("node.drain_w");
  p.chunk_period_s = c.get_double("node.chunk_period_s");
  p.ack_timeout_s = c.get_double("node.ack_timeout_s");
  auto require = [](bool ok, const std::string& key, double value, const std::string& what) {
    if (!ok) {
      throw ipt::config::ConfigError(key + " = " + std::to_string(value) + ": expected " + what);
    }
  };
  require(p.travel_max_s >= p.travel_min_s, "vehicle.travel_max_s", p.travel_max_s, ">= vehicle.travel_min_s");
  require(p.distal_max_m >= p.distal_min_m, "vehicle.distal_max_m", p.distal_max_m, ">= vehicle.distal_min_m");
  require(p.cloud_particles <= p.particles, "vehicle.cloud_particles", p.cloud_particles, "<= vehicle.particles");
  return p;
}

FleetSim::FleetSim(SimParams params, std::mt19937_64& rng, std::int64_t start_ns)
    : p_(std::move(params)), rng_(rng), start_ns_(start_ns) {
  nodes_.resize(static_cast<std::size_t>(p_.nodes));
  for (int i = 0; i < p_.nodes; ++i) {
    Node& n = nodes_[static_cast<std::size_t>(i)];
    n.id = p_.node_prefix + std::to_string(i);
    n.soc = uniform(0.15, 0.95);
    n.rssi_dbm = uniform(-100.0, -70.0);
    n.loss = uniform(0.0, 0.2);
    // Charged by earlier visits, some long enough ago to be overdue.
    n.last_charge_ns = start_ns - static_cast<std::int64_t>(uniform(0.2, 9.0) * 86400.0 * 1e9);
    // Staggered so that 500 nodes do not all report in the same tick.
    n.next_status_s = uniform(0.0, std::min(1.0, p_.node_status_period_s));
    n.next_reading_s = uniform(0.0, p_.node_reading_period_s);
    for (int k = 0; k < p_.node_initial_records; ++k) {
      const std::int64_t taken = start_ns - static_cast<std::int64_t>((p_.node_initial_records - k) *
                                                                      p_.node_reading_period_s * 1e9);
      n.stored.push_back(make_record(n, taken));
    }
  }
  vehicles_.resize(static_cast<std::size_t>(p_.vehicles));
  for (int i = 0; i < p_.vehicles; ++i) {
    Vehicle& v = vehicles_[static_cast<std::size_t>(i)];
    v.id = p_.vehicle_prefix + std::to_string(i);
    v.gx = uniform(0.0, p_.workspace_m);
    v.gy = uniform(0.0, p_.workspace_m);
    v.state = VState::kTravel;
    v.state_until_s = uniform(0.0, std::max(0.1, p_.travel_min_s));
    v.mission.vehicle_id = v.id;
    v.next_status_s = uniform(0.0, p_.status_period_s);
  }
}

SoilRecord FleetSim::make_record(Node& n, std::int64_t taken_ns) {
  SoilRecord r;
  r.record_id = n.next_record_id++;
  r.taken_time_ns = taken_ns;
  r.volumetric_water_content = uniform(0.15, 0.40);
  r.soil_temperature_k = uniform(283.0, 298.0);
  r.bulk_conductivity_s_m = uniform(0.01, 0.12);
  return r;
}

double FleetSim::signal(double r, double h) const {
  const double s = 0.08 + 0.3 * h;
  return kIQuiescentA + kICoupledA * std::exp(-r * r / (2 * s * s));
}

int FleetSim::pick_node() {
  // The most depleted of a few free nodes: vehicles go where charging is due, without all
  // converging on the same global minimum.
  int best = -1;
  for (int k = 0; k < 8; ++k) {
    const int i = std::uniform_int_distribution<int>(0, p_.nodes - 1)(rng_);
    const Node& n = nodes_[static_cast<std::size_t>(i)];
    if (n.busy) continue;
    if (best < 0 || n.soc < nodes_[static_cast<std::size_t>(best)].soc) best = i;
  }
  return best;
}

void FleetSim::start_mission(Vehicle& v, double t, std::int64_t now_ns) {
  const int node = pick_node();
  if (node < 0) {  // every sampled node busy: drive around a little longer
    v.state_until_s = t + 1.0;
    return;
  }
  Node& n = nodes_[static_cast<std::size_t>(node)];
  n.busy = true;
  v.node = node;
  ++missions_started_;
  MissionUpdate m;
  m.vehicle_id = v.id;
  // mission_id is the start time in ns (idl/mission.idl), kept strictly increasing per vehicle.
  m.mission_id = static_cast<std::uint64_t>(std::max<std::int64_t>(now_ns, v.last_mission_id + 1));
  v.last_mission_id = static_cast<std::int64_t>(m.mission_id);
  m.command_id = ++v.mission_commands;
  m.node_id = n.id;
  m.phase = Phase::kAligning;
  m.target_energy_j = p_.target_energy_j;
  m.started_ns = now_ns;
  v.mission = m;
  v.has_mission = true;
  // The vehicle stops roughly above the node: the receiver is somewhere under the workspace.
  const double margin = 0.1 * p_.workspace_m;
  v.rx = uniform(margin, p_.workspace_m - margin);
  v.ry = uniform(margin, p_.workspace_m - margin);
  v.rh = uniform(p_.distal_min_m, p_.distal_max_m);
  v.particles.resize(static_cast<std::size_t>(p_.particles));
  const double w0 = 1.0 / p_.particles;
  for (Particle& q : v.particles) {
    q = Particle{uniform(0.0, p_.workspace_m), uniform(0.0, p_.workspace_m),
                 uniform(p_.distal_min_m, p_.distal_max_m), w0};
  }
  v.iteration = 0;
  v.fault = Fault::kNone;
  if (uniform(0.0, 1.0) < p_.failure_probability) {
    v.fault = static_cast<Fault>(std::uniform_int_distribution<int>(1, 3)(rng_));
    v.fault_at_reading = std::uniform_int_distribution<int>(1, 4)(rng_);
  }
  v.est_x = v.est_y = p_.workspace_m / 2;
  v.est_h = (p_.distal_min_m + p_.distal_max_m) / 2;
  v.spread = p_.workspace_m / std::sqrt(12.0);
  // The first reading is taken where the gantry already is.
  v.state = VState::kMeasuring;
  v.state_until_s = t + p_.settle_s + p_.reading_s;
  v.gantry_phase = kGantrySettled;
  v.next_status_s = t;  // publish at once
}

void FleetSim::measure(Vehicle& v, double t, std::int64_t now_ns, Sink& sink) {
  MissionUpdate& m = v.mission;
  const int reading_no = static_cast<int>(m.readings) + 1;
  if (v.fault == Fault::kSensorSilent && reading_no >= v.fault_at_reading) {
    finish(v, Phase::kFailed, "sensor silent: no TransmitterSample for 3.0 s", now_ns, sink);
    return;
  }
  const double r_true = std::hypot(v.gx - v.rx, v.gy - v.ry);
  const double z = signal(r_true, v.rh) + std::normal_distribution<double>(0.0, p_.signal_noise_a)(rng_);
  // Likelihood a little wider than the noise: the model is never exact.
  const double sigma = std::max(0.02, 3 * p_.signal_noise_a);
  double sum = 0;
  for (Particle& q : v.particles) {
    const double e = z - signal(std::hypot(v.gx - q.x, v.gy - q.y), q.h);
    q.w *= std::exp(-e * e / (2 * sigma * sigma)) + 1e-12;
    sum += q.w;
  }
  double mx = 0, my = 0, mh = 0, w2 = 0;
  const Particle* best = &v.particles.front();
  for (Particle& q : v.particles) {
    q.w /= sum;
    mx += q.w * q.x;
    my += q.w * q.y;
    mh += q.w * q.h;
    w2 += q.w * q.w;
    if (q.w > best->w) best = &q;
  }
  double vx = 0, vy = 0, vh = 0;
  for (const Particle& q : v.particles) {
    vx += q.w * (q.x - mx) * (q.x - mx);
    vy += q.w * (q.y - my) * (q.y - my);
    vh += q.w * (q.h - mh) * (q.h - mh);
  }
  m.readings = static_cast<std::uint32_t>(reading_no);
  v.spread = std::sqrt((vx + vy) / 2);
  v.est_x = best->x;
  v.est_y = best->y;
  v.est_h = best->h;
  const double ess = 1.0 / w2;
  const bool at_estimate = std::hypot(v.gx - v.est_x, v.gy - v.est_y) < 0.005;
  const bool converged = v.spread < p_.converge_spread_m && at_estimate;

  EstimateUpdate e;
  e.vehicle_id = v.id;
  e.mission_id = m.mission_id;
  e.iteration = v.iteration;
  e.moves = m.moves;
  e.readings = m.readings;
  e.best_x_m = best->x;
  e.best_y_m = best->y;
  e.best_h_m = best->h;
  e.mean_x_m = mx;
  e.mean_y_m = my;
  e.mean_h_m = mh;
  // The mode as the estimator defines it: the weighted mean of the particles within 2 cm of the
  // best one, and their mass.
  {
    double sw = 0, sx = 0, sy = 0, sh = 0;
    for (const Particle& q : v.particles) {
      if (std::hypot(q.x - best->x, q.y - best->y) > 0.02) continue;
      sw += q.w;
      sx += q.w * q.x;
      sy += q.w * q.y;
      sh += q.w * q.h;
    }
    if (sw > 0) {
      e.mode_x_m = sx / sw;
      e.mode_y_m = sy / sw;
      e.mode_h_m = sh / sw;
      e.mode_mass = sw;
    }
  }
  e.spread_m = v.spread;
  e.spread_h_m = std::sqrt(vh);
  e.effective_sample_size = ess;
  e.converged = converged;
  e.next_x_m = best->x;
  e.next_y_m = best->y;
  e.planner = "mls";
  e.run_state = converged ? kRunConverged : kRunRunning;
  e.source_time_ns = now_ns;

  CloudUpdate c;
  c.vehicle_id = v.id;
  c.mission_id = m.mission_id;
  c.iteration = v.iteration;
  c.gantry_x_m = v.gx;
  c.gantry_y_m = v.gy;
  std::vector<ParticleF> all;
  all.reserve(v.particles.size());
  for (const Particle& q : v.particles) {
    all.push_back(ParticleF{static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.h),
                            static_cast<float>(q.w)});
  }
  c.particles = thin_cloud(all, p_.cloud_particles);
  c.source_time_ns = now_ns;
  m.estimate_x_m = v.est_x;
  m.estimate_y_m = v.est_y;
  m.estimate_h_m = v.est_h;
  m.estimate_spread_m = v.spread;
  ++v.iteration;

  // Systematic resampling with a little jitter when the weights degenerate (the paper's SIR).
  if (ess < 0.5 * static_cast<double>(v.particles.size())) {
    const std::size_t n = v.particles.size();
    std::vector<Particle> next(n);
    const double step = 1.0 / static_cast<double>(n);
    double u = uniform(0.0, step);
    double cum = v.particles[0].w;
    std::size_t j = 0;
    std::normal_distribution<double> jitter_xy(0.0, 0.004), jitter_h(0.0, 0.002);
    for (std::size_t i = 0; i < n; ++i) {
      while (u > cum && j + 1 < n) cum += v.particles[++j].w;
      Particle q = v.particles[j];
      q.x = std::clamp(q.x + jitter_xy(rng_), 0.0, p_.workspace_m);
      q.y = std::clamp(q.y + jitter_xy(rng_), 0.0, p_.workspace_m);
      q.h = std::clamp(q.h + jitter_h(rng_), p_.distal_min_m, p_.distal_max_m);
      q.w = step;
      next[i] = q;
      u += step;
    }
    v.particles.swap(next);
  }

  sink.publish(e);
  sink.publish(c);
  if (converged) {
    m.phase = Phase::kCharging;
    v.state = VState::kCharging;
    v.state_until_s = t + p_.charge_timeout_s;
    publish_status(v, now_ns, sink);
    return;
  }
  if (reading_no >= p_.max_readings) {
    EstimateUpdate f = e;
    f.run_state = kRunFailed;
    f.fault_text = "no convergence after " + std::to_string(reading_no) + " readings";
    sink.publish(f);
    finish(v, Phase::kFailed, f.fault_text, now_ns, sink);
    return;
  }
  if (v.fault == Fault::kMoveRefused && reading_no >= v.fault_at_reading) {
    publish_gantry(v, kGantrySettled, now_ns, sink);
    finish(v, Phase::kFailed, "gantry refused MOVE_TO: target outside the workspace", now_ns, sink);
    return;
  }
  v.tx = v.est_x;
  v.ty = v.est_y;
  v.move_len_m = std::hypot(v.tx - v.gx, v.ty - v.gy);
  ++v.command_id;
  ++m.moves;
  v.state = VState::kMoving;
  v.gantry_phase = kGantryMoving;
  v.next_gantry_s = t;
  (void)t;
}

void FleetSim::finish(Vehicle& v, Phase outcome, const std::string& error, std::int64_t now_ns, Sink& sink) {
  MissionUpdate& m = v.mission;
  m.phase = outcome;
  m.ended_ns = now_ns;
  m.duration_s = static_cast<double>(now_ns - m.started_ns) * 1e-9;
  m.error_text = error;
  m.received_power_w = 0;
  if (outcome == Phase::kDone) {
    m.result = m.records_collected > 0 ? "aligned+charged+collected" : "aligned+charged";
  } else {
    m.result = m.energy_delivered_j > 0 ? "charged partially" : "not aligned";
  }
  Node& n = nodes_[static_cast<std::size_t>(v.node)];
  n.busy = false;
  n.rect_v = 0;
  if (outcome == Phase::kDone) n.last_charge_ns = now_ns;
  publish_node(n, now_ns, sink);
  MissionTruth truth{v.id, m.mission_id, m.node_id, outcome, v.rx, v.ry,
                     std::hypot(m.estimate_x_m - v.rx, m.estimate_y_m - v.ry)};
  finished_.push_back(truth);
  ++v.missions_done;
  v.gantry_phase = kGantrySettled;
  v.state = VState::kTravel;
  v.state_until_s = t_s(now_ns) + uniform(p_.travel_min_s, p_.travel_max_s);
  publish_status(v, now_ns, sink);
}

void FleetSim::publish_status(Vehicle& v, std::int64_t now_ns, Sink& sink) {
  if (!v.has_mission) return;
  v.mission.gantry_x_m = v.gx;
  v.mission.gantry_y_m = v.gy;
  if (!phase_terminal(v.mission.phase)) {
    v.mission.duration_s = static_cast<double>(now_ns - v.mission.started_ns) * 1e-9;
  }
  v.mission.source_time_ns = now_ns;
  sink.publish(v.mission);
  v.next_status_s = t_s(now_ns) + p_.status_period_s;
}

void FleetSim::publish_gantry(Vehicle& v, int phase, std::int64_t now_ns, Sink& sink) {
  GantryUpdate g;
  g.vehicle_id = v.id;
  g.phase = phase;
  g.x_m = v.gx;
  g.y_m = v.gy;
  g.speed_m_s = phase == kGantryMoving ? p_.gantry_speed_m_s : 0.0;
  g.command_id = v.command_id;
  g.command_result = phase == kGantryMoving ? kCommandAccepted : kCommandCompleted;
  g.workspace_x_m = p_.workspace_m;
  g.workspace_y_m = p_.workspace_m;
  g.driver = "sim";
  g.source_time_ns = now_ns;
  if (phase == kGantryFault) {
    g.fault_code = 1;
    g.fault_text = "ALARM:1 hard limit triggered";
    g.command_result = kCommandFailed;
  }
  sink.publish(g);
  v.next_gantry_s = t_s(now_ns) + (phase == kGantryMoving ? p_.gantry_move_period_s : p_.gantry_rest_period_s);
}

void FleetSim::publish_node(Node& n, std::int64_t now_ns, Sink& sink) {
  NodeStatusUpdate s;
  s.node_id = n.id;
  s.state_of_charge = n.soc;
  s.battery_voltage_v = 3.3 + 0.9 * n.soc;
  s.rectified_voltage_v = n.rect_v;
  s.stored_records = static_cast<std::uint32_t>(n.stored.size());
  s.last_charge_time_ns = n.last_charge_ns;
  s.link_rssi_dbm = n.rssi_dbm;
  s.link_loss_ratio = n.loss;
  s.last_heard_ns = now_ns;
  s.source_time_ns = now_ns;
  sink.publish(s);
  n.next_status_s = t_s(now_ns) + p_.node_status_period_s;
}

void FleetSim::send_chunk(Node& n, std::vector<SoilRecord> records, double t, std::int64_t now_ns, Sink& sink) {
  NodeDataUpdate d;
  d.node_id = n.id;
  d.chunk_id = n.next_chunk_id++;
  d.records = records;
  d.source_time_ns = now_ns;
  sink.publish(d);
  records_sent_ += records.size();
  n.unacked[d.chunk_id] = Chunk{d.chunk_id, std::move(records), t};
}

void FleetSim::on_ack(const NodeDataAckOut& ack) {
  for (Node& n : nodes_) {
    if (n.id != ack.node_id) continue;
    n.unacked.erase(ack.chunk_id);
    return;
  }
}

std::size_t FleetSim::unacked_chunks() const {
  std::size_t k = 0;
  for (const Node& n : nodes_) k += n.unacked.size();
  return k;
}

bool FleetSim::quota_done() const {
  if (p_.missions_per_vehicle <= 0) return false;
  for (const Vehicle& v : vehicles_) {
    if (v.missions_done < p_.missions_per_vehicle) return false;
  }
  return true;
}

void FleetSim::step(std::int64_t now_ns, Sink& sink) {
  const double t = t_s(now_ns);
  const double dt = std::max(0.0, t - last_t_);
  last_t_ = t;

  for (Node& n : nodes_) {
    n.soc = std::max(0.0, n.soc - p_.node_drain_w * dt / p_.node_capacity_j);
    if (t >= n.next_reading_s) {
      n.stored.push_back(make_record(n, now_ns));
      n.next_reading_s = t + p_.node_reading_period_s;
    }
    if (t >= n.next_status_s) publish_node(n, now_ns, sink);
    if (p_.ack_timeout_s > 0) {
      for (auto& [id, c] : n.unacked) {
        if (t - c.sent_s < p_.ack_timeout_s) continue;
        // The bridge's retry: same chunk, same records, until acknowledged.
        NodeDataUpdate d;
        d.node_id = n.id;
        d.chunk_id = c.chunk_id;
        d.records = c.records;
        d.source_time_ns = now_ns;
        sink.publish(d);
        c.sent_s = t;
      }
    }
  }

  for (Vehicle& v : vehicles_) {
    MissionUpdate& m = v.mission;
    switch (v.state) {
      case VState::kTravel:
        if (t >= v.state_until_s &&
            (p_.missions_per_vehicle <= 0 || v.missions_done < p_.missions_per_vehicle)) {
          start_mission(v, t, now_ns);
        }
        break;
      case VState::kMeasuring:
        if (t >= v.state_until_s) measure(v, t, now_ns, sink);
        break;
      case VState::kMoving: {
        const double dx = v.tx - v.gx, dy = v.ty - v.gy;
        const double dist = std::hypot(dx, dy);
        const double stepm = p_.gantry_speed_m_s * dt;
        if (v.fault == Fault::kGantryAlarm && static_cast<int>(m.moves) >= v.fault_at_reading &&
            dist < 0.5 * v.move_len_m) {
          publish_gantry(v, kGantryFault, now_ns, sink);
          finish(v, Phase::kFailed, "gantry fault: ALARM:1 hard limit triggered", now_ns, sink);
          break;
        }
        if (stepm >= dist) {
          v.gx = v.tx;
          v.gy = v.ty;
          m.path_m += dist;
          v.state = VState::kMeasuring;
          v.state_until_s = t + p_.settle_s + p_.reading_s;
          v.gantry_phase = kGantrySettled;
          publish_gantry(v, kGantrySettled, now_ns, sink);
        } else {
          v.gx += dx / dist * stepm;
          v.gy += dy / dist * stepm;
          m.path_m += stepm;
          if (t >= v.next_gantry_s) publish_gantry(v, kGantryMoving, now_ns, sink);
        }
        break;
      }
      case VState::kCharging: {
        Node& n = nodes_[static_cast<std::size_t>(v.node)];
        if (t >= v.state_until_s) {
          // The mission's charging timeout: the estimate converged somewhere the receiver is not.
          char text[160];
          std::snprintf(text, sizeof text, "target energy %.1f J not reached within %.1f s (%.1f J)",
                        m.target_energy_j, p_.charge_timeout_s, m.energy_delivered_j);
          finish(v, Phase::kFailed, text, now_ns, sink);
          break;
        }
        const double err = std::hypot(v.gx - v.rx, v.gy - v.ry);
        const double coupling = std::exp(-err * err / (2 * 0.1 * 0.1));
        const double power_w = p_.charge_power_w * coupling * (1.0 + 0.02 * std::normal_distribution<double>()(rng_));
        m.received_power_w = power_w;
        m.efficiency = 0.75 * coupling;
        m.energy_delivered_j += power_w * dt;
        n.soc = std::min(1.0, n.soc + power_w * dt / p_.node_capacity_j);
        n.rect_v = 12.0 * coupling;
        if (m.energy_delivered_j >= m.target_energy_j) {
          m.energy_delivered_j = m.target_energy_j;
          n.last_charge_ns = now_ns;
          n.rect_v = 0;
          m.phase = Phase::kCollecting;
          v.state = VState::kCollecting;
          v.records_left = std::min<int>(p_.node_records_per_visit, static_cast<int>(n.stored.size()));
          v.next_chunk_s = t;
          publish_node(n, now_ns, sink);
          publish_status(v, now_ns, sink);
        }
        break;
      }
      case VState::kCollecting: {
        Node& n = nodes_[static_cast<std::size_t>(v.node)];
        if (v.records_left <= 0) {
          finish(v, Phase::kDone, "", now_ns, sink);
          break;
        }
        if (t >= v.next_chunk_s) {
          const int k = std::min(16, v.records_left);
          std::vector<SoilRecord> chunk(n.stored.begin(), n.stored.begin() + k);
          n.stored.erase(n.stored.begin(), n.stored.begin() + k);
          v.records_left -= k;
          m.records_collected += static_cast<std::uint32_t>(k);
          send_chunk(n, std::move(chunk), t, now_ns, sink);
          v.next_chunk_s = t + p_.chunk_period_s;
        }
        break;
      }
    }
    if (v.state == VState::kMoving) {
      // published above at the move rate
    } else if (t >= v.next_gantry_s) {
      publish_gantry(v, kGantrySettled, now_ns, sink);
    }
    if (t >= v.next_status_s) publish_status(v, now_ns, sink);
  }
}

std::string FleetSim::truth_json() const {
  nlohmann::json j;
  j["missions_started"] = missions_started_;
  j["records_sent"] = records_sent_;
  j["unacked_chunks"] = unacked_chunks();
  nlohmann::json ms = nlohmann::json::array();
  for (const MissionTruth& m : finished_) {
    ms.push_back({{"vehicle_id", m.vehicle_id},
                  {"mission_id", std::to_string(m.mission_id)},
                  {"node_id", m.node_id},
                  {"outcome", phase_name(m.outcome)},
                  {"true_x_m", m.true_x_m},
                  {"true_y_m", m.true_y_m},
                  {"error_m", m.error_m}});
  }
  j["missions"] = std::move(ms);
  nlohmann::json nodes = nlohmann::json::object();
  for (const Node& n : nodes_) nodes[n.id] = {{"records_made", n.next_record_id - 1}, {"stored", n.stored.size()}};
  j["nodes"] = std::move(nodes);
  return j.dump(1);
}

}  // namespace ipt::fleet
