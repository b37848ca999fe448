#include "ipt/fleet/http_server.hpp"

#include <arpa/inet.h>
#include <httplib.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/sha.h>
#include <openssl/ssl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <stdexcept>
#include <vector>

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


// ---------------------------------------------------------------------------------------------
// Configuration of access and connection limits.

bool looks_printable_token(const std::string& t) {
  return std::all_of(t.begin(), t.end(), [](unsigned char c) { return c > 0x20 && c < 0x7f; });
}

std::string read_token_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ipt::config::ConfigError("http.token_file '" + path + "': cannot read (" + std::strerror(errno) + ")");
  }
  std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r' || t.back() == ' ' || t.back() == '\t')) t.pop_back();
  if (t.size() < 16 || t.size() > 4096 || !looks_printable_token(t)) {
    throw ipt::config::ConfigError("http.token_file '" + path +
                                   "': the token must be one line of 16 to 4096 printable characters without "
                                   "spaces (e.g. openssl rand -hex 32), got " +
                                   std::to_string(t.size()) + " characters");
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & S_IROTH) != 0) {
    spdlog::warn("http.token_file '{}' is readable by every user (chmod 600 it)", path);
  }
  return t;
}

std::string ssl_errors() {
  std::string out;
  while (unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    if (!out.empty()) out += "; ";
    out += buf;
  }
  return out.empty() ? "unknown OpenSSL error" : out;
}

struct SslCtxDeleter {
  void operator()(SSL_CTX* c) const { SSL_CTX_free(c); }
};
using SslCtxPtr = std::unique_ptr<SSL_CTX, SslCtxDeleter>;

SslCtxPtr make_tls_context(const std::string& cert, const std::string& key) {
  using ipt::config::ConfigError;
  ERR_clear_error();
  SslCtxPtr ctx(SSL_CTX_new(TLS_server_method()));
  if (!ctx) throw std::runtime_error("SSL_CTX_new: " + ssl_errors());
  SSL_CTX_set_min_proto_version(ctx.get(), TLS1_2_VERSION);
  SSL_CTX_set_options(ctx.get(), SSL_OP_NO_RENEGOTIATION | SSL_OP_CIPHER_SERVER_PREFERENCE);
  SSL_CTX_set_mode(ctx.get(), SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER |
                                  SSL_MODE_RELEASE_BUFFERS);
  if (SSL_CTX_use_certificate_chain_file(ctx.get(), cert.c_str()) != 1) {
    throw ConfigError("http.tls_cert_file '" + cert + "': not a readable PEM certificate chain (" + ssl_errors() + ")");
  }
  if (SSL_CTX_use_PrivateKey_file(ctx.get(), key.c_str(), SSL_FILETYPE_PEM) != 1) {
    const std::string why = ssl_errors();
    if (why.find("mismatch") != std::string::npos) {
      throw ConfigError("http.tls_key_file '" + key + "' does not match http.tls_cert_file '" + cert + "' (" + why + ")");
    }
    throw ConfigError("http.tls_key_file '" + key + "': not a readable PEM private key (" + why + ")");
  }
  if (SSL_CTX_check_private_key(ctx.get()) != 1) {
    throw ConfigError("http.tls_key_file '" + key + "' does not match http.tls_cert_file '" + cert + "' (" +
                      ssl_errors() + ")");
  }
  return ctx;
}

// ---------------------------------------------------------------------------------------------
// The front: poller, connections, workers.

std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
std::int64_t to_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

// cpp-httplib's request parser, router and response writer, driven with one buffered request.
class Router : public httplib::Server {
 public:
  bool handle(httplib::Stream& s, bool close_connection, bool& connection_closed) {
    return process_request(s, close_connection, connection_closed, nullptr);
  }
};

