// Time on air of one LoRa packet (Semtech AN1200.13 / SX1276 datasheet section 4.1.1.7). The node
// simulator uses it with the duty-cycle limit to decide when it may send next.
#pragma once

#include <cstddef>

namespace ipt::radio {

struct LoraParams {
  int spreading_factor{7};     // 7..12
  double bandwidth_hz{125e3};
  int coding_rate_denominator{5};  // 4/5 .. 4/8 -> 5..8
  int preamble_symbols{8};
  bool explicit_header{true};
  bool crc_on{true};
  // Low data rate optimisation is mandated when the symbol time exceeds 16 ms (SF11/12 at 125 kHz).
  bool low_data_rate_optimize() const;
};

// `payload_bytes` is the PHY payload (LoRaWAN adds 13 bytes of MAC header, FPort and MIC).
double lora_time_on_air_s(std::size_t payload_bytes, const LoraParams& p);

}  // namespace ipt::radio
