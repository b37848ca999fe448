#include "ipt/radio/mqtt_config.hpp"

#include <fstream>
#include <memory>
#include <stdexcept>

#include "ipt/radio/chirpstack.hpp"

namespace ipt::radio {

void add_mqtt_keys(config::Schema& s) {
  s.add_string("transport.mqtt_host", "127.0.0.1", "mqtt: broker host (ChirpStack's broker; with TLS the name its certificate carries)");
  s.add_int("transport.mqtt_port", 1883, 1, 65535, "", "mqtt: broker port (1883 plain, usually 8883 with TLS)");
  s.add_string("transport.application_id", "",
               "mqtt: ChirpStack application id, the UUID in the topics (web UI: Applications -> the application -> its id, "
               "also in the page's URL)");
  s.add_string("transport.mqtt_username", "", "mqtt: user name (empty: anonymous)");
  s.add_string("transport.mqtt_password", "", "mqtt: password of mqtt_username (or mqtt_password_file)");
  s.add_string("transport.mqtt_password_file", "",
               "mqtt: file whose first line is the password (instead of mqtt_password; e.g. a systemd credential)");
  s.add_string("transport.mqtt_tls_ca_file", "",
               "mqtt: CA certificate (PEM) the broker's certificate must chain to; set = TLS on, the broker host name "
               "is verified (a public CA: /etc/ssl/certs/ca-certificates.crt)");
  s.add_string("transport.mqtt_tls_cert_file", "", "mqtt: client certificate (PEM) if the broker asks for one (with mqtt_tls_key_file)");
  s.add_string("transport.mqtt_tls_key_file", "", "mqtt: private key (PEM, unencrypted) of mqtt_tls_cert_file");
  s.add_int("transport.mqtt_max_message_bytes", 65536, 1024, 16 * 1024 * 1024, "B",
            "mqtt: larger incoming messages are rejected unread (a ChirpStack uplink is 1-3 kB)");
  s.add_bool("transport.mqtt_json", true,
             "mqtt: ChirpStack's [integration.mqtt] json; only true (JSON payloads) is supported, false (protobuf) refuses to start");
}

std::string chirpstack_application_id(const config::Config& cfg) {
  const std::string& id = cfg.get_string("transport.application_id");
  if (id.empty()) {
    throw config::ConfigError(
        "transport.application_id is empty: set ChirpStack's application id, a UUID such as "
        "0f2c5a0e-3b7d-4d8e-9a51-6c2e8f1b9d40 (web UI: Applications -> the application -> its id)");
  }
  if (!valid_application_id(id)) {
    throw config::ConfigError(
        "transport.application_id: '" + id.substr(0, 60) +
        "' is not a ChirpStack v4 application id: ChirpStack writes the application's UUID into the topics "
        "(application/<uuid>/device/<devEui>/event/up) in lowercase 8-4-4-4-12 hex digits, and parses the id of a "
        "downlink topic as a UUID; copy it from the web UI: Applications -> the application -> its id");
  }
  return id;
}

MqttClient::Options mqtt_client_options(const config::Config& cfg, const std::string& client_id) {
  if (!cfg.get_bool("transport.mqtt_json")) {
    throw config::ConfigError(
        "transport.mqtt_json: false (protobuf payloads) is not supported: only JSON payloads are; set json = true "
        "under [integration.mqtt] in chirpstack.toml and transport.mqtt_json: true here");
  }
  MqttClient::Options o;
  o.host = cfg.get_string("transport.mqtt_host");
  o.port = static_cast<int>(cfg.get_int("transport.mqtt_port"));
  o.client_id = client_id;
  o.username = cfg.get_string("transport.mqtt_username");
  o.password = cfg.get_string("transport.mqtt_password");
  const std::string& pw_file = cfg.get_string("transport.mqtt_password_file");
  if (!pw_file.empty()) {
    if (!o.password.empty()) {
      throw config::ConfigError("transport.mqtt_password and transport.mqtt_password_file are both set: use one");
    }
    std::ifstream in(pw_file);
    if (!in) throw config::ConfigError("transport.mqtt_password_file: '" + pw_file + "' cannot be read");
    std::getline(in, o.password);
    if (!o.password.empty() && o.password.back() == '\r') o.password.pop_back();
    if (o.password.empty()) throw config::ConfigError("transport.mqtt_password_file: '" + pw_file + "' has an empty first line");
  }
  o.tls_ca_file = cfg.get_string("transport.mqtt_tls_ca_file");
  o.tls_cert_file = cfg.get_string("transport.mqtt_tls_cert_file");
  o.tls_key_file = cfg.get_string("transport.mqtt_tls_key_file");
  o.max_message_bytes = static_cast<std::size_t>(cfg.get_int("transport.mqtt_max_message_bytes"));
  return o;
}

std::unique_ptr<MqttClient> make_mqtt_client(const config::Config& cfg, const std::string& client_id) {
  MqttClient::Options o = mqtt_client_options(cfg, client_id);
  try {
    return std::make_unique<MqttClient>(std::move(o));
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(std::string("transport.mqtt_*: ") + e.what());
  }
}

}  // namespace ipt::radio
