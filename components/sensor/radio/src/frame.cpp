#include "ipt/radio/frame.hpp"

#include <cmath>
#include <stdexcept>

#include "ipt/radio/crc16.hpp"

namespace ipt::radio {
namespace {

void put_u16(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v >> 8));
  b.push_back(static_cast<std::uint8_t>(v));
}
void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  put_u16(b, static_cast<std::uint16_t>(v >> 16));
  put_u16(b, static_cast<std::uint16_t>(v));
}
std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
std::uint32_t get_u32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(get_u16(p)) << 16) | get_u16(p + 2);
}

std::uint16_t code12(double value, double base, double step) {
  const double c = std::round((value - base) / step);
  if (!(c > 0.0)) return 0;  // also NaN
  if (c >= kMaxCode12) return kMaxCode12;
  return static_cast<std::uint16_t>(c);
}

DecodeResult fail(DecodeError e, std::string message) { return {e, std::move(message)}; }

struct KindVisitor {
  PayloadKind operator()(const StatusReport&) const { return PayloadKind::kStatus; }
  PayloadKind operator()(const DataChunk&) const { return PayloadKind::kChunk; }
  PayloadKind operator()(const Ack&) const { return PayloadKind::kAck; }
};

}  // namespace

const char* to_string(PayloadKind kind) {
  switch (kind) {
    case PayloadKind::kStatus: return "status";
    case PayloadKind::kChunk: return "chunk";
    case PayloadKind::kAck: return "ack";
  }
  return "unknown";
}

const char* to_string(DecodeError error) {
  switch (error) {
    case DecodeError::kNone: return "ok";
    case DecodeError::kTooShort: return "too short";
    case DecodeError::kTooLong: return "too long";
    case DecodeError::kBadCrc: return "bad CRC";
    case DecodeError::kBadVersion: return "bad version";
    case DecodeError::kUnknownKind: return "unknown kind";
    case DecodeError::kBadLength: return "bad payload length";
    case DecodeError::kBadValue: return "bad field value";
  }
  return "unknown error";
}

bool StatusReport::operator==(const StatusReport& o) const {
  return battery_mv == o.battery_mv && rectified_mv == o.rectified_mv &&
         soc_half_pct == o.soc_half_pct && charging == o.charging && brownout == o.brownout &&
         stored_records == o.stored_records && oldest_record_id == o.oldest_record_id;
}

SoilCodes SoilCodes::quantize(double vwc_m3_m3, double temperature_k, double conductivity_s_m) {
  SoilCodes c;
  c.vwc = code12(vwc_m3_m3, 0.0, kVwcStep);
  c.temperature = code12(temperature_k, kTemperatureBaseK, kTemperatureStepK);
  c.conductivity = code12(conductivity_s_m, 0.0, kConductivityStepSM);
  return c;
}

PayloadKind Frame::kind() const { return std::visit(KindVisitor{}, payload); }

bool can_follow(const StoredReading& prev, const StoredReading& next) {
  if (prev.record_id == 0xFFFFFFFFu || next.record_id != prev.record_id + 1) return false;
  if (next.taken_time_s < prev.taken_time_s) return false;
  const std::uint32_t dt = next.taken_time_s - prev.taken_time_s;
  return dt % 60 == 0 && dt / 60 <= kMaxCode12;
}