// One complete request in memory in, the response into memory out: a worker never waits on a client.
class MemoryStream : public httplib::Stream {
 public:
  MemoryStream(const char* in, std::size_t n, std::string& out, const std::string& ip, int port,
               const std::string& local_ip, int local_port)
      : in_(in), n_(n), out_(out), ip_(ip), port_(port), local_ip_(local_ip), local_port_(local_port) {}
  bool is_readable() const override { return pos_ < n_; }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, std::size_t size) override {
    const std::size_t k = std::min(size, n_ - pos_);
    std::memcpy(ptr, in_ + pos_, k);
    pos_ += k;
    return static_cast<ssize_t>(k);
  }
  ssize_t write(const char* ptr, std::size_t size) override {
    out_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = ip_;
    port = port_;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = local_ip_;
    port = local_port_;
  }
  // cpp-httplib only compares it with FD_SETSIZE (select); there is no socket behind this stream.
  socket_t socket() const override { return -1; }

 private:
  const char* in_;
  std::size_t n_;
  std::size_t pos_{0};
  std::string& out_;
  const std::string& ip_;
  int port_;
  const std::string& local_ip_;
  int local_port_;
};

enum class ConnState { kHandshake, kReading, kBusy, kWriting, kLinger };

struct Conn {
  int fd{-1};
  SSL* ssl{nullptr};
  ConnState state{ConnState::kReading};
  std::string in;
  std::string out;
  std::size_t out_off{0};
  std::size_t scan_from{0};
  std::size_t req_len{0};
  bool request_started{false};  // bytes of a request arrived: header deadline, 408 on expiry
  bool close_after{false};
  bool dead{false};
  short want{POLLIN};           // what the last would-block operation waits for
  int served{0};
  std::int64_t deadline_ns{0};
  std::int64_t since_ns{0};     // start of the current wait (eviction picks the oldest)
  std::string ip;
  int port{0};
  std::string local_ip;
  int local_port{0};
  std::size_t lingered{0};
};

void numeric_address(const sockaddr* sa, socklen_t len, std::string& ip, int& port) {
  char host[NI_MAXHOST] = "";
  char serv[NI_MAXSERV] = "";
  if (getnameinfo(sa, len, host, sizeof host, serv, sizeof serv, NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host;
    port = std::atoi(serv);
  }
}

// End of the request head ("\r\n\r\n", or "\n\n" which cpp-httplib then refuses with 400), or npos.
std::size_t find_head_end(Conn& c) {
  const std::size_t from = c.scan_from > 3 ? c.scan_from - 3 : 0;
  for (std::size_t i = from; i + 1 < c.in.size(); ++i) {
    if (c.in[i] != '\n') continue;
    if (c.in[i + 1] == '\n') return i + 2;
    if (c.in[i + 1] == '\r' && i + 2 < c.in.size() && c.in[i + 2] == '\n') return i + 3;
  }
  c.scan_from = c.in.size();
  return std::string::npos;
}

struct Framing {
  std::size_t body{0};
  bool close{false};   // the body is not ours to delimit (chunked): cpp-httplib reads it, then close
  int status{0};       // != 0: refuse with this status and message (ambiguous or oversized body)
  std::string error;
};

// Request framing from the head: a Content-Length must be one decimal count within kMaxBodyBytes
// (two of them, or a malformed one, is how requests get smuggled: refused with 400).
Framing framing(const std::string& head) {
  Framing f;
  std::size_t pos = head.find('\n');
  int lengths = 0;
  std::string length;
  while (pos != std::string::npos && pos + 1 < head.size()) {
    const std::size_t start = pos + 1;
    pos = head.find('\n', start);
    std::string line = head.substr(start, (pos == std::string::npos ? head.size() : pos) - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string name = line.substr(0, colon);
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char ch) { return std::tolower(ch); });
    std::string value = line.substr(colon + 1);
    value.erase(0, std::min(value.size(), value.find_first_not_of(" \t")));
    while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.pop_back();
    if (name == "transfer-encoding") f.close = true;
    if (name == "content-length") {
      ++lengths;
      length = value;
    }
  }
  if (lengths == 0) return f;
  std::uint64_t n = 0;
  if (lengths > 1) {
    f.status = 400;
    f.error = "more than one Content-Length header";
  } else if (!parse_u64(length, n)) {
    f.status = 400;
    f.error = "Content-Length '" + length.substr(0, 40) + "' is not a decimal byte count";
  } else if (f.close) {
    f.status = 400;
    f.error = "both Content-Length and Transfer-Encoding";
  } else if (n > kMaxBodyBytes) {
    f.status = 413;
    f.error = "request body of " + std::to_string(n) + " bytes exceeds " + std::to_string(kMaxBodyBytes) + " bytes";
  } else {
    f.body = static_cast<std::size_t>(n);
  }
  return f;
}

