#include "ipt/radio/lora_airtime.hpp"

#include <algorithm>
#include <cmath>

namespace ipt::radio {

bool LoraParams::low_data_rate_optimize() const {
  return std::ldexp(1.0, spreading_factor) / bandwidth_hz > 0.016;
}

double lora_time_on_air_s(std::size_t payload_bytes, const LoraParams& p) {
  const double t_sym = std::ldexp(1.0, p.spreading_factor) / p.bandwidth_hz;
  const double t_preamble = (p.preamble_symbols + 4.25) * t_sym;
  const int de = p.low_data_rate_optimize() ? 1 : 0;
  const int h = p.explicit_header ? 0 : 1;
  const double num = 8.0 * static_cast<double>(payload_bytes) - 4.0 * p.spreading_factor + 28.0 +
                     16.0 * (p.crc_on ? 1 : 0) - 20.0 * h;
  const double den = 4.0 * (p.spreading_factor - 2 * de);
  const double n_payload =
      8.0 + std::max(std::ceil(num / den) * (p.coding_rate_denominator), 0.0);
  return t_preamble + n_payload * t_sym;
}

}  // namespace ipt::radio
