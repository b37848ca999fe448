// The MQTT / ChirpStack keys shared by ipt-bridge and ipt-node-sim, declared once here:
// transport.mqtt_host, mqtt_port, application_id, mqtt_username, mqtt_password(_file),
// mqtt_tls_ca_file / cert_file / key_file, mqtt_max_message_bytes, mqtt_json.
// mqtt_client_options() and chirpstack_application_id() throw config::ConfigError (exit 78) for
// values that can never work: an application id that is not ChirpStack's UUID, protobuf payloads,
// unreadable TLS files, a certificate without its key, a password without a user.
#pragma once

#include <memory>
#include <string>

#include "ipt/common/config.hpp"
#include "ipt/radio/mqtt.hpp"

namespace ipt::radio {

void add_mqtt_keys(config::Schema& schema);

// The validated transport.application_id.
std::string chirpstack_application_id(const config::Config& cfg);

MqttClient::Options mqtt_client_options(const config::Config& cfg, const std::string& client_id);

// Builds the client, turning its option errors into config::ConfigError.
std::unique_ptr<MqttClient> make_mqtt_client(const config::Config& cfg, const std::string& client_id);

}  // namespace ipt::radio
