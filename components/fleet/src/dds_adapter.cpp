#include "ipt/fleet/dds_adapter.hpp"

namespace ipt::fleet {

// The fleet core's mirrors of the IDL enums (records.hpp) are the generated values.
static_assert(wire::kGantryUnknown == ipt::msg::GANTRY_UNKNOWN && wire::kGantrySettled == ipt::msg::GANTRY_SETTLED &&
              wire::kGantryMoving == ipt::msg::GANTRY_MOVING && wire::kGantryHoming == ipt::msg::GANTRY_HOMING &&
              wire::kGantryFault == ipt::msg::GANTRY_FAULT);
static_assert(wire::kCommandNone == ipt::msg::COMMAND_NONE && wire::kCommandAccepted == ipt::msg::COMMAND_ACCEPTED &&
              wire::kCommandCompleted == ipt::msg::COMMAND_COMPLETED &&
              wire::kCommandRefused == ipt::msg::COMMAND_REFUSED && wire::kCommandFailed == ipt::msg::COMMAND_FAILED &&
              wire::kCommandCancelled == ipt::msg::COMMAND_CANCELLED);
static_assert(wire::kRunIdle == ipt::msg::ALIGNMENT_IDLE && wire::kRunRunning == ipt::msg::ALIGNMENT_RUNNING &&
              wire::kRunConverged == ipt::msg::ALIGNMENT_CONVERGED && wire::kRunFailed == ipt::msg::ALIGNMENT_FAILED &&
              wire::kRunCancelled == ipt::msg::ALIGNMENT_CANCELLED);
static_assert(static_cast<int>(Phase::kIdle) == ipt::msg::MISSION_IDLE &&
              static_cast<int>(Phase::kAligning) == ipt::msg::MISSION_ALIGNING &&
              static_cast<int>(Phase::kCharging) == ipt::msg::MISSION_CHARGING &&
              static_cast<int>(Phase::kCollecting) == ipt::msg::MISSION_COLLECTING &&
              static_cast<int>(Phase::kCharacterizing) == ipt::msg::MISSION_CHARACTERIZING &&
              static_cast<int>(Phase::kDone) == ipt::msg::MISSION_DONE &&
              static_cast<int>(Phase::kFailed) == ipt::msg::MISSION_FAILED &&
              static_cast<int>(Phase::kAborted) == ipt::msg::MISSION_ABORTED);

MissionUpdate to_record(const ipt::msg::MissionStatus& s) {
  MissionUpdate m;
  m.vehicle_id = s.vehicle_id().to_string();
  m.mission_id = s.mission_id();
  m.command_id = s.command_id();
  m.node_id = s.node_id().to_string();
  m.phase = static_cast<Phase>(static_cast<int>(s.phase()));
  m.moves = s.moves();
  m.readings = s.readings();
  m.estimate_x_m = s.estimate().x_m();
  m.estimate_y_m = s.estimate().y_m();
  m.estimate_h_m = s.estimate_h_m();
  m.estimate_spread_m = s.estimate_spread_m();
  m.gantry_x_m = s.gantry_pose().x_m();
  m.gantry_y_m = s.gantry_pose().y_m();
  m.energy_delivered_j = s.energy_delivered_j();
  m.target_energy_j = s.target_energy_j();
  m.received_power_w = s.received_power_w();
  m.efficiency = s.efficiency();
  m.records_collected = s.records_collected();
  m.started_ns = s.started_ns();
  m.ended_ns = s.ended_ns();
  m.duration_s = s.duration_s();
  m.path_m = s.path_m();
  m.result = s.result().to_string();
  m.error_text = s.error_text().to_string();
  m.source_time_ns = s.meta().source_time_ns();
  return m;
}

EstimateUpdate to_record(const ipt::msg::AlignmentEstimate& s) {
  EstimateUpdate e;
  e.vehicle_id = s.vehicle_id().to_string();
  e.mission_id = s.mission_id();
  e.iteration = s.iteration();
  e.moves = s.moves();
  e.readings = s.readings();
  e.best_x_m = s.best_x_m();
  e.best_y_m = s.best_y_m();
  e.best_h_m = s.best_h_m();
  e.mean_x_m = s.mean_x_m();
  e.mean_y_m = s.mean_y_m();
  e.mean_h_m = s.mean_h_m();
  e.mode_x_m = s.mode_x_m();
  e.mode_y_m = s.mode_y_m();
  e.mode_h_m = s.mode_h_m();
  e.mode_mass = s.mode_mass();
  e.spread_m = s.spread_m();
  e.spread_h_m = s.spread_h_m();
  e.effective_sample_size = s.effective_sample_size();
  e.converged = s.converged();
  e.next_x_m = s.next_pose().x_m();
  e.next_y_m = s.next_pose().y_m();
  e.planner = s.planner().to_string();
  e.run_state = static_cast<int>(s.run_state());
  e.fault_text = s.fault_text().to_string();
  e.source_time_ns = s.meta().source_time_ns();
  return e;
}

CloudUpdate to_record(const ipt::msg::ParticleCloud& s) {
  CloudUpdate c;
  c.vehicle_id = s.vehicle_id().to_string();
  c.mission_id = s.mission_id();
  c.iteration = s.iteration();
  c.gantry_x_m = s.gantry_pose().x_m();
  c.gantry_y_m = s.gantry_pose().y_m();
  c.particles.reserve(s.particles().size());
  for (const auto& p : s.particles()) c.particles.push_back(ParticleF{p.x_m(), p.y_m(), p.h_m(), p.weight()});
  c.source_time_ns = s.meta().source_time_ns();
  return c;
}

GantryUpdate to_record(const ipt::msg::GantryState& s) {
  GantryUpdate g;
  g.vehicle_id = s.vehicle_id().to_string();
  g.phase = static_cast<int>(s.phase());
  g.x_m = s.pose().x_m();
  g.y_m = s.pose().y_m();
  g.speed_m_s = s.speed_m_s();
  g.command_id = s.command_id();
  g.command_result = static_cast<int>(s.command_result());
  g.workspace_x_m = s.workspace_max().x_m();
  g.workspace_y_m = s.workspace_max().y_m();
  g.fault_code = s.fault_code();
  g.fault_text = s.fault_text().to_string();
  g.driver = s.driver().to_string();
  g.source_time_ns = s.meta().source_time_ns();
  return g;
}

NodeStatusUpdate to_record(const ipt::msg::NodeStatus& s) {
  NodeStatusUpdate n;
  n.node_id = s.node_id().to_string();
  n.battery_voltage_v = s.battery_voltage_v();
  n.state_of_charge = s.state_of_charge();
  n.rectified_voltage_v = s.rectified_voltage_v();
  n.stored_records = s.stored_records();
  n.last_charge_time_ns = s.last_charge_time_ns();
  n.link_rssi_dbm = s.link_rssi_dbm();
  n.link_loss_ratio = s.link_loss_ratio();
  n.last_heard_ns = s.last_heard_ns();
  n.source_time_ns = s.meta().source_time_ns();
  return n;
}

NodeDataUpdate to_record(const ipt::msg::NodeData& s) {
  NodeDataUpdate d;
  d.node_id = s.node_id().to_string();
  d.chunk_id = s.chunk_id();
  for (const auto& r : s.records()) {
    d.records.push_back(SoilRecord{r.record_id(), r.taken_time_ns(), r.volumetric_water_content(),
                                   r.soil_temperature_k(), r.bulk_conductivity_s_m()});
  }
  d.source_time_ns = s.meta().source_time_ns();
  return d;
}

NodeDataAckOut to_record(const ipt::msg::NodeDataAck& s) {
  return NodeDataAckOut{s.node_id().to_string(), s.chunk_id(), s.last_record_id()};
}

void to_msg(const MissionUpdate& r, ipt::msg::MissionStatus& s) {
  s.vehicle_id(r.vehicle_id);
  s.mission_id(r.mission_id);
  s.command_id(r.command_id);
  s.node_id(r.node_id);
  s.phase(static_cast<ipt::msg::MissionPhase>(static_cast<int>(r.phase)));
  s.moves(r.moves);
  s.readings(r.readings);
  s.estimate().x_m(r.estimate_x_m);
  s.estimate().y_m(r.estimate_y_m);
  s.estimate_h_m(r.estimate_h_m);
  s.estimate_spread_m(r.estimate_spread_m);
  s.gantry_pose().x_m(r.gantry_x_m);
  s.gantry_pose().y_m(r.gantry_y_m);
  s.energy_delivered_j(r.energy_delivered_j);
  s.target_energy_j(r.target_energy_j);
  s.received_power_w(r.received_power_w);
  s.efficiency(r.efficiency);
  s.records_collected(r.records_collected);
  s.started_ns(r.started_ns);
  s.ended_ns(r.ended_ns);
  s.duration_s(r.duration_s);
  s.path_m(r.path_m);
  s.result(r.result.substr(0, 64));
  s.error_text(r.error_text.substr(0, 256));
}

void to_msg(const EstimateUpdate& r, ipt::msg::AlignmentEstimate& s) {
  s.vehicle_id(r.vehicle_id);
  s.mission_id(r.mission_id);
  s.iteration(r.iteration);
  s.moves(r.moves);
  s.readings(r.readings);
  s.best_x_m(r.best_x_m);
  s.best_y_m(r.best_y_m);
  s.best_h_m(r.best_h_m);
  s.mean_x_m(r.mean_x_m);
  s.mean_y_m(r.mean_y_m);
  s.mean_h_m(r.mean_h_m);
  s.mode_x_m(r.mode_x_m);
  s.mode_y_m(r.mode_y_m);
  s.mode_h_m(r.mode_h_m);
  s.mode_mass(r.mode_mass);
  s.spread_m(r.spread_m);
  s.spread_h_m(r.spread_h_m);
  s.effective_sample_size(r.effective_sample_size);
  s.converged(r.converged);
  s.next_pose().x_m(r.next_x_m);
  s.next_pose().y_m(r.next_y_m);
  s.planner(r.planner.substr(0, 32));
  s.run_state(static_cast<ipt::msg::AlignmentRunState>(r.run_state));
  s.fault_text(r.fault_text.substr(0, 128));
}

void to_msg(const CloudUpdate& r, ipt::msg::ParticleCloud& s) {
  s.vehicle_id(r.vehicle_id);
  s.mission_id(r.mission_id);
  s.iteration(r.iteration);
  s.gantry_pose().x_m(r.gantry_x_m);
  s.gantry_pose().y_m(r.gantry_y_m);
  s.particles().clear();
  const std::size_t n = std::min<std::size_t>(r.particles.size(), 2000);
  s.particles().reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    ipt::msg::Particle p;
    p.x_m(r.particles[i].x_m);
    p.y_m(r.particles[i].y_m);
    p.h_m(r.particles[i].h_m);
    p.weight(r.particles[i].weight);
    s.particles().push_back(p);
  }
}

