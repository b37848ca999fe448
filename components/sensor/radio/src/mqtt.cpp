#include "ipt/radio/mqtt.hpp"

#include <mosquitto.h>
#include <spdlog/spdlog.h>

#include <mutex>
#include <stdexcept>

namespace ipt::radio {
namespace {
std::once_flag g_lib_once;
}

MqttClient::MqttClient(Options options) : options_(std::move(options)) {
  std::call_once(g_lib_once, [] { mosquitto_lib_init(); });
  mosq_ = mosquitto_new(options_.client_id.empty() ? nullptr : options_.client_id.c_str(), true, this);
  if (mosq_ == nullptr) throw std::runtime_error("mosquitto_new failed");
  if (!options_.username.empty()) {
    mosquitto_username_pw_set(mosq_, options_.username.c_str(), options_.password.c_str());
  }
  mosquitto_connect_callback_set(mosq_, &MqttClient::on_connect);
  mosquitto_disconnect_callback_set(mosq_, &MqttClient::on_disconnect);
  mosquitto_message_callback_set(mosq_, &MqttClient::on_message);
  mosquitto_reconnect_delay_set(mosq_, 1, 5, false);
  const int rc = mosquitto_connect_async(mosq_, options_.host.c_str(), options_.port, options_.keepalive_s);
  if (rc != MOSQ_ERR_SUCCESS) {
    spdlog::warn("mqtt: connect to {}:{} failed ({}); retrying in the background", options_.host,
                 options_.port, mosquitto_strerror(rc));
  }
  if (mosquitto_loop_start(mosq_) != MOSQ_ERR_SUCCESS) {
    mosquitto_destroy(mosq_);
    throw std::runtime_error("mosquitto_loop_start failed");
  }
}

MqttClient::~MqttClient() {
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, true);
  mosquitto_destroy(mosq_);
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

void MqttClient::on_connect(mosquitto* m, void* self_ptr, int rc) {
  auto* self = static_cast<MqttClient*>(self_ptr);
  if (rc != 0) {
    spdlog::warn("mqtt: broker {}:{} refused the connection ({})", self->options_.host,
                 self->options_.port, mosquitto_connack_string(rc));
    return;
  }
  spdlog::info("mqtt: connected to {}:{}", self->options_.host, self->options_.port);
  std::vector<std::pair<std::string, int>> subs;
  {
    std::lock_guard<std::mutex> lock(self->mutex_);
    subs = self->subscriptions_;
  }
  for (const auto& [pattern, qos] : subs) mosquitto_subscribe(m, nullptr, pattern.c_str(), qos);
  self->connected_ = true;
}

void MqttClient::on_disconnect(mosquitto*, void* self_ptr, int rc) {
  auto* self = static_cast<MqttClient*>(self_ptr);
  self->connected_ = false;
  if (rc != 0) spdlog::warn("mqtt: connection to {}:{} lost; reconnecting", self->options_.host, self->options_.port);
}

void MqttClient::on_message(mosquitto*, void* self_ptr, const mosquitto_message* msg) {
  auto* self = static_cast<MqttClient*>(self_ptr);
  std::lock_guard<std::mutex> lock(self->mutex_);
  if (self->queue_.size() >= self->options_.max_queued) {
    ++self->dropped_;
    return;
  }
  self->queue_.emplace_back(msg->topic != nullptr ? msg->topic : "",
                            std::string(static_cast<const char*>(msg->payload),
                                        static_cast<std::size_t>(msg->payloadlen)));
}

}  // namespace ipt::radio
