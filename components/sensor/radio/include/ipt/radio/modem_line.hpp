// The serial LoRa modem's line protocol (ASCII, one message per line, '\n' ends, '\r' ignored):
//
//   modem -> host   RX <hex frame> <rssi_dbm> <snr_db>    a frame heard on the air
//                   TXOK | TXERR <text>                   result of the last TX (informational)
//   host  -> modem  TX <hex frame>                        transmit a frame (downlink to the node)
//
// Hex keeps the line binary-safe and lets a reader resynchronise after line noise at the next
// newline. Lines longer than kMaxLineBytes are discarded whole (counted), never buffered without
// bound.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace ipt::radio {

inline constexpr std::size_t kMaxLineBytes = 256;

struct ModemLine {
  enum class Kind { kRx, kTx, kTxOk, kTxError };
  Kind kind{Kind::kRx};
  std::vector<std::uint8_t> frame;
  double rssi_dbm{0.0};
  double snr_db{0.0};
  std::string text;  // TXERR reason
};

std::string to_hex(const std::vector<std::uint8_t>& bytes);
bool from_hex(std::string_view text, std::vector<std::uint8_t>& out);

// Never throws; false with `error` for anything that is not one of the lines above.
bool parse_modem_line(std::string_view line, ModemLine& out, std::string& error);
std::string format_rx_line(const std::vector<std::uint8_t>& frame, double rssi_dbm, double snr_db);
std::string format_tx_line(const std::vector<std::uint8_t>& frame);

// Splits a byte stream into lines, bounded.
class LineSplitter {
 public:
  void feed(const char* data, std::size_t size, const std::function<void(std::string_view)>& on_line);
  std::uint64_t overlong_lines() const { return overlong_; }

 private:
  std::string buffer_;
  bool discarding_{false};
  std::uint64_t overlong_{0};
};

}  // namespace ipt::radio
