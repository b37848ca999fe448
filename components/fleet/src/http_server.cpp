#include "ipt/fleet/http_server.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>
#include <stdexcept>

#include "ipt/common/time.hpp"

namespace ipt::fleet {

namespace {

using nlohmann::json;

// Rejected before any lookup: ids are what the IDL allows (string<32>) in a safe alphabet.
bool valid_id(const std::string& id) {
  if (id.empty() || id.size() > 32) return false;
  return std::all_of(id.begin(), id.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == ':';
  });
}

bool parse_u64(const std::string& s, std::uint64_t& out) {
  if (s.empty() || s.size() > 20) return false;
  if (!std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); })) return false;
  try {
    std::size_t used = 0;
    const unsigned long long v = std::stoull(s, &used, 10);
    if (used != s.size()) return false;
    out = v;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

struct BadRequest : std::runtime_error {
  BadRequest(int status, const std::string& msg) : std::runtime_error(msg), status(status) {}
  int status;
};

int int_param(const httplib::Request& req, const char* name, int def, int min, int max) {
  if (!req.has_param(name)) return def;
  const std::string v = req.get_param_value(name);
  std::uint64_t u = 0;
  if (!parse_u64(v, u) || u < static_cast<std::uint64_t>(min) || u > static_cast<std::uint64_t>(max)) {
    throw BadRequest(400, std::string("parameter '") + name + "' must be an integer in [" +
                              std::to_string(min) + ", " + std::to_string(max) + "], got '" +
                              v.substr(0, 40) + "'");
  }
  return static_cast<int>(u);
}

std::string id_param(const std::string& value, const char* what) {
  if (!valid_id(value)) {
    throw BadRequest(400, std::string("malformed ") + what +
                              " (1-32 characters of A-Z a-z 0-9 - _ . :): '" + value.substr(0, 40) + "'");
  }
  return value;
}

void send_json(httplib::Response& res, const json& j, int status = 200) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  // Ids and parameters echoed in errors may hold any bytes: never let encoding throw.
  res.set_content(j.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

double r4(double v) { return std::round(v * 1e4) / 1e4; }

double age_s(std::int64_t now_ns, std::int64_t t_ns) {
  return t_ns == 0 ? -1.0 : r4(static_cast<double>(now_ns - t_ns) * 1e-9);
}

json mission_json(const MissionUpdate& m) {
  return json{{"vehicle_id", m.vehicle_id},
              {"mission_id", std::to_string(m.mission_id)},
              {"command_id", m.command_id},
              {"node_id", m.node_id},
              {"phase", phase_name(m.phase)},
              {"terminal", phase_terminal(m.phase)},
              {"moves", m.moves},
              {"readings", m.readings},
              {"estimate_x_m", r4(m.estimate_x_m)},
              {"estimate_y_m", r4(m.estimate_y_m)},
              {"estimate_h_m", r4(m.estimate_h_m)},
              {"estimate_spread_m", m.estimate_spread_m},
              {"gantry_x_m", r4(m.gantry_x_m)},
              {"gantry_y_m", r4(m.gantry_y_m)},
              {"energy_delivered_j", m.energy_delivered_j},
              {"target_energy_j", m.target_energy_j},
              {"received_power_w", m.received_power_w},
              {"efficiency", m.efficiency},
              {"records_collected", m.records_collected},
              {"started_ns", m.started_ns},
              {"ended_ns", m.ended_ns},
              {"duration_s", m.duration_s},
              {"path_m", m.path_m},
              {"result", m.result},
              {"error_text", m.error_text},
              {"source_time_ns", m.source_time_ns}};
}

json estimate_json(const EstimateUpdate& e) {
  return json{{"mission_id", std::to_string(e.mission_id)},
              {"iteration", e.iteration},
              {"moves", e.moves},
              {"readings", e.readings},
              {"best_x_m", r4(e.best_x_m)},
              {"best_y_m", r4(e.best_y_m)},
              {"best_h_m", r4(e.best_h_m)},
              {"mean_x_m", r4(e.mean_x_m)},
              {"mean_y_m", r4(e.mean_y_m)},
              {"mean_h_m", r4(e.mean_h_m)},
              {"mode_x_m", r4(e.mode_x_m)},
              {"mode_y_m", r4(e.mode_y_m)},
              {"mode_h_m", r4(e.mode_h_m)},
              {"mode_mass", e.mode_mass},
              {"spread_m", e.spread_m},
              {"spread_h_m", e.spread_h_m},
              {"effective_sample_size", e.effective_sample_size},
              {"converged", e.converged},
              {"next_x_m", r4(e.next_x_m)},
              {"next_y_m", r4(e.next_y_m)},
              {"planner", e.planner},
              {"run_state", run_state_name(e.run_state)},
              {"fault_text", e.fault_text},
              {"source_time_ns", e.source_time_ns}};
}

json gantry_json(const GantryUpdate& g) {
  return json{{"phase", gantry_phase_name(g.phase)},
              {"x_m", r4(g.x_m)},
              {"y_m", r4(g.y_m)},
              {"speed_m_s", g.speed_m_s},
              {"command_id", g.command_id},
              {"workspace_x_m", g.workspace_x_m},
              {"workspace_y_m", g.workspace_y_m},
              {"fault_code", g.fault_code},
              {"fault_text", g.fault_text},
              {"driver", g.driver},
              {"source_time_ns", g.source_time_ns}};
}

json vehicle_json(const VehicleView& v, std::int64_t now_ns, double offline_s) {
  json j{{"vehicle_id", v.vehicle_id},
         {"online", v.last_heard_ns != 0 && (now_ns - v.last_heard_ns) * 1e-9 < offline_s},
         {"last_heard_ns", v.last_heard_ns},
         {"age_s", age_s(now_ns, v.last_heard_ns)},
         {"phase", v.mission ? phase_name(v.mission->phase) : "IDLE"}};
  j["mission"] = v.mission ? mission_json(*v.mission) : json(nullptr);
  j["estimate"] = v.estimate ? estimate_json(*v.estimate) : json(nullptr);
  j["gantry"] = v.gantry ? gantry_json(*v.gantry) : json(nullptr);
  return j;
}

json node_json(const NodeView& n, std::int64_t now_ns, double offline_s) {
  const NodeStatusUpdate& s = n.status;
  return json{{"node_id", s.node_id},
              {"has_status", n.has_status},
              {"online", n.has_status && s.last_heard_ns != 0 &&
                             (now_ns - s.last_heard_ns) * 1e-9 < offline_s},
              {"battery_voltage_v", s.battery_voltage_v},
              {"state_of_charge", s.state_of_charge},
              {"rectified_voltage_v", s.rectified_voltage_v},
              {"stored_records", s.stored_records},
              {"last_charge_ns", n.last_charge_ns},
              {"last_charge_age_s", age_s(now_ns, n.last_charge_ns)},
              {"charge_due", n.charge_due},
              {"charge_due_reason", n.charge_due_reason},
              {"link_rssi_dbm", s.link_rssi_dbm},
              {"link_loss_ratio", s.link_loss_ratio},
              {"last_heard_ns", s.last_heard_ns},
              {"records_stored", n.records_stored},
              {"last_record_id", n.last_record_id},
              {"source_time_ns", s.source_time_ns}};
}

json cloud_json(const CloudRow& c, bool with_particles) {
  json j{{"iteration", c.iteration},
         {"time_ns", c.time_ns},
         {"gantry_x_m", r4(c.gantry_x_m)},
         {"gantry_y_m", r4(c.gantry_y_m)},
         {"particle_count", c.particles.size()}};
  if (with_particles) {
    json ps = json::array();
    for (const ParticleF& p : c.particles) {
      ps.push_back(json::array({r4(p.x_m), r4(p.y_m), r4(p.h_m), p.weight}));
    }
    j["particles"] = std::move(ps);  // [x_m, y_m, h_m, weight]
  }
  return j;
}

}  // namespace

HttpServer::HttpServer(MonitorCore& core, Metrics& metrics, HttpOptions options)
    : core_(core), metrics_(metrics), options_(std::move(options)),
      server_(std::make_unique<httplib::Server>()) {
  const int threads = std::max(1, options_.threads);
  server_->new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<size_t>(threads)); };
  server_->set_payload_max_length(64 * 1024);
  server_->set_read_timeout(5, 0);
  server_->set_write_timeout(5, 0);
  server_->set_keep_alive_timeout(5);
  routes();
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start() {
  if (options_.port == 0) {
    port_ = server_->bind_to_any_port(options_.bind_address);
  } else {
    port_ = server_->bind_to_port(options_.bind_address, options_.port) ? options_.port : -1;
  }
  if (port_ <= 0) {
    throw std::runtime_error("cannot listen on " + options_.bind_address + ":" +
                             std::to_string(options_.port) + " (address in use or not local)");
  }
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  spdlog::info("dashboard on http://{}:{}/", options_.bind_address, port_);
}

