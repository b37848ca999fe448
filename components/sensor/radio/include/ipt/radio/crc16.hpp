// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor): check("123456789")
// = 0x29B1. Chosen over CRC-32 because two bytes of a 51-byte payload matter and the LoRa PHY
// already carries its own CRC; this one catches what the modem, the serial line or a gateway
// integration corrupts after the PHY check.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ipt::radio {

inline std::uint16_t crc16_ccitt(const std::uint8_t* data, std::size_t size,
                                 std::uint16_t crc = 0xFFFF) {
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= static_cast<std::uint16_t>(data[i]) << 8;
    for (int b = 0; b < 8; ++b) {
      crc = (crc & 0x8000) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                                : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

}  // namespace ipt::radio