const char* reason(int status) {
  switch (status) {
    case 408: return "Request Timeout";
    case 413: return "Payload Too Large";
    case 431: return "Request Header Fields Too Large";
    default: return "Bad Request";
  }
}

}  // namespace

struct HttpServer::Impl {
  Impl(HttpServer& owner, const HttpOptions& o) : owner(owner), options(o) {}
  HttpServer& owner;
  HttpOptions options;
  Router router;
  SslCtxPtr tls;
  int listen_fd{-1};
  int wake_fd{-1};
  int max_connections{1024};
  std::atomic<bool> stopping{false};
  std::thread poller;
  std::vector<std::thread> workers;
  std::vector<std::unique_ptr<Conn>> conns;

  std::mutex mutex;
  std::condition_variable cv;
  std::deque<Conn*> work;       // complete requests for the workers
  std::vector<Conn*> done;      // rendered responses back to the poller
  std::int64_t last_emfile_log_ns{0};

  void wake() {
    const std::uint64_t one = 1;
    [[maybe_unused]] ssize_t n = ::write(wake_fd, &one, sizeof one);
  }

  // I/O through TLS or the bare socket: > 0 bytes, 0 end of stream, -1 would block (c.want set),
  // -2 error.
  ssize_t io_read(Conn& c, char* buf, std::size_t n) {
    if (c.ssl) {
      const int r = SSL_read(c.ssl, buf, static_cast<int>(n));
      if (r > 0) return r;
      return ssl_result(c, r);
    }
    const ssize_t r = ::recv(c.fd, buf, n, 0);
    if (r >= 0) return r;
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
      c.want = POLLIN;
      return -1;
    }
    return -2;
  }
  ssize_t io_write(Conn& c, const char* buf, std::size_t n) {
    if (c.ssl) {
      const int r = SSL_write(c.ssl, buf, static_cast<int>(std::min<std::size_t>(n, 1 << 20)));
      if (r > 0) return r;
      return ssl_result(c, r);
    }
    const ssize_t r = ::send(c.fd, buf, n, MSG_NOSIGNAL);
    if (r >= 0) return r;
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
      c.want = POLLOUT;
      return -1;
    }
    return -2;
  }
  ssize_t ssl_result(Conn& c, int r) {
    switch (SSL_get_error(c.ssl, r)) {
      case SSL_ERROR_WANT_READ: c.want = POLLIN; return -1;
      case SSL_ERROR_WANT_WRITE: c.want = POLLOUT; return -1;
      case SSL_ERROR_ZERO_RETURN: return 0;
      default: ERR_clear_error(); return -2;
    }
  }

  void close_now(Conn& c) {
    if (c.dead) return;
    if (c.ssl) {
      SSL_free(c.ssl);
      c.ssl = nullptr;
    }
    ::close(c.fd);
    c.fd = -1;
    c.dead = true;
  }

  // After the last response: half-close and drain what the client still sends for a moment, so
  // that a close with unread input (a refused body) does not reset the response away.
  void linger(Conn& c, std::int64_t now) {
    if (c.ssl) {
      SSL_shutdown(c.ssl);
      ERR_clear_error();
    }
    ::shutdown(c.fd, SHUT_WR);
    c.state = ConnState::kLinger;
    c.want = POLLIN;
    c.deadline_ns = now + to_ns(std::min(2.0, options.write_timeout_s));
    c.since_ns = now;
  }

  void reply_error(Conn& c, int status, const std::string& message, std::int64_t now) {
    const std::string body =
        json{{"error", message}, {"status", status}}.dump(-1, ' ', false, json::error_handler_t::replace);
    c.out = "HTTP/1.1 " + std::to_string(status) + " " + reason(status) +
            "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
            "\r\nConnection: close\r\n\r\n" + body;
    c.out_off = 0;
    c.req_len = c.in.size();
    c.close_after = true;
    start_writing(c, now);
    owner.metrics_.http_request(status);
  }

  void start_writing(Conn& c, std::int64_t now) {
    c.state = ConnState::kWriting;
    c.want = POLLOUT;
    c.deadline_ns = now + to_ns(options.write_timeout_s);
    c.since_ns = now;
    on_writable(c, now);
  }

  void set_waiting(Conn& c, std::int64_t now) {
    c.state = ConnState::kReading;
    c.want = POLLIN;
    c.since_ns = now;
    c.request_started = !c.in.empty();
    c.deadline_ns = now + to_ns(c.request_started ? options.header_timeout_s : options.idle_timeout_s);
  }

  void try_dispatch(Conn& c, std::int64_t now) {
    const std::size_t head_end = find_head_end(c);
    if (head_end == std::string::npos) {
      if (c.in.size() > kMaxHeadBytes) {
        reply_error(c, 431, "request line and headers exceed " + std::to_string(kMaxHeadBytes) + " bytes", now);
      }
      return;
    }
    if (head_end > kMaxHeadBytes) {
      reply_error(c, 431, "request line and headers exceed " + std::to_string(kMaxHeadBytes) + " bytes", now);
      return;
    }
    const Framing f = framing(c.in.substr(0, head_end));
    if (f.status != 0) {
      reply_error(c, f.status, f.error, now);
      return;
    }
    const std::size_t len = head_end + f.body;
    if (c.in.size() < len) return;  // body still coming (same deadline)
    c.req_len = len;
    c.close_after = f.close || ++c.served >= kKeepAliveMaxCount;
    c.state = ConnState::kBusy;
    const bool health = c.in.compare(0, 13, "GET /healthz ") == 0 || c.in.compare(0, 13, "GET /healthz?") == 0;
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (health) {
        work.push_front(&c);
      } else {
        work.push_back(&c);
      }
    }
    cv.notify_one();
  }

  void on_readable(Conn& c, std::int64_t now) {
    char buf[16384];
    const std::size_t cap = kMaxHeadBytes + kMaxBodyBytes + 1;
    while (c.in.size() < cap) {
      const ssize_t n = io_read(c, buf, std::min(sizeof buf, cap - c.in.size()));
      if (n == -1) break;
      if (n <= 0) {
        close_now(c);
        return;
      }
      if (!c.request_started) {
        c.request_started = true;
        c.deadline_ns = now + to_ns(options.header_timeout_s);
      }
      c.in.append(buf, static_cast<std::size_t>(n));
    }
    try_dispatch(c, now);
  }

  void on_writable(Conn& c, std::int64_t now) {
    while (c.out_off < c.out.size()) {
      const ssize_t n = io_write(c, c.out.data() + c.out_off, c.out.size() - c.out_off);
      if (n == -1) return;
      if (n <= 0) {
        close_now(c);
        return;
      }
      c.out_off += static_cast<std::size_t>(n);
    }
    // Response out.
    c.in.erase(0, std::min(c.req_len, c.in.size()));
    c.scan_from = 0;
    c.req_len = 0;
    c.out.clear();
    c.out.shrink_to_fit();
    c.out_off = 0;
    if (c.close_after) {
      linger(c, now);
      return;
    }
    set_waiting(c, now);
    on_readable(c, now);  // pipelined requests, or bytes TLS already decrypted
  }

  void on_linger(Conn& c) {
    char buf[16384];
    for (;;) {
      const ssize_t r = ::recv(c.fd, buf, sizeof buf, 0);
      if (r > 0) {
        c.lingered += static_cast<std::size_t>(r);
        if (c.lingered > (1u << 20)) break;
        continue;
      }
      if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
      break;
    }
    close_now(c);
  }

  void on_handshake(Conn& c, std::int64_t now) {
    const int r = SSL_accept(c.ssl);
    if (r == 1) {
      set_waiting(c, now);
      on_readable(c, now);
      return;
    }
    if (ssl_result(c, r) == -1) return;
    close_now(c);  // not TLS, or a failed handshake
  }

  // Frees a slot: closes the connection that has waited longest without a request in progress or
  // while still sending one (slow or idle clients go first; requests being served never).
  bool evict_oldest() {
    Conn* oldest = nullptr;
    for (auto& p : conns) {
      Conn& c = *p;
      if (c.dead || c.state == ConnState::kBusy || c.state == ConnState::kWriting) continue;
      if (!oldest || c.since_ns < oldest->since_ns) oldest = &c;
    }
    if (!oldest) return false;
    close_now(*oldest);
    return true;
  }

  std::size_t live() const {
    std::size_t n = 0;
    for (const auto& p : conns) n += p->dead ? 0 : 1;
    return n;
  }

  void on_accept(std::int64_t now) {
    for (int i = 0; i < 256; ++i) {
      sockaddr_storage addr{};
      socklen_t len = sizeof addr;
      const int fd = ::accept4(listen_fd, reinterpret_cast<sockaddr*>(&addr), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno == EMFILE || errno == ENFILE) {
          if (now - last_emfile_log_ns > to_ns(10.0)) {
            spdlog::warn("HTTP: out of file descriptors ({}); closing the oldest idle connection", std::strerror(errno));
            last_emfile_log_ns = now;
          }
          evict_oldest();
        }
        return;  // EAGAIN or an error of that one connection
      }
      if (live() >= static_cast<std::size_t>(max_connections) && !evict_oldest()) {
        ::close(fd);  // every slot is serving a request
        continue;
      }
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      auto c = std::make_unique<Conn>();
      c->fd = fd;
      numeric_address(reinterpret_cast<sockaddr*>(&addr), len, c->ip, c->port);
      sockaddr_storage local{};
      socklen_t llen = sizeof local;
      if (::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &llen) == 0) {
        numeric_address(reinterpret_cast<sockaddr*>(&local), llen, c->local_ip, c->local_port);
      }
      c->since_ns = now;
      if (tls) {
        c->ssl = SSL_new(tls.get());
        if (c->ssl == nullptr || SSL_set_fd(c->ssl, fd) != 1) {
          ERR_clear_error();
          if (c->ssl) SSL_free(c->ssl);
          ::close(fd);
          continue;
        }
        SSL_set_accept_state(c->ssl);
        c->state = ConnState::kHandshake;
        c->want = POLLIN;
        c->deadline_ns = now + to_ns(options.header_timeout_s);
      } else {
        c->state = ConnState::kReading;
        c->want = POLLIN;
        c->deadline_ns = now + to_ns(options.idle_timeout_s);
      }
      conns.push_back(std::move(c));
    }
  }

  void expire(Conn& c, std::int64_t now) {
    switch (c.state) {
      case ConnState::kReading:
        if (c.request_started) {
          reply_error(c, 408,
                      "request not complete within http.header_timeout_s = " + fmt::format("{:g}", options.header_timeout_s) +
                          " s",
                      now);
          // A client that never reads gets no second chance: the write deadline closes it.
        } else {
          close_now(c);
        }
        break;
      case ConnState::kHandshake:
      case ConnState::kWriting:
      case ConnState::kLinger:
        close_now(c);
        break;
      case ConnState::kBusy:
        break;
    }
  }

  void run_poller() {
    std::vector<pollfd> pfds;
    std::vector<Conn*> polled;
    while (!stopping.load()) {
      std::int64_t now = mono_ns();
      std::vector<Conn*> finished;
      {
        std::lock_guard<std::mutex> lock(mutex);
        finished.swap(done);
      }
      for (Conn* c : finished) {
        if (c->out.empty()) {
          close_now(*c);
        } else {
          start_writing(*c, now);
        }
      }
      conns.erase(std::remove_if(conns.begin(), conns.end(), [](const auto& p) { return p->dead; }), conns.end());

      pfds.clear();
      polled.clear();
      pfds.push_back({listen_fd, POLLIN, 0});
      pfds.push_back({wake_fd, POLLIN, 0});
      std::int64_t next = now + to_ns(1.0);
      for (auto& p : conns) {
        Conn& c = *p;
        if (c.state == ConnState::kBusy) continue;
        pfds.push_back({c.fd, c.want, 0});
        polled.push_back(&c);
        next = std::min(next, c.deadline_ns);
      }
      const int timeout_ms = static_cast<int>(std::clamp<std::int64_t>((next - now) / 1000000 + 1, 0, 1000));
      const int n = ::poll(pfds.data(), pfds.size(), timeout_ms);
      if (n < 0 && errno != EINTR) {
        spdlog::error("HTTP poll failed: {}", std::strerror(errno));
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      now = mono_ns();
      if (pfds[1].revents & POLLIN) {
        std::uint64_t v = 0;
        [[maybe_unused]] ssize_t r = ::read(wake_fd, &v, sizeof v);
      }
      for (std::size_t i = 0; i < polled.size(); ++i) {
        Conn& c = *polled[i];
        const short rev = pfds[i + 2].revents;
        if (c.dead) continue;
        if (rev & (POLLERR | POLLNVAL)) {
          close_now(c);
          continue;
        }
        if (rev != 0) {
          switch (c.state) {
            case ConnState::kHandshake: on_handshake(c, now); break;
            case ConnState::kReading: on_readable(c, now); break;
            case ConnState::kWriting: on_writable(c, now); break;
            case ConnState::kLinger: on_linger(c); break;
            case ConnState::kBusy: break;
          }
        }
        if (!c.dead && c.state != ConnState::kBusy && now >= c.deadline_ns) expire(c, now);
      }
      if (pfds[0].revents & POLLIN) on_accept(now);
    }
  }

  void run_worker() {
    for (;;) {
      Conn* c = nullptr;
      {
        std::unique_lock<std::mutex> lock(mutex);
        cv.wait(lock, [this] { return stopping.load() || !work.empty(); });
        if (stopping.load()) return;
        c = work.front();
        work.pop_front();
      }
      try {
        MemoryStream s(c->in.data(), c->req_len, c->out, c->ip, c->port, c->local_ip, c->local_port);
        bool closed = false;
        router.handle(s, c->close_after, closed);
        if (closed) c->close_after = true;
      } catch (const std::exception& e) {
        spdlog::warn("HTTP request from {} failed: {}", c->ip, e.what());
        c->out.clear();
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        done.push_back(c);
      }
      wake();
    }
  }

  static constexpr int kKeepAliveMaxCount = 100;
};