void HttpServer::stop() {
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

void HttpServer::routes() {
  httplib::Server& s = *server_;
  auto guarded = [this](auto fn) {
    return [this, fn](const httplib::Request& req, httplib::Response& res) {
      try {
        fn(req, res);
      } catch (const BadRequest& e) {
        send_json(res, json{{"error", e.what()}, {"status", e.status}}, e.status);
      } catch (const std::exception& e) {
        spdlog::warn("HTTP {} {} failed: {}", req.method, req.path, e.what());
        send_json(res, json{{"error", std::string("internal error: ") + e.what()}, {"status", 500}}, 500);
      }
    };
  };

  s.set_logger([this](const httplib::Request&, const httplib::Response& res) {
    metrics_.http_request(res.status);
  });
  s.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    json j{{"error", res.status == 404 ? "no such resource: " + req.path.substr(0, 80)
                                       : std::string("request failed")},
           {"status", res.status}};
    res.set_content(j.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
    return httplib::Server::HandlerResponse::Handled;
  }));
  s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    send_json(res, json{{"error", "internal error"}, {"status", 500}}, 500);
  });

  auto method_not_allowed = [](const httplib::Request& req, httplib::Response& res) {
    res.set_header("Allow", "GET");
    send_json(res, json{{"error", "method " + req.method + " not allowed; the API is read-only (GET)"},
                        {"status", 405}},
              405);
  };
  s.Post(".*", method_not_allowed);
  s.Put(".*", method_not_allowed);
  s.Delete(".*", method_not_allowed);
  s.Patch(".*", method_not_allowed);

  // Static dashboard.
  auto asset = [](const std::string& path, httplib::Response& res) {
    const WebAsset* a = find_web_asset(path);
    if (a == nullptr) return false;
    res.set_content(a->body, a->content_type);
    res.set_header("Cache-Control", "no-cache");
    return true;
  };
  s.Get("/", [asset](const httplib::Request&, httplib::Response& res) { asset("/index.html", res); });
  s.Get(R"(/(index\.html|app\.js|style\.css))", [asset](const httplib::Request& req, httplib::Response& res) {
    asset(req.path, res);
  });

  s.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    send_json(res, json{{"status", "ok"}});
  });

  s.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(metrics_.render(), "text/plain; version=0.0.4");
  });

  s.Get("/api/summary", guarded([this](const httplib::Request&, httplib::Response& res) {
    const std::int64_t now = ipt::time::now_ns();
    const std::vector<VehicleView> vs = core_.vehicles();
    std::map<std::string, int> phases;
    for (const VehicleView& v : vs) ++phases[v.mission ? phase_name(v.mission->phase) : "IDLE"];
    send_json(res, json{{"now_ns", now},
                        {"version", core_.version()},
                        {"title", options_.title},
                        {"poll_period_s", options_.poll_period_s},
                        {"vehicles", vs.size()},
                        {"vehicle_phases", phases},
                        {"nodes", core_.node_count()},
                        {"nodes_charge_due", core_.charge_due_count(now)},
                        {"missions_stored", core_.store().count("missions")},
                        {"soil_records_stored", core_.store().count("soil")},
                        {"database", core_.store().path_name()}});
  }));

  s.Get("/api/vehicles", guarded([this](const httplib::Request&, httplib::Response& res) {
    const std::int64_t now = ipt::time::now_ns();
    json arr = json::array();
    for (const VehicleView& v : core_.vehicles()) {
      arr.push_back(vehicle_json(v, now, core_.limits().vehicle_offline_s));
    }
    send_json(res, json{{"now_ns", now}, {"version", core_.version()}, {"vehicles", std::move(arr)}});
  }));

  s.Get(R"(/api/vehicles/([^/]*))", guarded([this](const httplib::Request& req, httplib::Response& res) {
    const std::string id = id_param(req.matches[1], "vehicle id");
    const int limit = int_param(req, "limit", 20, 1, 1000);
    const std::int64_t now = ipt::time::now_ns();
    std::optional<VehicleView> v = core_.vehicle(id);
    if (!v) throw BadRequest(404, "unknown vehicle '" + id + "'");
    json j = vehicle_json(*v, now, core_.limits().vehicle_offline_s);
    json ms = json::array();
    MissionQuery q;
    q.vehicle_id = id;
    q.limit = limit;
    for (const MissionUpdate& m : core_.store().missions(q)) ms.push_back(mission_json(m));
    j["missions"] = std::move(ms);
    j["now_ns"] = now;
    send_json(res, j);
  }));

  s.Get("/api/nodes", guarded([this](const httplib::Request& req, httplib::Response& res) {
    const int limit = int_param(req, "limit", 100000, 1, 100000);
    const int due_only = int_param(req, "due", 0, 0, 1);
    const std::int64_t now = ipt::time::now_ns();
    std::vector<NodeView> ns = core_.nodes(now);
    // Most urgent first: due nodes by state of charge, then the rest by id.
    std::stable_sort(ns.begin(), ns.end(), [](const NodeView& a, const NodeView& b) {
      if (a.charge_due != b.charge_due) return a.charge_due;
      if (a.charge_due) return a.status.state_of_charge < b.status.state_of_charge;
      return false;
    });
    json arr = json::array();
    int due = 0;
    for (const NodeView& n : ns) due += n.charge_due ? 1 : 0;
    for (const NodeView& n : ns) {
      if (due_only && !n.charge_due) continue;
      if (static_cast<int>(arr.size()) >= limit) break;
      arr.push_back(node_json(n, now, core_.limits().node_offline_s));
    }
    send_json(res, json{{"now_ns", now},
                        {"version", core_.version()},
                        {"total", ns.size()},
                        {"charge_due", due},
                        {"nodes", std::move(arr)}});
  }));

  s.Get(R"(/api/nodes/([^/]*))", guarded([this](const httplib::Request& req, httplib::Response& res) {
    const std::string id = id_param(req.matches[1], "node id");
    const int limit = int_param(req, "limit", 200, 1, 5000);
    const std::int64_t now = ipt::time::now_ns();
    std::optional<NodeView> n = core_.node(id, now);
    if (!n) throw BadRequest(404, "unknown node '" + id + "'");
    json j = node_json(*n, now, core_.limits().node_offline_s);
    json bat = json::array();
    for (const BatteryPoint& b : core_.store().battery(id, limit)) {
      bat.push_back(json::array({b.time_ns, b.battery_voltage_v, b.state_of_charge}));
    }
    j["battery_history"] = std::move(bat);  // [time_ns, battery_voltage_v, state_of_charge]
    json soil = json::array();
    for (const StoredSoil& r : core_.store().soil(id, limit)) {
      soil.push_back(json{{"record_id", r.record.record_id},
                          {"taken_time_ns", r.record.taken_time_ns},
                          {"volumetric_water_content", r.record.volumetric_water_content},
                          {"soil_temperature_k", r.record.soil_temperature_k},
                          {"bulk_conductivity_s_m", r.record.bulk_conductivity_s_m},
                          {"chunk_id", r.chunk_id}});
    }
    j["soil"] = std::move(soil);
    json ms = json::array();
    MissionQuery q;
    q.node_id = id;
    q.limit = 20;
    for (const MissionUpdate& m : core_.store().missions(q)) ms.push_back(mission_json(m));
    j["missions"] = std::move(ms);
    j["now_ns"] = now;
    send_json(res, j);
  }));

  s.Get("/api/missions", guarded([this](const httplib::Request& req, httplib::Response& res) {
    MissionQuery q;
    if (req.has_param("vehicle")) q.vehicle_id = id_param(req.get_param_value("vehicle"), "vehicle id");
    if (req.has_param("node")) q.node_id = id_param(req.get_param_value("node"), "node id");
    if (req.has_param("outcome")) {
      const std::string o = req.get_param_value("outcome");
      Phase p{};
      if (o == "running") {
        q.outcome = o;
      } else if (parse_phase(o, p) && phase_terminal(p)) {
        q.outcome = phase_name(p);
      } else {
        throw BadRequest(400, "parameter 'outcome' must be running, done, failed or aborted, got '" +
                                  o.substr(0, 40) + "'");
      }
    }
    q.limit = int_param(req, "limit", 50, 1, 1000);
    q.offset = int_param(req, "offset", 0, 0, 100000000);
    json arr = json::array();
    for (const MissionUpdate& m : core_.store().missions(q)) arr.push_back(mission_json(m));
    send_json(res, json{{"now_ns", ipt::time::now_ns()},
                        {"version", core_.version()},
                        {"total", core_.store().count("missions")},
                        {"missions", std::move(arr)}});
  }));

  s.Get(R"(/api/missions/([^/]*)/([^/]*))", guarded([this](const httplib::Request& req, httplib::Response& res) {
    const std::string vehicle = id_param(req.matches[1], "vehicle id");
    std::uint64_t mission_id = 0;
    if (!parse_u64(req.matches[2], mission_id)) {
      throw BadRequest(400, "malformed mission id (a decimal integer): '" +
                                std::string(req.matches[2]).substr(0, 40) + "'");
    }
    const int iteration = int_param(req, "iteration", -1, 0, 1000000);
    const MissionKey key{vehicle, mission_id};
    std::optional<MissionUpdate> m = core_.mission(key);
    std::optional<MissionDetail> d = core_.mission_detail(key);
    if (!m && !d) throw BadRequest(404, "unknown mission " + vehicle + "/" + std::to_string(mission_id));
    json j{{"now_ns", ipt::time::now_ns()}, {"version", core_.version()}};
    j["mission"] = m ? mission_json(*m) : json(nullptr);
    json path = json::array();
    json clouds = json::array();
    json cloud = nullptr;
    if (d) {
      for (const PathPoint& p : d->path) {
        path.push_back(json::array({r4(p.x_m), r4(p.y_m), p.settled ? 1 : 0, p.time_ns}));
      }
      const CloudRow* chosen = nullptr;
      for (const auto& [slot, c] : d->clouds) {
        clouds.push_back(cloud_json(c, false));
        if (iteration < 0 || static_cast<int>(c.iteration) == iteration) chosen = &c;
      }
      if (iteration >= 0 && chosen == nullptr && !d->clouds.empty()) {
        throw BadRequest(404, "no stored cloud for iteration " + std::to_string(iteration) +
                                  " (kept: the first iterations and the latest)");
      }
      if (chosen) cloud = cloud_json(*chosen, true);
      if (d->estimate) j["estimate"] = estimate_json(*d->estimate);
    }
    j["path"] = std::move(path);  // [x_m, y_m, settled, time_ns]
    j["clouds"] = std::move(clouds);
    j["cloud"] = std::move(cloud);
    send_json(res, j);
  }));
}

}  // namespace ipt::fleet