void to_msg(const GantryUpdate& r, ipt::msg::GantryState& s) {
  s.vehicle_id(r.vehicle_id);
  s.phase(static_cast<ipt::msg::GantryPhase>(r.phase));
  s.pose().x_m(r.x_m);
  s.pose().y_m(r.y_m);
  s.speed_m_s(r.speed_m_s);
  s.command_id(r.command_id);
  s.command_result(static_cast<ipt::msg::GantryCommandResult>(r.command_result));
  s.workspace_max().x_m(r.workspace_x_m);
  s.workspace_max().y_m(r.workspace_y_m);
  s.fault_code(r.fault_code);
  s.fault_text(r.fault_text.substr(0, 128));
  s.driver(r.driver.substr(0, 32));
  s.ready(s.phase() != ipt::msg::GANTRY_FAULT);  // the simulated fleet's gantries start at once
}

void to_msg(const NodeStatusUpdate& r, ipt::msg::NodeStatus& s) {
  s.node_id(r.node_id);
  s.battery_voltage_v(r.battery_voltage_v);
  s.state_of_charge(r.state_of_charge);
  s.rectified_voltage_v(r.rectified_voltage_v);
  s.stored_records(r.stored_records);
  s.last_charge_time_ns(r.last_charge_time_ns);
  s.link_rssi_dbm(r.link_rssi_dbm);
  s.link_loss_ratio(r.link_loss_ratio);
  s.last_heard_ns(r.last_heard_ns);
}

void to_msg(const NodeDataUpdate& r, ipt::msg::NodeData& s) {
  s.node_id(r.node_id);
  s.chunk_id(r.chunk_id);
  s.records().clear();
  for (std::size_t i = 0; i < std::min<std::size_t>(r.records.size(), 16); ++i) {
    const SoilRecord& x = r.records[i];
    ipt::msg::SoilReading m;
    m.record_id(x.record_id);
    m.taken_time_ns(x.taken_time_ns);
    m.volumetric_water_content(x.volumetric_water_content);
    m.soil_temperature_k(x.soil_temperature_k);
    m.bulk_conductivity_s_m(x.bulk_conductivity_s_m);
    s.records().push_back(m);
  }
}

void to_msg(const NodeDataAckOut& r, const std::string& acker_id, ipt::msg::NodeDataAck& s) {
  s.node_id(r.node_id);
  s.chunk_id(r.chunk_id);
  s.last_record_id(r.last_record_id);
  s.acker_id(acker_id.substr(0, 32));
}

}  // namespace ipt::fleet
