#include "ipt/radio/chirpstack.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

namespace ipt::radio {
namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int b64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

using nlohmann::json;

// Reads an optional unsigned integer field that protobuf JSON may also send as a string.
bool get_uint(const json& obj, const char* key, std::uint64_t max, std::uint64_t& out,
              std::string& error) {
  auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) {
    out = 0;
    return true;
  }
  if (it->is_number_unsigned()) {
    out = it->get<std::uint64_t>();
  } else if (it->is_number_integer()) {
    const auto v = it->get<std::int64_t>();
    if (v < 0) {
      error = std::string("field '") + key + "' is negative";
      return false;
    }
    out = static_cast<std::uint64_t>(v);
  } else {
    error = std::string("field '") + key + "' is not an unsigned integer";
    return false;
  }
  if (out > max) {
    error = std::string("field '") + key + "' = " + std::to_string(out) + " exceeds " + std::to_string(max);
    return false;
  }
  return true;
}

bool get_string(const json& obj, const char* key, std::string& out, std::string& error,
                bool required) {
  auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) {
    if (required) {
      error = std::string("missing field '") + key + "'";
      return false;
    }
    out.clear();
    return true;
  }
  if (!it->is_string()) {
    error = std::string("field '") + key + "' is not a string";
    return false;
  }
  out = it->get<std::string>();
  return true;
}

bool get_data(const json& obj, std::vector<std::uint8_t>& data, std::size_t max_bytes, std::string& error) {
  data.clear();
  auto it = obj.find("data");
  if (it == obj.end() || it->is_null()) return true;
  if (!it->is_string()) {
    error = "field 'data' is not a string";
    return false;
  }
  const std::string& b64 = it->get_ref<const std::string&>();
  if (b64.size() > base64_chars_for(max_bytes)) {
    error = "field 'data' is " + std::to_string(b64.size()) + " base64 characters, more than the " +
            std::to_string(base64_chars_for(max_bytes)) + " of a " + std::to_string(max_bytes) +
            "-byte payload (not decoded)";
    return false;
  }
  if (!base64_decode(b64, data)) {
    error = "field 'data' is not valid base64";
    return false;
  }
  // The length check above has base64's 3-byte granularity; this one is exact (and cheap now).
  if (data.size() > max_bytes) {
    error = "field 'data' decodes to " + std::to_string(data.size()) + " bytes, more than " + std::to_string(max_bytes);
    data.clear();
    return false;
  }
  return true;
}

}  // namespace

std::string base64_encode(const std::vector<std::uint8_t>& bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t n = (static_cast<std::uint32_t>(bytes[i]) << 16) |
                            (i + 1 < bytes.size() ? bytes[i + 1] << 8 : 0) |
                            (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out.push_back(kAlphabet[(n >> 18) & 63]);
    out.push_back(kAlphabet[(n >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? kAlphabet[(n >> 6) & 63] : '=');
    out.push_back(i + 2 < bytes.size() ? kAlphabet[n & 63] : '=');
  }
  return out;
}

bool base64_decode(std::string_view text, std::vector<std::uint8_t>& out) {
  out.clear();
  std::size_t len = text.size();
  std::size_t pad = 0;
  while (len > 0 && text[len - 1] == '=' && pad < 2) {
    --len;
    ++pad;
  }
  if (pad > 0 && text.size() % 4 != 0) return false;
  if (len % 4 == 1) return false;
  std::uint32_t acc = 0;
  int bits = 0;
  for (std::size_t i = 0; i < len; ++i) {
    const int v = b64_value(text[i]);
    if (v < 0) return false;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xFF));
    }
  }
  // Leftover bits must be zero (canonical encoding), otherwise the text was not ours.
  return (acc & ((1u << bits) - 1)) == 0;
}

bool valid_application_id(std::string_view id) {
  if (id.size() != 36) return false;
  for (std::size_t i = 0; i < id.size(); ++i) {
    const char c = id[i];
    if (i == 8 || i == 13 || i == 18 || i == 23) {
      if (c != '-') return false;
    } else if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) {
      return false;
    }
  }
  return true;
}

bool valid_dev_eui(std::string_view dev_eui) {
  if (dev_eui.size() != 16) return false;
  for (char c : dev_eui) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

std::string dev_eui_for_node(std::uint32_t node_id) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "70b3d5ff%08x", node_id);
  return buf;
}

std::string uplink_topic(const std::string& application_id, const std::string& dev_eui) {
  return "application/" + application_id + "/device/" + dev_eui + "/event/up";
}

std::string downlink_topic(const std::string& application_id, const std::string& dev_eui) {
  return "application/" + application_id + "/device/" + dev_eui + "/command/down";
}

bool parse_uplink_topic(std::string_view topic, std::string& application_id, std::string& dev_eui) {
  constexpr std::string_view kPrefix = "application/";
  constexpr std::string_view kMid = "/device/";
  constexpr std::string_view kSuffix = "/event/up";
  if (topic.size() < kPrefix.size() + kMid.size() + kSuffix.size() + 2) return false;
  if (topic.substr(0, kPrefix.size()) != kPrefix) return false;
  if (topic.substr(topic.size() - kSuffix.size()) != kSuffix) return false;
  const std::string_view inner =
      topic.substr(kPrefix.size(), topic.size() - kPrefix.size() - kSuffix.size());
  const auto mid = inner.find(kMid);
  if (mid == std::string_view::npos || mid == 0) return false;
  application_id = std::string(inner.substr(0, mid));
  dev_eui = std::string(inner.substr(mid + kMid.size()));
  if (application_id.find('/') != std::string::npos) return false;
  return valid_dev_eui(dev_eui);
}

