// The monitor's web side: the dashboard (static files compiled into the binary), a JSON API
// behind every view, and Prometheus metrics.
//
//   GET /                                  dashboard (index.html, app.js, style.css)
//   GET /api/summary                       counts, version, server time
//   GET /api/vehicles                      fleet table
//   GET /api/vehicles/<vehicle_id>         one vehicle with its recent missions
//   GET /api/nodes[?due=1&limit=N]         nodes with battery, last charge, charge due
//   GET /api/nodes/<node_id>[?limit=N]     one node with battery history and soil records
//   GET /api/missions[?vehicle=&node=&outcome=&limit=&offset=]
//   GET /api/missions/<vehicle_id>/<mission_id>[?iteration=N]   record, gantry path, clouds
//   GET /metrics                           Prometheus text format
//   GET /healthz
// Bad requests get a 4xx with {"error": "..."}; nothing a client sends can crash the server.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "ipt/fleet/metrics.hpp"
#include "ipt/fleet/monitor_core.hpp"

namespace httplib {
class Server;
}

namespace ipt::fleet {

struct HttpOptions {
  std::string bind_address{"127.0.0.1"};
  int port{8780};                 // 0 = any free port (tests)
  int threads{4};
  double poll_period_s{0.5};      // how often the dashboard polls the API
  std::string title{"IPT fleet"};
};

class HttpServer {
 public:
  HttpServer(MonitorCore& core, Metrics& metrics, HttpOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving on a thread; throws std::runtime_error when the port is taken.
  void start();
  void stop();
  int port() const { return port_; }

 private:
  void routes();
  MonitorCore& core_;
  Metrics& metrics_;
  HttpOptions options_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_{0};
};

// Dashboard files compiled into the binary (generated from components/fleet/web/).
struct WebAsset {
  const char* path;
  const char* content_type;
  const char* body;
};
const WebAsset* find_web_asset(const std::string& path);

}  // namespace ipt::fleet
