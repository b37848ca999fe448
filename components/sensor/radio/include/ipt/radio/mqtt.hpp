// A small libmosquitto client: connects in the background, reconnects forever, re-subscribes on
// every (re)connect, and queues incoming messages for the owner's thread to drain with poll().
// Not copyable; one per process is typical.
#pragma once

#include <atomic>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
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
  };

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
  std::uint64_t dropped() const { return dropped_.load(); }

 private:
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);
  static void on_message(mosquitto*, void* self, const mosquitto_message* msg);

  Options options_;
  mosquitto* mosq_{nullptr};
  std::atomic<bool> connected_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::mutex mutex_;
  std::vector<std::pair<std::string, int>> subscriptions_;
  std::deque<std::pair<std::string, std::string>> queue_;
};

}  // namespace ipt::radio
