// A small libmosquitto client: connects in the background, reconnects forever (also after TLS
// errors, which libmosquitto's own loop thread gives up on), re-subscribes on
// every (re)connect, and queues incoming messages for the owner's thread to drain with poll().
// Optional username/password and TLS (CA file, optional client certificate and key; the broker's
// host name is verified against its certificate). Messages larger than max_message_bytes are
// never copied or queued: they are counted and reported to the owner by drain_oversized().
// A broker that refuses our credentials (CONNACK "bad user name or password" / "not authorised")
// sets auth_error(): the owner decides whether to give up. Not copyable; one per process is typical.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

struct mosquitto;
struct mosquitto_message;

namespace ipt::radio {

class MqttClient {
 public:
  struct Options {
    std::string host{"127.0.0.1"};
    int port{1883};
    std::string client_id;
    int keepalive_s{30};
    std::string username;
    std::string password;
    std::size_t max_queued{4096};  // incoming messages beyond this are dropped (and counted)
    std::size_t max_message_bytes{0};  // larger incoming payloads are rejected unread; 0: no limit
    std::string tls_ca_file;    // non-empty: TLS, the broker's certificate must chain to this CA
    std::string tls_cert_file;  // optional client certificate (PEM), with tls_key_file
    std::string tls_key_file;   // its private key (PEM, not encrypted)
  };

  // Throws std::invalid_argument for options that can never work (a TLS file that cannot be
  // read, a certificate without its key, a password without a user name), naming the file/option.
  explicit MqttClient(Options options);
  ~MqttClient();
  MqttClient(const MqttClient&) = delete;
  MqttClient& operator=(const MqttClient&) = delete;

  // Kept and re-applied on every reconnect.
  void subscribe(const std::string& pattern, int qos);
  // False when not connected or the library refused (the caller's protocol retries).
  bool publish(const std::string& topic, const std::string& payload, int qos);
  bool connected() const { return connected_.load(); }

  // Calls `handler(topic, payload)` for every queued message, on the caller's thread.
  std::size_t poll(const std::function<void(const std::string&, const std::string&)>& handler);
  // Calls `handler(topic, payload_bytes)` for every message rejected as too large since the last call.
  std::size_t drain_oversized(const std::function<void(const std::string&, std::size_t)>& handler);
  std::uint64_t dropped() const { return dropped_.load(); }
  std::uint64_t oversized() const { return oversized_.load(); }
  // Non-empty once the broker refused our credentials: says which broker, user and why.
  std::string auth_error() const;
  // "host:port" and "tls" / "plain" for messages.
  std::string describe() const;

 private:
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);
  static void on_message(mosquitto*, void* self, const mosquitto_message* msg);
  static void on_log(mosquitto*, void* self, int level, const char* text);
  void run();  // the network thread: mosquitto_loop, and reconnects with 1..5 s back-off

  Options options_;
  mosquitto* mosq_{nullptr};
  std::atomic<bool> connected_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> oversized_{0};
  mutable std::mutex mutex_;
  std::vector<std::pair<std::string, int>> subscriptions_;
  std::deque<std::pair<std::string, std::string>> queue_;
  std::deque<std::pair<std::string, std::size_t>> oversized_queue_;
  std::string auth_error_;
  std::string last_error_;  // the library's last error log line (TLS handshake failures land here)
  double last_warn_s_{-1e9};
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stop_{false};
  std::thread thread_;
};

}  // namespace ipt::radio