HttpServer::HttpServer(MonitorCore& core, Metrics& metrics, HttpOptions options)
    : core_(core), metrics_(metrics), options_(std::move(options)), impl_(std::make_unique<Impl>(*this, options_)) {
  Router& r = impl_->router;
  r.set_payload_max_length(kMaxBodyBytes);
  r.set_keep_alive_max_count(Impl::kKeepAliveMaxCount);
  r.set_keep_alive_timeout(static_cast<time_t>(std::max(1.0, std::floor(options_.idle_timeout_s))));
  if (!options_.tls_cert_file.empty() || !options_.tls_key_file.empty()) {
    if (options_.tls_cert_file.empty() || options_.tls_key_file.empty()) {
      throw ipt::config::ConfigError("http.tls_cert_file and http.tls_key_file must be given together");
    }
    impl_->tls = make_tls_context(options_.tls_cert_file, options_.tls_key_file);
  }
  routes();
}

HttpServer::~HttpServer() { stop(); }

bool HttpServer::tls() const { return impl_->tls != nullptr; }

void HttpServer::start() {
  Impl& m = *impl_;
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* res = nullptr;
  const std::string port_text = std::to_string(options_.port);
  const std::string where = options_.bind_address + ":" + port_text;
  const int gai = ::getaddrinfo(options_.bind_address.empty() ? nullptr : options_.bind_address.c_str(),
                                port_text.c_str(), &hints, &res);
  if (gai != 0) throw std::runtime_error("cannot listen on " + where + ": " + gai_strerror(gai));
  std::string error = "no address";
  for (addrinfo* ai = res; ai != nullptr && m.listen_fd < 0; ai = ai->ai_next) {
    const int fd = ::socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol);
    if (fd < 0) {
      error = std::strerror(errno);
      continue;
    }
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, ai->ai_addr, ai->ai_addrlen) != 0 || ::listen(fd, SOMAXCONN) != 0) {
      error = std::strerror(errno);
      ::close(fd);
      continue;
    }
    m.listen_fd = fd;
  }
  ::freeaddrinfo(res);
  if (m.listen_fd < 0) throw std::runtime_error("cannot listen on " + where + ": " + error);
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  ::getsockname(m.listen_fd, reinterpret_cast<sockaddr*>(&addr), &len);
  std::string ip;
  numeric_address(reinterpret_cast<sockaddr*>(&addr), len, ip, port_);

  // Every connection is a descriptor: make room for max_connections (+ DDS, SQLite and logs).
  m.max_connections = options_.max_connections;
  rlimit lim{};
  if (::getrlimit(RLIMIT_NOFILE, &lim) == 0) {
    const rlim_t want = static_cast<rlim_t>(options_.max_connections) + 256;
    if (lim.rlim_cur < want) {
      lim.rlim_cur = std::min(want, lim.rlim_max);
      ::setrlimit(RLIMIT_NOFILE, &lim);
      ::getrlimit(RLIMIT_NOFILE, &lim);
    }
    if (lim.rlim_cur < want) {
      m.max_connections = std::max<int>(16, static_cast<int>(lim.rlim_cur) - 256);
      spdlog::warn("http.max_connections {} lowered to {}: RLIMIT_NOFILE is {} (raise LimitNOFILE=)",
                   options_.max_connections, m.max_connections, static_cast<long long>(lim.rlim_cur));
    }
  }

  m.wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (m.wake_fd < 0) throw std::runtime_error(std::string("eventfd: ") + std::strerror(errno));
  m.stopping = false;
  for (int i = 0; i < std::max(1, options_.threads); ++i) m.workers.emplace_back([&m] { m.run_worker(); });
  m.poller = std::thread([&m] { m.run_poller(); });
  spdlog::info("dashboard on {}://{}:{}/ ({}, {} workers, up to {} connections)", tls() ? "https" : "http",
               options_.bind_address, port_, options_.token.empty() ? "no token" : "bearer token required",
               std::max(1, options_.threads), m.max_connections);
}

