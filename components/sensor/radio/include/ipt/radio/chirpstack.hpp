// ChirpStack v4 MQTT integration messages (JSON marshaler), as the bridge consumes them and the
// simulated node produces them. No MQTT here: only topics and payloads.
//
//   uplink    application/<applicationId>/device/<devEui>/event/up
//             {"deduplicationId", "time", "deviceInfo": {"applicationId", "deviceName", "devEui", ...},
//              "devAddr", "dr", "fCnt", "fPort", "confirmed", "data": base64, "rxInfo": [{"gatewayId",
//              "rssi", "snr", ...}], "txInfo": {...}}
//             ChirpStack drops proto3 default values from its JSON: a missing fCnt or fPort means 0,
//             a missing data means an empty payload (e.g. a MAC-only uplink).
//   downlink  application/<applicationId>/device/<devEui>/command/down
//             {"devEui", "confirmed", "fPort", "data": base64}
//
// Parsers never throw and never crash on any input; they say what was wrong.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ipt::radio {

// The application port our frames use (1..223 are application ports in LoRaWAN).
inline constexpr int kFramePort = 10;
// The largest LoRaWAN application payload (FRMPayload N = 242 bytes, EU868 DR5..DR7): a `data`
// field whose base64 text could decode to more is refused before decoding.
inline constexpr std::size_t kMaxLoRaWanPayloadBytes = 242;
// Base64 characters (with padding) of `bytes` bytes.
constexpr std::size_t base64_chars_for(std::size_t bytes) { return (bytes + 2) / 3 * 4; }

std::string base64_encode(const std::vector<std::uint8_t>& bytes);
// Strict RFC 4648 with padding (also accepts unpadded input); false on any other character.
bool base64_decode(std::string_view text, std::vector<std::uint8_t>& out);

// 16 lowercase hex digits.
bool valid_dev_eui(std::string_view dev_eui);
// ChirpStack v4's application id: a UUID as ChirpStack writes it into topics, lowercase
// 8-4-4-4-12 hex digits (chirpstack/src/integration/mod.rs parses the topic's id as a UUID).
bool valid_application_id(std::string_view application_id);
// A LoRaWAN-style EUI derived from our radio node id (prefix 70b3d5 is a documentation choice).
std::string dev_eui_for_node(std::uint32_t node_id);

std::string uplink_topic(const std::string& application_id, const std::string& dev_eui);
std::string downlink_topic(const std::string& application_id, const std::string& dev_eui);
// Splits application/<app>/device/<eui>/event/up; false when the topic has another shape.
bool parse_uplink_topic(std::string_view topic, std::string& application_id, std::string& dev_eui);

struct Uplink {
  std::string application_id;
  std::string device_name;
  std::string dev_eui;
  std::string deduplication_id;
  std::uint32_t f_cnt{0};
  int f_port{0};
  bool confirmed{false};
  std::vector<std::uint8_t> data;
  bool has_rx_info{false};
  double rssi_dbm{0.0};  // best gateway
  double snr_db{0.0};
  std::string gateway_id;
  std::string time;  // RFC 3339 as sent
};

struct Downlink {
  std::string dev_eui;
  bool confirmed{false};
  int f_port{0};
  std::vector<std::uint8_t> data;
};

// Returns false and sets `error` on invalid JSON, a wrong shape, a bad devEui or bad base64.
// A `data` text longer than base64_chars_for(max_data_bytes) is refused before it is decoded.
bool parse_uplink(std::string_view json, Uplink& out, std::string& error,
                  std::size_t max_data_bytes = kMaxLoRaWanPayloadBytes);
bool parse_downlink(std::string_view json, Downlink& out, std::string& error,
                    std::size_t max_data_bytes = kMaxLoRaWanPayloadBytes);

std::string make_uplink_json(const Uplink& up);
std::string make_downlink_json(const Downlink& down);

}  // namespace ipt::radio
