// libFuzzer target: the ChirpStack v4 MQTT JSON parsers (uplink event, downlink command), the
// topic splitter and base64. Property: never crash; decoded base64 re-encodes canonically.
#include <cstdlib>
#include <string_view>

#include "ipt/radio/chirpstack.hpp"
#include "ipt/radio/frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ipt::radio::Uplink up;
  std::string error;
  if (ipt::radio::parse_uplink(text, up, error)) {
    ipt::radio::Frame f;
    ipt::radio::decode(up.data, f);
    ipt::radio::Uplink again;
    if (!ipt::radio::parse_uplink(ipt::radio::make_uplink_json(up), again, error)) std::abort();
    if (again.data != up.data || again.f_cnt != up.f_cnt || again.dev_eui != up.dev_eui) std::abort();
  }
  ipt::radio::Downlink down;
  ipt::radio::parse_downlink(text, down, error);
  std::string app, eui;
  ipt::radio::parse_uplink_topic(text, app, eui);
  std::vector<std::uint8_t> bytes;
  if (ipt::radio::base64_decode(text, bytes)) {
    std::vector<std::uint8_t> back;
    if (!ipt::radio::base64_decode(ipt::radio::base64_encode(bytes), back) || back != bytes) std::abort();
  }
  return 0;
}