void HttpServer::stop() {
  if (!impl_) return;
  Impl& m = *impl_;
  m.stopping = true;
  if (m.wake_fd >= 0) m.wake();
  m.cv.notify_all();
  if (m.poller.joinable()) m.poller.join();
  for (std::thread& t : m.workers) {
    if (t.joinable()) t.join();
  }
  m.workers.clear();
  for (auto& c : m.conns) m.close_now(*c);
  m.conns.clear();
  m.work.clear();
  m.done.clear();
  if (m.listen_fd >= 0) ::close(m.listen_fd);
  if (m.wake_fd >= 0) ::close(m.wake_fd);
  m.listen_fd = m.wake_fd = -1;
}

// ---------------------------------------------------------------------------------------------

void add_http_security_schema(ipt::config::Schema& s) {
  s.add_string("http.token_file", "",
               "File holding the bearer token (one line, 16+ printable characters, e.g. openssl rand -hex 32); "
               "when set, /api/ and /metrics need 'Authorization: Bearer <token>' (else 401); /healthz and the "
               "dashboard's static files stay open. Empty = no token (loopback only)");
  s.add_string("http.tls_cert_file", "",
               "PEM certificate chain: serve HTTPS (TLS 1.2+) with http.tls_key_file; both or neither");
  s.add_string("http.tls_key_file", "", "PEM private key of http.tls_cert_file");
  s.add_bool("http.allow_insecure_remote", false,
             "Allow a non-loopback http.bind_address without http.token_file (anyone on that network reads "
             "the fleet's data); refused at start otherwise (78)");
  s.add_double("http.header_timeout_s", 10.0, 0.5, 300.0, "s",
               "A request's line, headers and body must arrive within this of its first byte (a TLS handshake "
               "within this of the connect), else 408 and the connection is closed");
  s.add_double("http.idle_timeout_s", 5.0, 0.5, 3600.0, "s",
               "A connection with no request in progress is closed after this long (keep-alive)");
  s.add_double("http.write_timeout_s", 10.0, 0.5, 300.0, "s",
               "A client must take its whole response within this, else the connection is closed");
  s.add_int("http.max_connections", 768, 16, 100000, "",
            "Open connections at most; one more closes the oldest idle or incomplete one (each is a descriptor: "
            "RLIMIT_NOFILE is raised to this + 256 when allowed, else this is lowered with a warning)");
}

