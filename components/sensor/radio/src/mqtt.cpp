#include "ipt/radio/mqtt.hpp"

#include <mosquitto.h>
#include <mqtt_protocol.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>

namespace ipt::radio {
namespace {
std::once_flag g_lib_once;

double mono_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void require_readable(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(std::string(what) + " '" + path + "' cannot be read: " + std::strerror(errno));
}

// An encrypted key would make OpenSSL prompt on the terminal; answering "no password" makes it
// fail instead (we document unencrypted keys).
int no_password(char*, int, int, void*) { return 0; }
}  // namespace

MqttClient::MqttClient(Options options) : options_(std::move(options)) {
  if (!options_.password.empty() && options_.username.empty()) {
    throw std::invalid_argument("an MQTT password without a user name is never sent: set the user name too");
  }
  const bool tls = !options_.tls_ca_file.empty();
  if (!tls && (!options_.tls_cert_file.empty() || !options_.tls_key_file.empty())) {
    throw std::invalid_argument("an MQTT client certificate/key needs TLS: set the CA file too");
  }
  if (options_.tls_cert_file.empty() != options_.tls_key_file.empty()) {
    throw std::invalid_argument("an MQTT client certificate and its key go together: set both or neither");
  }
  if (tls) {
    require_readable(options_.tls_ca_file, "MQTT TLS CA file");
    if (!options_.tls_cert_file.empty()) require_readable(options_.tls_cert_file, "MQTT TLS client certificate");
    if (!options_.tls_key_file.empty()) require_readable(options_.tls_key_file, "MQTT TLS client key");
  }
  std::call_once(g_lib_once, [] { mosquitto_lib_init(); });
  mosq_ = mosquitto_new(options_.client_id.empty() ? nullptr : options_.client_id.c_str(), true, this);
  if (mosq_ == nullptr) throw std::runtime_error("mosquitto_new failed");
  if (!options_.username.empty()) {
    mosquitto_username_pw_set(mosq_, options_.username.c_str(),
                              options_.password.empty() ? nullptr : options_.password.c_str());
  }
  if (tls) {
    const int rc = mosquitto_tls_set(mosq_, options_.tls_ca_file.c_str(), nullptr,
                                     options_.tls_cert_file.empty() ? nullptr : options_.tls_cert_file.c_str(),
                                     options_.tls_key_file.empty() ? nullptr : options_.tls_key_file.c_str(),
                                     &no_password);
    if (rc != MOSQ_ERR_SUCCESS) {
      mosquitto_destroy(mosq_);
      throw std::invalid_argument("MQTT TLS setup failed (CA " + options_.tls_ca_file + "): " + mosquitto_strerror(rc));
    }
  }
  mosquitto_connect_callback_set(mosq_, &MqttClient::on_connect);
  mosquitto_disconnect_callback_set(mosq_, &MqttClient::on_disconnect);
  mosquitto_message_callback_set(mosq_, &MqttClient::on_message);
  mosquitto_log_callback_set(mosq_, &MqttClient::on_log);
  // Our own network thread, not mosquitto_loop_start(): libmosquitto's loop_forever gives up for
  // good after a TLS error (it treats MOSQ_ERR_TLS as fatal), so an untrusted or expired broker
  // certificate would leave a silent client that never retries.
  mosquitto_threaded_set(mosq_, true);
  const int rc = mosquitto_connect_async(mosq_, options_.host.c_str(), options_.port, options_.keepalive_s);
  if (rc != MOSQ_ERR_SUCCESS) {
    spdlog::warn("mqtt: connect to {} failed ({}); retrying in the background", describe(),
                 rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc));
  }
  thread_ = std::thread([this] { run(); });
}

MqttClient::~MqttClient() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  mosquitto_disconnect(mosq_);
  if (thread_.joinable()) thread_.join();
  mosquitto_destroy(mosq_);
}

void MqttClient::run() {
  double delay_s = 1.0;
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(stop_mutex_);
      if (stop_) return;
    }
    const int rc = mosquitto_loop(mosq_, 100, 1);
    if (rc == MOSQ_ERR_SUCCESS) {
      if (connected_) delay_s = 1.0;
      continue;
    }
    const bool was = connected_.exchange(false);
    std::string why;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      why = !last_error_.empty() ? last_error_ : rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc);
      last_error_.clear();
      // A broker that keeps failing us (TLS handshake, refused login) is retried every 1..5 s:
      // warn on the first failure after a connection and then at most every 30 s.
      const double now = mono_s();
      if (was || now - last_warn_s_ >= 30.0) {
        last_warn_s_ = now;
        spdlog::warn("mqtt: connection to {} {} ({}); reconnecting", describe(), was ? "lost" : "failed", why);
      }
    }
    std::unique_lock<std::mutex> lock(stop_mutex_);
    if (stop_cv_.wait_for(lock, std::chrono::duration<double>(delay_s), [this] { return stop_; })) return;
    lock.unlock();
    delay_s = std::min(5.0, delay_s * 2.0);
    mosquitto_reconnect_async(mosq_);
  }
}