std::vector<std::uint8_t> encode(const Frame& frame) {
  std::vector<std::uint8_t> b;
  b.reserve(kMaxFrameBytes);
  b.push_back(kFrameVersion);
  b.push_back(static_cast<std::uint8_t>(frame.kind()));
  put_u32(b, frame.node_id);
  put_u16(b, frame.sequence);
  if (const auto* s = std::get_if<StatusReport>(&frame.payload)) {
    if (s->soc_half_pct > 200) throw std::invalid_argument("status soc_half_pct > 200");
    put_u16(b, s->battery_mv);
    put_u16(b, s->rectified_mv);
    b.push_back(s->soc_half_pct);
    b.push_back(static_cast<std::uint8_t>((s->charging ? 1 : 0) | (s->brownout ? 2 : 0)));
    put_u32(b, s->stored_records);
    put_u32(b, s->oldest_record_id);
  } else if (const auto* c = std::get_if<DataChunk>(&frame.payload)) {
    const auto& r = c->records;
    if (r.empty() || r.size() > kMaxChunkRecords) {
      throw std::invalid_argument("chunk must hold 1.." + std::to_string(kMaxChunkRecords) +
                                  " records, got " + std::to_string(r.size()));
    }
    if (r.front().taken_time_s % 60 != 0) {
      throw std::invalid_argument("chunk record time must be a whole minute");
    }
    put_u32(b, r.front().record_id);
    put_u32(b, r.front().taken_time_s);
    b.push_back(static_cast<std::uint8_t>(r.size()));
    for (std::size_t i = 0; i < r.size(); ++i) {
      std::uint32_t dt_min = 0;
      if (i > 0) {
        if (!can_follow(r[i - 1], r[i])) {
          throw std::invalid_argument("chunk record " + std::to_string(r[i].record_id) +
                                      " cannot follow " + std::to_string(r[i - 1].record_id));
        }
        dt_min = (r[i].taken_time_s - r[i - 1].taken_time_s) / 60;
      }
      const SoilCodes& k = r[i].codes;
      if (k.vwc > kMaxCode12 || k.temperature > kMaxCode12 || k.conductivity > kMaxCode12) {
        throw std::invalid_argument("soil code above 12 bits");
      }
      // Two 24-bit groups: (dt, vwc) and (temperature, conductivity).
      const std::uint32_t a = (dt_min << 12) | k.vwc;
      const std::uint32_t t = (static_cast<std::uint32_t>(k.temperature) << 12) | k.conductivity;
      for (std::uint32_t g : {a, t}) {
        b.push_back(static_cast<std::uint8_t>(g >> 16));
        b.push_back(static_cast<std::uint8_t>(g >> 8));
        b.push_back(static_cast<std::uint8_t>(g));
      }
    }
  } else if (const auto* k = std::get_if<Ack>(&frame.payload)) {
    if (k->last_record_id < k->first_record_id) throw std::invalid_argument("ack last < first");
    put_u32(b, k->first_record_id);
    put_u32(b, k->last_record_id);
  }
  put_u16(b, crc16_ccitt(b.data(), b.size()));
  if (b.size() > kMaxFrameBytes) throw std::invalid_argument("frame exceeds 51 bytes");
  return b;
}