bool parse_uplink(std::string_view text, Uplink& out, std::string& error, std::size_t max_data_bytes) {
  out = Uplink{};
  const json doc = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) {
    error = "not valid JSON";
    return false;
  }
  if (!doc.is_object()) {
    error = "uplink is not a JSON object";
    return false;
  }
  auto info = doc.find("deviceInfo");
  if (info == doc.end() || !info->is_object()) {
    error = "missing object 'deviceInfo'";
    return false;
  }
  if (!get_string(*info, "devEui", out.dev_eui, error, true)) return false;
  if (!valid_dev_eui(out.dev_eui)) {
    error = "deviceInfo.devEui '" + out.dev_eui.substr(0, 40) + "' is not 16 lowercase hex digits";
    return false;
  }
  if (!get_string(*info, "applicationId", out.application_id, error, false)) return false;
  if (!get_string(*info, "deviceName", out.device_name, error, false)) return false;
  if (!get_string(doc, "deduplicationId", out.deduplication_id, error, false)) return false;
  if (!get_string(doc, "time", out.time, error, false)) return false;
  std::uint64_t v = 0;
  if (!get_uint(doc, "fCnt", 0xFFFFFFFFull, v, error)) return false;
  out.f_cnt = static_cast<std::uint32_t>(v);
  if (!get_uint(doc, "fPort", 255, v, error)) return false;
  out.f_port = static_cast<int>(v);
  if (auto c = doc.find("confirmed"); c != doc.end() && !c->is_null()) {
    if (!c->is_boolean()) {
      error = "field 'confirmed' is not a boolean";
      return false;
    }
    out.confirmed = c->get<bool>();
  }
  if (!get_data(doc, out.data, max_data_bytes, error)) return false;
  if (auto rx = doc.find("rxInfo"); rx != doc.end() && !rx->is_null()) {
    if (!rx->is_array()) {
      error = "field 'rxInfo' is not an array";
      return false;
    }
    for (const auto& g : *rx) {
      if (!g.is_object()) {
        error = "rxInfo entry is not an object";
        return false;
      }
      double rssi = 0.0;
      double snr = 0.0;
      if (auto r = g.find("rssi"); r != g.end() && r->is_number()) rssi = r->get<double>();
      if (auto s = g.find("snr"); s != g.end() && s->is_number()) snr = s->get<double>();
      if (!std::isfinite(rssi) || !std::isfinite(snr)) continue;
      if (!out.has_rx_info || rssi > out.rssi_dbm) {
        out.has_rx_info = true;
        out.rssi_dbm = rssi;
        out.snr_db = snr;
        std::string gw;
        if (auto id = g.find("gatewayId"); id != g.end() && id->is_string()) gw = id->get<std::string>();
        out.gateway_id = gw;
      }
    }
  }
  return true;
}

bool parse_downlink(std::string_view text, Downlink& out, std::string& error, std::size_t max_data_bytes) {
  out = Downlink{};
  const json doc = json::parse(text.begin(), text.end(), nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) {
    error = "downlink is not a JSON object";
    return false;
  }
  if (!get_string(doc, "devEui", out.dev_eui, error, true)) return false;
  if (!valid_dev_eui(out.dev_eui)) {
    error = "devEui is not 16 lowercase hex digits";
    return false;
  }
  std::uint64_t v = 0;
  if (!get_uint(doc, "fPort", 255, v, error)) return false;
  out.f_port = static_cast<int>(v);
  if (auto c = doc.find("confirmed"); c != doc.end() && c->is_boolean()) out.confirmed = c->get<bool>();
  return get_data(doc, out.data, max_data_bytes, error);
}

std::string make_uplink_json(const Uplink& up) {
  json doc;
  doc["deduplicationId"] = up.deduplication_id;
  doc["time"] = up.time;
  doc["deviceInfo"] = {{"tenantId", "52f14cd4-c6f1-4fbd-8f87-4025e1d49242"},
                       {"tenantName", "ipt"},
                       {"applicationId", up.application_id},
                       {"applicationName", "ipt-field"},
                       {"deviceProfileName", "buried-node"},
                       {"deviceName", up.device_name},
                       {"devEui", up.dev_eui}};
  doc["devAddr"] = up.dev_eui.size() >= 8 ? up.dev_eui.substr(up.dev_eui.size() - 8) : up.dev_eui;
  doc["adr"] = false;
  doc["dr"] = 0;
  if (up.f_cnt != 0) doc["fCnt"] = up.f_cnt;  // as ChirpStack: defaults omitted
  if (up.f_port != 0) doc["fPort"] = up.f_port;
  doc["confirmed"] = up.confirmed;
  if (!up.data.empty()) doc["data"] = base64_encode(up.data);
  if (up.has_rx_info) {
    doc["rxInfo"] = json::array({{{"gatewayId", up.gateway_id},
                                  {"uplinkId", up.f_cnt},
                                  {"rssi", up.rssi_dbm},
                                  {"snr", up.snr_db},
                                  {"channel", 0},
                                  {"crcStatus", "CRC_OK"}}});
  }
  doc["txInfo"] = {{"frequency", 868100000},
                   {"modulation", {{"lora", {{"bandwidth", 125000}, {"spreadingFactor", 12},
                                             {"codeRate", "CR_4_5"}}}}}};
  return doc.dump();
}

std::string make_downlink_json(const Downlink& down) {
  json doc;
  doc["devEui"] = down.dev_eui;
  doc["confirmed"] = down.confirmed;
  doc["fPort"] = down.f_port;
  doc["data"] = base64_encode(down.data);
  return doc.dump();
}

}  // namespace ipt::radio
