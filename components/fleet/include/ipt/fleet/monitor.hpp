// ipt-fleet's monitor: DDS readers of every vehicle's and node's topics feeding the ingest thread,
// the NodeDataAck writer, and the HTTP server. Built from the validated config.
#pragma once

#include <memory>
#include <string>

#include "ipt/common/config.hpp"
#include "ipt/fleet/http_server.hpp"
#include "ipt/fleet/ingest.hpp"
#include "ipt/fleet/metrics.hpp"
#include "ipt/fleet/monitor_core.hpp"
#include "ipt/fleet/store.hpp"

namespace ipt::fleet {

// Declares every monitor parameter once (deploy/configs/fleet.yaml is generated from it).
ipt::config::Schema monitor_schema();

struct MonitorOptions {
  std::string monitor_id;
  std::string db_path;
  StoreLimits store;
  FleetLimits limits;
  IngestOptions ingest;
  HttpOptions http;
  std::string port_file;   // when set, the bound HTTP port is written there (tests use port 0)
  int max_instances{4096};
};

MonitorOptions monitor_options(const ipt::config::Config& cfg);

// Runs until shutdown is requested; returns the exit code.
int run_monitor(const MonitorOptions& options, const std::string& profiles_path, int domain_id,
                const std::string& qos_set = "");

}  // namespace ipt::fleet
