// `ipt-fleet status`: the dashboard's fleet table as text. Rows come from the monitor's JSON API
// (live: phases, online flags) or, with --db, from the history file (last mission per vehicle).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "ipt/fleet/store.hpp"

namespace ipt::fleet {

// `vehicles` is the body of GET /api/vehicles; `nodes` of GET /api/nodes (may be null).
std::string format_fleet_table(const nlohmann::json& vehicles, const nlohmann::json& nodes);

// The same shapes built from the history file (vehicles marked online=null: unknown offline).
nlohmann::json vehicles_from_store(const Store& store, std::int64_t now_ns);
nlohmann::json nodes_from_store(const Store& store, std::int64_t now_ns, double charge_due_soc,
                                double charge_due_age_s);

}  // namespace ipt::fleet
