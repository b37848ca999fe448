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
//
// Connection model (slow and idle clients cost no worker): one poller thread accepts, does the
// TLS handshake, reads each request head and body into a buffer (deadline header_timeout_s from
// the request's first byte, at most kMaxHeadBytes + kMaxBodyBytes) and writes the responses out;
// the `threads` workers only ever see complete requests in memory and render the response into
// memory (cpp-httplib's parser and router through httplib::Server::process_request). /healthz goes
// to the front of the worker queue. When max_connections are open, a new connection evicts the
// oldest one that is idle or still sending its request.
//
// Access: with a token (http.token_file) every /api/ path and /metrics need
// `Authorization: Bearer <token>` (compared in constant time), else 401; /healthz and the
// dashboard's static files (no data in them) stay open. TLS (OpenSSL, TLS 1.2+) when a
// certificate and key are given.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "ipt/common/config.hpp"
#include "ipt/fleet/metrics.hpp"
#include "ipt/fleet/monitor_core.hpp"

namespace ipt::fleet {

struct HttpOptions {
  std::string bind_address{"127.0.0.1"};
  int port{8780};                 // 0 = any free port (tests)
  int threads{4};
  double poll_period_s{0.5};      // how often the dashboard polls the API
  std::string title{"IPT fleet"};
  // Security and connection limits (keys declared by add_http_security_schema).
  std::string token;              // bearer token (read from http.token_file); empty = no auth
  std::string tls_cert_file;      // PEM chain; both or neither with the key
  std::string tls_key_file;
  double header_timeout_s{10.0};  // a request (line, headers, body) must be complete this soon
  double idle_timeout_s{5.0};     // a connection with no request in progress is closed after this
  double write_timeout_s{10.0};   // a response must be taken by the client within this
  int max_connections{768};      // + 256 spare = 1024, the usual soft RLIMIT_NOFILE (systemd too)
};

// The request head and body a connection may buffer (larger: 431 / 413).
constexpr std::size_t kMaxHeadBytes = 16 * 1024;
constexpr std::size_t kMaxBodyBytes = 16 * 1024;

// Declares http.token_file, http.tls_cert_file, http.tls_key_file, http.allow_insecure_remote,
// http.header_timeout_s, http.idle_timeout_s, http.write_timeout_s and http.max_connections.
void add_http_security_schema(ipt::config::Schema& schema);
// Reads them into `o` (o.bind_address already set): the token file, both-or-neither TLS files, and
// no non-loopback bind without a token unless http.allow_insecure_remote. Throws ConfigError (78).
void read_http_security_options(const ipt::config::Config& cfg, HttpOptions& o);
bool is_loopback_address(const std::string& address);

class HttpServer {
 public:
  // Throws ConfigError when the TLS certificate or key cannot be loaded.
  HttpServer(MonitorCore& core, Metrics& metrics, HttpOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving; throws std::runtime_error when the port is taken.
  void start();
  void stop();
  int port() const { return port_; }
  bool tls() const;

 private:
  struct Impl;
  void routes();
  MonitorCore& core_;
  Metrics& metrics_;
  HttpOptions options_;
  std::unique_ptr<Impl> impl_;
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