std::string MqttClient::describe() const {
  return options_.host + ":" + std::to_string(options_.port) + (options_.tls_ca_file.empty() ? "" : " (TLS)");
}

std::string MqttClient::auth_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return auth_error_;
}

void MqttClient::subscribe(const std::string& pattern, int qos) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    subscriptions_.emplace_back(pattern, qos);
  }
  if (connected_) mosquitto_subscribe(mosq_, nullptr, pattern.c_str(), qos);
}

bool MqttClient::publish(const std::string& topic, const std::string& payload, int qos) {
  if (!connected_) return false;
  return mosquitto_publish(mosq_, nullptr, topic.c_str(), static_cast<int>(payload.size()),
                           payload.data(), qos, false) == MOSQ_ERR_SUCCESS;
}

std::size_t MqttClient::poll(const std::function<void(const std::string&, const std::string&)>& handler) {
  std::deque<std::pair<std::string, std::string>> batch;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    batch.swap(queue_);
  }
  for (const auto& [topic, payload] : batch) handler(topic, payload);
  return batch.size();
}

std::size_t MqttClient::drain_oversized(const std::function<void(const std::string&, std::size_t)>& handler) {
  std::deque<std::pair<std::string, std::size_t>> batch;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    batch.swap(oversized_queue_);
  }
  for (const auto& [topic, bytes] : batch) handler(topic, bytes);
  return batch.size();
}

void MqttClient::on_connect(mosquitto* m, void* self_ptr, int rc) {
  auto* self = static_cast<MqttClient*>(self_ptr);
  if (rc != 0) {
    const std::string why = mosquitto_connack_string(rc);
    if (rc == CONNACK_REFUSED_BAD_USERNAME_PASSWORD || rc == CONNACK_REFUSED_NOT_AUTHORIZED) {
      const std::string user = self->options_.username.empty() ? "anonymous" : "user '" + self->options_.username + "'";
      std::lock_guard<std::mutex> lock(self->mutex_);
      self->auth_error_ = "MQTT broker " + self->describe() + " refused " + user + ": " + why;
    }
    spdlog::warn("mqtt: broker {} refused the connection ({})", self->describe(), why);
    return;
  }
  spdlog::info("mqtt: connected to {}{}", self->describe(),
               self->options_.username.empty() ? "" : " as " + self->options_.username);
  std::vector<std::pair<std::string, int>> subs;
  {
    std::lock_guard<std::mutex> lock(self->mutex_);
    subs = self->subscriptions_;
    self->auth_error_.clear();
  }
  for (const auto& [pattern, qos] : subs) mosquitto_subscribe(m, nullptr, pattern.c_str(), qos);
  self->connected_ = true;
}

void MqttClient::on_disconnect(mosquitto*, void* self_ptr, int) {
  // Reported (and retried) by run(), which sees the same failure as mosquitto_loop's result.
  static_cast<MqttClient*>(self_ptr)->connected_ = false;
}

void MqttClient::on_log(mosquitto*, void* self_ptr, int level, const char* text) {
  if (text != nullptr) spdlog::debug("mqtt: libmosquitto [{}] {}", level, text);
  if ((level & MOSQ_LOG_ERR) == 0 || text == nullptr) return;
  auto* self = static_cast<MqttClient*>(self_ptr);
  std::lock_guard<std::mutex> lock(self->mutex_);
  self->last_error_ = std::string(text).substr(0, 200);
}

void MqttClient::on_message(mosquitto*, void* self_ptr, const mosquitto_message* msg) {
  auto* self = static_cast<MqttClient*>(self_ptr);
  const auto bytes = static_cast<std::size_t>(msg->payloadlen);
  std::lock_guard<std::mutex> lock(self->mutex_);
  if (self->options_.max_message_bytes > 0 && bytes > self->options_.max_message_bytes) {
    ++self->oversized_;
    if (self->oversized_queue_.size() < 64) {
      self->oversized_queue_.emplace_back(msg->topic != nullptr ? std::string(msg->topic).substr(0, 200) : "", bytes);
    }
    return;
  }
  if (self->queue_.size() >= self->options_.max_queued) {
    ++self->dropped_;
    return;
  }
  self->queue_.emplace_back(msg->topic != nullptr ? msg->topic : "",
                            std::string(static_cast<const char*>(msg->payload), bytes));
}

}  // namespace ipt::radio
