// ipt-fleet: fleet monitor (DDS late joiner -> SQLite history + web dashboard), and
// `ipt-fleet status`, the fleet table in a terminal (from the monitor's HTTP API, or --db FILE).
#include <httplib.h>

#include <iostream>

#include "ipt/common/cli.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/fleet/monitor.hpp"
#include "ipt/fleet/status_view.hpp"

namespace {

int status(const ipt::fleet::MonitorOptions& o, const std::string& url, const std::string& db, bool nodes) {
  using nlohmann::json;
  if (!db.empty()) {
    ipt::fleet::Store store(db, o.store);
    const std::int64_t now = ipt::time::now_ns();
    std::cout << ipt::fleet::format_fleet_table(
        ipt::fleet::vehicles_from_store(store, now),
        nodes ? ipt::fleet::nodes_from_store(store, now, o.limits.charge_due_soc, o.limits.charge_due_age_s)
              : json());
    return 0;
  }
  const std::string base = url.empty() ? "http://" + o.http.bind_address + ":" + std::to_string(o.http.port) : url;
  httplib::Client client(base);
  if (!o.http.token.empty()) client.set_bearer_token_auth(o.http.token);
  client.set_connection_timeout(3, 0);
  client.set_read_timeout(5, 0);
  auto get = [&](const char* path) {
    auto res = client.Get(path);
    if (!res) throw std::runtime_error("cannot reach the monitor at " + base + " (" + httplib::to_string(res.error()) + ")");
    if (res->status != 200) throw std::runtime_error(base + path + " answered " + std::to_string(res->status));
    return json::parse(res->body);
  };
  std::cout << ipt::fleet::format_fleet_table(get("/api/vehicles"), nodes ? get("/api/nodes?limit=50") : json());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ipt::config::Schema schema = ipt::fleet::monitor_schema();
  ipt::fleet::add_http_security_schema(schema);  // http.token_file, TLS, timeouts, connection limit
  ipt::cli::Program prog("ipt-fleet", "Fleet monitor: history, dashboard and status of every vehicle and node", &schema);
  CLI::App& app = prog.app();
  app.require_subcommand(0, 1);
  std::string db_override;
  int port_override = -1;
  CLI::App* run = app.add_subcommand("run", "Run the monitor (the default without a subcommand)");
  run->add_option("--db", db_override, "History file (overrides history.path)");
  run->add_option("--port", port_override, "Dashboard port (overrides http.port)")->check(CLI::Range(0, 65535));
  std::string url, status_db;
  bool with_nodes = false;
  CLI::App* st = app.add_subcommand("status", "Print the fleet table");
  st->add_option("--url", url, "Monitor base URL (default from http.bind_address and http.port)");
  st->add_option("--db", status_db, "Read the history file instead of a running monitor")->check(CLI::ExistingFile);
  st->add_flag("--nodes", with_nodes, "Also print the nodes table (most urgent first)");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::fleet::MonitorOptions o = ipt::fleet::monitor_options(ctx.config);
    ipt::fleet::read_http_security_options(ctx.config, o.http);  // 78 on a bad token, TLS pair or bind
    if (st->parsed()) return status(o, url, status_db, with_nodes);
    if (!db_override.empty()) o.db_path = db_override;
    if (port_override >= 0) o.http.port = port_override;
    ipt::shutdown::install_handlers();
    return ipt::fleet::run_monitor(o, ctx.options.profiles_path, ctx.options.domain_id, ctx.options.qos_set);
  });
}