DecodeResult decode(const std::uint8_t* data, std::size_t size, Frame& out) {
  if (data == nullptr || size < kHeaderBytes + kCrcBytes) {
    return fail(DecodeError::kTooShort, "frame of " + std::to_string(size) + " bytes, need at least " +
                                            std::to_string(kHeaderBytes + kCrcBytes));
  }
  if (size > kMaxFrameBytes) {
    return fail(DecodeError::kTooLong, "frame of " + std::to_string(size) + " bytes, at most " +
                                           std::to_string(kMaxFrameBytes));
  }
  const std::uint16_t want = get_u16(data + size - kCrcBytes);
  const std::uint16_t got = crc16_ccitt(data, size - kCrcBytes);
  if (want != got) {
    return fail(DecodeError::kBadCrc, "CRC " + std::to_string(got) + " != frame's " + std::to_string(want));
  }
  if (data[0] != kFrameVersion) {
    return fail(DecodeError::kBadVersion, "version " + std::to_string(data[0]) + ", this build speaks " +
                                              std::to_string(kFrameVersion));
  }
  out.node_id = get_u32(data + 2);
  out.sequence = get_u16(data + 6);
  const std::uint8_t* p = data + kHeaderBytes;
  const std::size_t n = size - kHeaderBytes - kCrcBytes;
  auto bad_length = [&](std::size_t expected) {
    return fail(DecodeError::kBadLength, std::string(to_string(static_cast<PayloadKind>(data[1]))) +
                                             " payload of " + std::to_string(n) + " bytes, expected " +
                                             std::to_string(expected));
  };
  switch (data[1]) {
    case static_cast<std::uint8_t>(PayloadKind::kStatus): {
      if (n != kStatusPayloadBytes) return bad_length(kStatusPayloadBytes);
      StatusReport s;
      s.battery_mv = get_u16(p);
      s.rectified_mv = get_u16(p + 2);
      s.soc_half_pct = p[4];
      if (s.soc_half_pct > 200) {
        return fail(DecodeError::kBadValue, "status soc " + std::to_string(s.soc_half_pct) + " > 200");
      }
      if ((p[5] & ~0x03) != 0) {
        return fail(DecodeError::kBadValue, "status flags " + std::to_string(p[5]) + " has unknown bits");
      }
      s.charging = (p[5] & 1) != 0;
      s.brownout = (p[5] & 2) != 0;
      s.stored_records = get_u32(p + 6);
      s.oldest_record_id = get_u32(p + 10);
      out.payload = s;
      return {};
    }
    case static_cast<std::uint8_t>(PayloadKind::kChunk): {
      if (n < kChunkHeaderBytes + kRecordBytes) return bad_length(kChunkHeaderBytes + kRecordBytes);
      const std::uint32_t first = get_u32(p);
      const std::uint32_t base = get_u32(p + 4);
      const std::size_t count = p[8];
      if (count == 0 || count > kMaxChunkRecords) {
        return fail(DecodeError::kBadValue, "chunk count " + std::to_string(count) + ", expected 1.." +
                                                std::to_string(kMaxChunkRecords));
      }
      if (n != kChunkHeaderBytes + count * kRecordBytes) {
        return bad_length(kChunkHeaderBytes + count * kRecordBytes);
      }
      if (base % 60 != 0) {
        return fail(DecodeError::kBadValue, "chunk base time " + std::to_string(base) +
                                                " s is not a whole minute");
      }
      if (static_cast<std::uint64_t>(first) + count - 1 > 0xFFFFFFFFull) {
        return fail(DecodeError::kBadValue, "chunk record ids overflow 32 bits");
      }
      DataChunk c;
      c.records.reserve(count);
      std::uint64_t t = base;
      for (std::size_t i = 0; i < count; ++i) {
        const std::uint8_t* r = p + kChunkHeaderBytes + i * kRecordBytes;
        const std::uint32_t a = (static_cast<std::uint32_t>(r[0]) << 16) | (r[1] << 8) | r[2];
        const std::uint32_t b = (static_cast<std::uint32_t>(r[3]) << 16) | (r[4] << 8) | r[5];
        const std::uint32_t dt_min = a >> 12;
        if (i == 0 && dt_min != 0) {
          return fail(DecodeError::kBadValue, "chunk first record has dt " + std::to_string(dt_min) + " != 0");
        }
        t += static_cast<std::uint64_t>(dt_min) * 60;
        if (t > 0xFFFFFFFFull) return fail(DecodeError::kBadValue, "chunk record time overflows 32 bits");
        StoredReading s;
        s.record_id = first + static_cast<std::uint32_t>(i);
        s.taken_time_s = static_cast<std::uint32_t>(t);
        s.codes.vwc = static_cast<std::uint16_t>(a & kMaxCode12);
        s.codes.temperature = static_cast<std::uint16_t>(b >> 12);
        s.codes.conductivity = static_cast<std::uint16_t>(b & kMaxCode12);
        c.records.push_back(s);
      }
      out.payload = std::move(c);
      return {};
    }
    case static_cast<std::uint8_t>(PayloadKind::kAck): {
      if (n != kAckPayloadBytes) return bad_length(kAckPayloadBytes);
      Ack k{get_u32(p), get_u32(p + 4)};
      if (k.last_record_id < k.first_record_id) {
        return fail(DecodeError::kBadValue, "ack last " + std::to_string(k.last_record_id) + " < first " +
                                                std::to_string(k.first_record_id));
      }
      out.payload = k;
      return {};
    }
    default:
      return fail(DecodeError::kUnknownKind, "payload kind " + std::to_string(data[1]) + " unknown");
  }
}

}  // namespace ipt::radio
