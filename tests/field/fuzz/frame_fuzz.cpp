// libFuzzer target: the radio frame decoder and the modem line parser. Properties: never crash,
// and a frame that decodes re-encodes to exactly the same bytes (the format is canonical).
#include <cstdlib>
#include <string_view>

#include "ipt/radio/frame.hpp"
#include "ipt/radio/modem_line.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ipt::radio::Frame frame;
  if (ipt::radio::decode(data, size, frame).ok()) {
    const auto again = ipt::radio::encode(frame);
    if (again.size() != size || !std::equal(again.begin(), again.end(), data)) std::abort();
  }
  ipt::radio::ModemLine line;
  std::string error;
  ipt::radio::parse_modem_line(std::string_view(reinterpret_cast<const char*>(data), size), line, error);
  ipt::radio::LineSplitter splitter;
  splitter.feed(reinterpret_cast<const char*>(data), size, [](std::string_view l) {
    ipt::radio::ModemLine m;
    std::string e;
    if (ipt::radio::parse_modem_line(l, m, e) && m.kind == ipt::radio::ModemLine::Kind::kRx) {
      ipt::radio::Frame f;
      ipt::radio::decode(m.frame, f);
    }
  });
  return 0;
}
