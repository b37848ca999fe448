#include "ipt/fleet/status_view.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace ipt::fleet {

namespace {
std::string s(const nlohmann::json& j, const char* key, const std::string& def = "-") {
  if (!j.is_object() || !j.contains(key) || j[key].is_null()) return def;
  if (j[key].is_string()) return j[key].get<std::string>();
  return j[key].dump();
}
double d(const nlohmann::json& j, const char* key, double def = 0) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return def;
  return j[key].get<double>();
}
std::string age(double age_s) {
  if (age_s < 0) return "never";
  if (age_s < 120) return fmt::format("{:.0f} s", age_s);
  if (age_s < 7200) return fmt::format("{:.0f} min", age_s / 60);
  if (age_s < 172800) return fmt::format("{:.1f} h", age_s / 3600);
  return fmt::format("{:.1f} d", age_s / 86400);
}
}  // namespace

std::string format_fleet_table(const nlohmann::json& vehicles, const nlohmann::json& nodes) {
  std::string out;
  const nlohmann::json& vs = vehicles.contains("vehicles") ? vehicles["vehicles"] : nlohmann::json::array();
  out += fmt::format("{:<14} {:<7} {:<11} {:<12} {:>5} {:>9} {:>15} {:>7}  {}\n", "VEHICLE", "LINK",
                     "PHASE", "NODE", "READS", "SPREAD_MM", "ENERGY_J", "AGE", "RESULT / ERROR");
  for (const nlohmann::json& v : vs) {
    const nlohmann::json& m = v.contains("mission") ? v["mission"] : nlohmann::json();
    const std::string link = v["online"].is_null() ? "?" : (v["online"].get<bool>() ? "online" : "offline");
    std::string note = s(m, "error_text", "");
    if (note.empty()) note = s(m, "result", "");
    out += fmt::format("{:<14} {:<7} {:<11} {:<12} {:>5} {:>9.1f} {:>7.1f}/{:<7.1f} {:>7}  {}\n",
                       s(v, "vehicle_id"), link, s(v, "phase"), s(m, "node_id"), s(m, "readings"),
                       d(m, "estimate_spread_m") * 1000.0, d(m, "energy_delivered_j"),
                       d(m, "target_energy_j"), age(d(v, "age_s", -1)), note);
  }
  out += fmt::format("{} vehicles\n", vs.size());
  if (nodes.is_object() && nodes.contains("nodes")) {
    out += fmt::format("\n{:<12} {:>6} {:>6} {:>10} {:>8} {:<16} {:>7}\n", "NODE", "SOC", "BAT_V",
                       "LAST_CHRG", "RECORDS", "CHARGE DUE", "STORED");
    for (const nlohmann::json& n : nodes["nodes"]) {
      const bool due = n.value("charge_due", false);
      out += fmt::format("{:<12} {:>5.0f}% {:>6.2f} {:>10} {:>8} {:<16} {:>7}\n", s(n, "node_id"),
                         d(n, "state_of_charge") * 100.0, d(n, "battery_voltage_v"),
                         age(d(n, "last_charge_age_s", -1)), s(n, "records_stored"),
                         due ? "DUE: " + s(n, "charge_due_reason", "") : "no", s(n, "stored_records"));
    }
    out += fmt::format("{} nodes, {} due for charging\n", s(nodes, "total"), s(nodes, "charge_due"));
  }
  return out;
}

nlohmann::json vehicles_from_store(const Store& store, std::int64_t now_ns) {
  nlohmann::json arr = nlohmann::json::array();
  for (const MissionUpdate& m : store.latest_mission_per_vehicle()) {
    arr.push_back({{"vehicle_id", m.vehicle_id},
                   {"online", nullptr},
                   {"phase", phase_name(m.phase)},
                   {"age_s", m.received_ns ? (now_ns - m.received_ns) * 1e-9 : -1.0},
                   {"mission",
                    {{"node_id", m.node_id},
                     {"mission_id", std::to_string(m.mission_id)},
                     {"readings", m.readings},
                     {"estimate_spread_m", m.estimate_spread_m},
                     {"energy_delivered_j", m.energy_delivered_j},
                     {"target_energy_j", m.target_energy_j},
                     {"result", m.result},
                     {"error_text", m.error_text}}}});
  }
  return {{"vehicles", arr}};
}

nlohmann::json nodes_from_store(const Store& store, std::int64_t now_ns, double charge_due_soc,
                                double charge_due_age_s) {
  nlohmann::json arr = nlohmann::json::array();
  int due_count = 0;
  for (const NodeRow& r : store.nodes()) {
    std::string reason;
    if (r.status.source_time_ns != 0 && r.status.state_of_charge < charge_due_soc) {
      reason = "low charge";
    } else if (r.last_charge_ns == 0) {
      reason = "never charged";
    } else if ((now_ns - r.last_charge_ns) * 1e-9 > charge_due_age_s) {
      reason = "charge overdue";
    }
    due_count += reason.empty() ? 0 : 1;
    arr.push_back({{"node_id", r.status.node_id},
                   {"state_of_charge", r.status.state_of_charge},
                   {"battery_voltage_v", r.status.battery_voltage_v},
                   {"last_charge_age_s", r.last_charge_ns ? (now_ns - r.last_charge_ns) * 1e-9 : -1.0},
                   {"records_stored", r.records_stored},
                   {"stored_records", r.status.stored_records},
                   {"charge_due", !reason.empty()},
                   {"charge_due_reason", reason}});
  }
  return {{"nodes", arr}, {"total", arr.size()}, {"charge_due", due_count}};
}

}  // namespace ipt::fleet