bool is_loopback_address(const std::string& a) {
  if (a == "localhost" || a == "::1") return true;
  in_addr v4{};
  if (::inet_pton(AF_INET, a.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (::inet_pton(AF_INET6, a.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;
}

void read_http_security_options(const ipt::config::Config& c, HttpOptions& o) {
  using ipt::config::ConfigError;
  o.tls_cert_file = c.get_string("http.tls_cert_file");
  o.tls_key_file = c.get_string("http.tls_key_file");
  if (o.tls_cert_file.empty() != o.tls_key_file.empty()) {
    throw ConfigError(std::string("http.tls_cert_file and http.tls_key_file must be given together (only ") +
                      (o.tls_cert_file.empty() ? "http.tls_key_file" : "http.tls_cert_file") + " is set)");
  }
  if (!o.tls_cert_file.empty()) make_tls_context(o.tls_cert_file, o.tls_key_file);  // names the bad file
  const std::string token_file = c.get_string("http.token_file");
  o.token = token_file.empty() ? std::string() : read_token_file(token_file);
  o.header_timeout_s = c.get_double("http.header_timeout_s");
  o.idle_timeout_s = c.get_double("http.idle_timeout_s");
  o.write_timeout_s = c.get_double("http.write_timeout_s");
  o.max_connections = static_cast<int>(c.get_int("http.max_connections"));
  if (!is_loopback_address(o.bind_address)) {
    if (o.token.empty() && !c.get_bool("http.allow_insecure_remote")) {
      throw ConfigError("http.bind_address '" + o.bind_address +
                        "' is not a loopback address and http.token_file is not set: anyone on that network "
                        "could read the fleet's data. Set http.token_file (and http.tls_cert_file/"
                        "http.tls_key_file), or http.allow_insecure_remote: true");
    }
    if (o.tls_cert_file.empty()) {
      spdlog::warn("http.bind_address '{}' without TLS: {} in clear text (set http.tls_cert_file/http.tls_key_file)",
                   o.bind_address, o.token.empty() ? "the fleet's data travels" : "the bearer token travels");
    }
  }
}

void HttpServer::routes() {
  httplib::Server& s = impl_->router;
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

  // Bearer token: compared as SHA-256 digests with CRYPTO_memcmp (constant time, any length).
  if (!options_.token.empty()) {
    std::array<unsigned char, SHA256_DIGEST_LENGTH> want{};
    SHA256(reinterpret_cast<const unsigned char*>(options_.token.data()), options_.token.size(), want.data());
    s.set_pre_routing_handler([want](const httplib::Request& req, httplib::Response& res) {
      if (req.path == "/healthz" || (req.method == "GET" && (req.path == "/" || find_web_asset(req.path)))) {
        return httplib::Server::HandlerResponse::Unhandled;  // no data in these
      }
      const std::string auth = req.get_header_value("Authorization");
      bool ok = false;
      // credentials = auth-scheme 1*SP token68 (RFC 7235; the scheme is case-insensitive).
      const std::size_t at = auth.find_first_not_of(' ', 6);
      if (auth.size() > 7 && strncasecmp(auth.c_str(), "Bearer ", 7) == 0 && at != std::string::npos) {
        std::array<unsigned char, SHA256_DIGEST_LENGTH> got{};
        SHA256(reinterpret_cast<const unsigned char*>(auth.data() + at), auth.size() - at, got.data());
        ok = CRYPTO_memcmp(got.data(), want.data(), got.size()) == 0;
      }
      if (ok) return httplib::Server::HandlerResponse::Unhandled;
      res.set_header("WWW-Authenticate", "Bearer realm=\"ipt-fleet\"");
      send_json(res,
                json{{"error", auth.empty() ? "this monitor needs 'Authorization: Bearer <token>' (http.token_file)"
                                            : "wrong bearer token"},
                     {"status", 401}},
                401);
      return httplib::Server::HandlerResponse::Handled;
    });
  }

  s.set_logger([this](const httplib::Request&, const httplib::Response& res) {
    metrics_.http_request(res.status);
  });
  s.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::string what = "request failed";
    switch (res.status) {
      case 400: what = "malformed request (request line, headers or body)"; break;
      case 404: what = "no such resource: " + req.path.substr(0, 80); break;
      case 413: what = "request body exceeds " + std::to_string(kMaxBodyBytes) + " bytes"; break;
      case 414: what = "request URI exceeds " + std::to_string(CPPHTTPLIB_REQUEST_URI_MAX_LENGTH) + " bytes"; break;
      case 416: what = "malformed Range header"; break;
      default: break;
    }
    json j{{"error", what}, {"status", res.status}};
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

  s.Get("/healthz", [this](const httplib::Request&, httplib::Response& res) {
    // 503 while the history cannot be committed: the monitor serves, but forgets what it hears
    // (and withholds acks), which a load balancer or a supervisor must see.
    const Metrics::StoreHealth h = metrics_.store_health();
    if (h.failing) {
      send_json(res, json{{"status", "store failing"},
                          {"store_error", h.error},
                          {"failing_s", std::round((ipt::time::monotonic_s() - h.since_s) * 10.0) / 10.0},
                          {"store_failures", h.failures}},
                503);
      return;
    }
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
