// The radio frame between a buried node and the field gateway (no DDS, no I/O).
//
// One frame fits one LoRa payload at the slowest data rates (51 bytes, EU868 DR0-DR2). Layout,
// big-endian, every field fixed-size so a frame can be checked before anything is trusted:
//
//   offset size  field
//   0      1     version        kFrameVersion; any other value is rejected
//   1      1     kind           PayloadKind
//   2      4     node_id        the node's radio id (the bridge names it "node-<id>" on DDS)
//   6      2     sequence       per node and direction, +1 per frame sent (wraps at 65536)
//   8      n     payload        exactly the size its kind defines (see below)
//   8+n    2     crc            CRC-16/CCITT-FALSE over bytes [0, 8+n)
//
// Payloads:
//   STATUS (14 B)   battery_mv u16, rectified_mv u16, soc u8 (0..200 = 0..100 % in 0.5 % steps),
//                   flags u8 (bit0 charging, bit1 brownout), stored_records u32, oldest_record_id u32
//   CHUNK (9+6k B)  first_record_id u32, base_time_s u32 (Unix s), count u8 (1..kMaxChunkRecords),
//                   then k records of 48 bits: dt_min u12 (minutes after the previous record,
//                   the first after base_time_s), vwc u12, temperature u12, conductivity u12 (codes
//                   of SoilCodes). Record ids are consecutive: first_record_id + i.
//   ACK (8 B)       first_record_id u32, last_record_id u32 (inclusive): "the fleet side holds
//                   these; delete them". Sent gateway -> node.
//
// Soil readings are stored on the node as the sensor's own integer codes, so what crosses the
// radio is exactly what the node measured: the round trip is bit-exact.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace ipt::radio {

inline constexpr std::size_t kMaxFrameBytes = 51;
inline constexpr std::uint8_t kFrameVersion = 1;
inline constexpr std::size_t kHeaderBytes = 8;
inline constexpr std::size_t kCrcBytes = 2;
inline constexpr std::size_t kStatusPayloadBytes = 14;
inline constexpr std::size_t kChunkHeaderBytes = 9;
inline constexpr std::size_t kRecordBytes = 6;
inline constexpr std::size_t kAckPayloadBytes = 8;
// (51 - 8 - 2 - 9) / 6 = 5 readings per chunk.
inline constexpr std::size_t kMaxChunkRecords =
    (kMaxFrameBytes - kHeaderBytes - kCrcBytes - kChunkHeaderBytes) / kRecordBytes;
inline constexpr std::uint16_t kMaxCode12 = 0x0FFF;

enum class PayloadKind : std::uint8_t { kStatus = 1, kChunk = 2, kAck = 3 };

const char* to_string(PayloadKind kind);

// Status report of the node: battery, receiver coil, store.
struct StatusReport {
  std::uint16_t battery_mv{0};
  std::uint16_t rectified_mv{0};
  std::uint8_t soc_half_pct{0};  // 0..200
  bool charging{false};
  bool brownout{false};
  std::uint32_t stored_records{0};
  std::uint32_t oldest_record_id{0};

  double battery_voltage_v() const { return battery_mv * 1e-3; }
  double rectified_voltage_v() const { return rectified_mv * 1e-3; }
  double state_of_charge() const { return soc_half_pct / 200.0; }
  bool operator==(const StatusReport& o) const;
};

// Sensor codes of one soil reading (12 bits each) and their physical meaning.
struct SoilCodes {
  static constexpr double kVwcStep = 0.6 / kMaxCode12;  // m^3/m^3 per code, 0..0.6
  static constexpr double kTemperatureBaseK = 243.15;   // code 0 = -30 C
  static constexpr double kTemperatureStepK = 0.02;     // 243.15 .. 325.05 K
  static constexpr double kConductivityStepSM = 0.001;  // 0 .. 4.095 S/m
  std::uint16_t vwc{0};
  std::uint16_t temperature{0};
  std::uint16_t conductivity{0};

  double volumetric_water_content() const { return vwc * kVwcStep; }
  double soil_temperature_k() const { return kTemperatureBaseK + temperature * kTemperatureStepK; }
  double bulk_conductivity_s_m() const { return conductivity * kConductivityStepSM; }
  // Nearest code of a physical value, saturated at the ends of the range.
  static SoilCodes quantize(double vwc_m3_m3, double temperature_k, double conductivity_s_m);
  bool operator==(const SoilCodes& o) const {
    return vwc == o.vwc && temperature == o.temperature && conductivity == o.conductivity;
  }
};

struct StoredReading {
  std::uint32_t record_id{0};
  std::uint32_t taken_time_s{0};  // Unix seconds, a whole minute
  SoilCodes codes;
  bool operator==(const StoredReading& o) const {
    return record_id == o.record_id && taken_time_s == o.taken_time_s && codes == o.codes;
  }
};

struct DataChunk {
  std::vector<StoredReading> records;  // 1..kMaxChunkRecords, consecutive ids, rising times
  std::uint32_t first_record_id() const { return records.empty() ? 0 : records.front().record_id; }
  std::uint32_t last_record_id() const { return records.empty() ? 0 : records.back().record_id; }
  bool operator==(const DataChunk& o) const { return records == o.records; }
};

struct Ack {
  std::uint32_t first_record_id{0};
  std::uint32_t last_record_id{0};
  bool operator==(const Ack& o) const {
    return first_record_id == o.first_record_id && last_record_id == o.last_record_id;
  }
};

using Payload = std::variant<StatusReport, DataChunk, Ack>;

struct Frame {
  std::uint32_t node_id{0};
  std::uint16_t sequence{0};
  Payload payload;
  PayloadKind kind() const;
};

enum class DecodeError {
  kNone = 0,
  kTooShort,       // fewer bytes than header + CRC
  kTooLong,        // more than kMaxFrameBytes
  kBadCrc,         // CRC mismatch: corrupted or not a frame of ours
  kBadVersion,     // unknown protocol version
  kUnknownKind,    // payload kind not defined
  kBadLength,      // payload size does not match its kind (truncated or padded)
  kBadValue,       // a field out of its range (count 0, soc > 200, last < first, id overflow)
};

const char* to_string(DecodeError error);

struct DecodeResult {
  DecodeError error{DecodeError::kNone};
  std::string message;  // human-readable: what was wrong, with the numbers
  bool ok() const { return error == DecodeError::kNone; }
};

// Never throws, never reads outside [data, data + size). On error `out` is unspecified.
DecodeResult decode(const std::uint8_t* data, std::size_t size, Frame& out);
inline DecodeResult decode(const std::vector<std::uint8_t>& bytes, Frame& out) {
  return decode(bytes.data(), bytes.size(), out);
}

// Throws std::invalid_argument when the frame cannot be encoded (empty or oversized chunk,
// non-consecutive ids, times not whole minutes apart or more than 4095 min apart, codes > 12 bits).
std::vector<std::uint8_t> encode(const Frame& frame);

// True when `next` can follow `prev` in one chunk (consecutive id, 0..4095 whole minutes later).
bool can_follow(const StoredReading& prev, const StoredReading& next);

}  // namespace ipt::radio
