#include "ipt/radio/modem_line.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "ipt/radio/frame.hpp"

namespace ipt::radio {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::vector<std::string_view> split_words(std::string_view s) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < s.size() && words.size() < 8) {
    while (i < s.size() && s[i] == ' ') ++i;
    const std::size_t start = i;
    while (i < s.size() && s[i] != ' ') ++i;
    if (i > start) words.push_back(s.substr(start, i - start));
  }
  return words;
}

bool parse_number(std::string_view word, double& out) {
  if (word.empty() || word.size() > 24) return false;
  char buf[32];
  word.copy(buf, word.size());
  buf[word.size()] = '\0';
  char* end = nullptr;
  out = std::strtod(buf, &end);
  return end == buf + word.size() && std::isfinite(out);
}

}  // namespace

std::string to_hex(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s;
  s.reserve(bytes.size() * 2);
  for (std::uint8_t b : bytes) {
    s.push_back(kDigits[b >> 4]);
    s.push_back(kDigits[b & 15]);
  }
  return s;
}

bool from_hex(std::string_view text, std::vector<std::uint8_t>& out) {
  out.clear();
  if (text.size() % 2 != 0) return false;
  for (std::size_t i = 0; i < text.size(); i += 2) {
    const int hi = hex_value(text[i]);
    const int lo = hex_value(text[i + 1]);
    if (hi < 0 || lo < 0) return false;
    out.push_back(static_cast<std::uint8_t>(hi << 4 | lo));
  }
  return true;
}

bool parse_modem_line(std::string_view line, ModemLine& out, std::string& error) {
  out = ModemLine{};
  if (line.size() > kMaxLineBytes) {
    error = "line of " + std::to_string(line.size()) + " bytes is too long";
    return false;
  }
  const auto w = split_words(line);
  if (w.empty()) {
    error = "empty line";
    return false;
  }
  if (w[0] == "TXOK" && w.size() == 1) {
    out.kind = ModemLine::Kind::kTxOk;
    return true;
  }
  if (w[0] == "TXERR") {
    out.kind = ModemLine::Kind::kTxError;
    out.text = std::string(line.substr(std::min<std::size_t>(line.size(), 6)));
    return true;
  }
  const bool rx = w[0] == "RX";
  if (!rx && w[0] != "TX") {
    error = "unknown modem line starting '" + std::string(w[0].substr(0, 16)) + "'";
    return false;
  }
  if ((rx && w.size() != 4) || (!rx && w.size() != 2)) {
    error = std::string(rx ? "RX" : "TX") + " line with " + std::to_string(w.size()) + " words";
    return false;
  }
  if (!from_hex(w[1], out.frame)) {
    error = "frame is not an even number of hex digits";
    return false;
  }
  if (out.frame.empty() || out.frame.size() > kMaxFrameBytes) {
    error = "frame of " + std::to_string(out.frame.size()) + " bytes, expected 1.." +
            std::to_string(kMaxFrameBytes);
    return false;
  }
  out.kind = rx ? ModemLine::Kind::kRx : ModemLine::Kind::kTx;
  if (rx && (!parse_number(w[2], out.rssi_dbm) || !parse_number(w[3], out.snr_db))) {
    error = "RX line has a non-numeric rssi or snr";
    return false;
  }
  return true;
}

std::string format_rx_line(const std::vector<std::uint8_t>& frame, double rssi_dbm, double snr_db) {
  char tail[64];
  std::snprintf(tail, sizeof tail, " %.1f %.1f\n", rssi_dbm, snr_db);
  return "RX " + to_hex(frame) + tail;
}

std::string format_tx_line(const std::vector<std::uint8_t>& frame) { return "TX " + to_hex(frame) + "\n"; }

void LineSplitter::feed(const char* data, std::size_t size,
                        const std::function<void(std::string_view)>& on_line) {
  for (std::size_t i = 0; i < size; ++i) {
    const char c = data[i];
    if (c == '\n') {
      if (!discarding_ && !buffer_.empty()) on_line(buffer_);
      buffer_.clear();
      discarding_ = false;
    } else if (c == '\r') {
      continue;
    } else if (!discarding_) {
      if (buffer_.size() >= kMaxLineBytes) {
        ++overlong_;
        discarding_ = true;
        buffer_.clear();
      } else {
        buffer_.push_back(c);
      }
    }
  }
}

}  // namespace ipt::radio
