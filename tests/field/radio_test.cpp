// Tier 1: the radio protocol alone (frames, CRC, ChirpStack JSON, modem lines, airtime).
#include <gtest/gtest.h>

#include <random>

#include "ipt/radio/chirpstack.hpp"
#include "ipt/radio/crc16.hpp"
#include "ipt/radio/frame.hpp"
#include "ipt/radio/lora_airtime.hpp"
#include "ipt/radio/modem_line.hpp"

using namespace ipt::radio;

namespace {

DataChunk make_chunk(std::uint32_t first, std::size_t n, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> code(0, kMaxCode12);
  std::uniform_int_distribution<int> dt(0, kMaxCode12);
  DataChunk c;
  std::uint32_t t = 1700000040;  // a whole minute
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) t += 60u * static_cast<std::uint32_t>(dt(rng));
    c.records.push_back({first + static_cast<std::uint32_t>(i), t,
                         {static_cast<std::uint16_t>(code(rng)), static_cast<std::uint16_t>(code(rng)),
                          static_cast<std::uint16_t>(code(rng))}});
  }
  return c;
}

}  // namespace

TEST(RadioCrc, CcittFalseCheckValue) {
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc16_ccitt(check, sizeof check), 0x29B1);
}

TEST(RadioFrame, StatusRoundTrip) {
  Frame f{42, 65535, StatusReport{3700, 12345, 151, true, false, 240, 17}};
  const auto bytes = encode(f);
  EXPECT_EQ(bytes.size(), kHeaderBytes + kStatusPayloadBytes + kCrcBytes);
  Frame g;
  const auto r = decode(bytes, g);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(g.node_id, 42u);
  EXPECT_EQ(g.sequence, 65535);
  ASSERT_EQ(g.kind(), PayloadKind::kStatus);
  EXPECT_EQ(std::get<StatusReport>(g.payload), std::get<StatusReport>(f.payload));
  EXPECT_NEAR(std::get<StatusReport>(g.payload).state_of_charge(), 0.755, 1e-12);
}

TEST(RadioFrame, FullChunkFitsLoraPayloadAndRoundTripsBitExact) {
  std::mt19937_64 rng(7);
  EXPECT_EQ(kMaxChunkRecords, 5u);
  for (int trial = 0; trial < 200; ++trial) {
    Frame f{0xDEADBEEF, static_cast<std::uint16_t>(trial), make_chunk(1000u * trial, 1 + trial % 5, rng)};
    const auto bytes = encode(f);
    EXPECT_LE(bytes.size(), kMaxFrameBytes);
    Frame g;
    const auto r = decode(bytes, g);
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_EQ(g.kind(), PayloadKind::kChunk);
    EXPECT_EQ(std::get<DataChunk>(g.payload), std::get<DataChunk>(f.payload)) << "trial " << trial;
  }
}

TEST(RadioFrame, AckRoundTrip) {
  Frame f{1, 2, Ack{100, 104}};
  Frame g;
  ASSERT_TRUE(decode(encode(f), g).ok());
  EXPECT_EQ(std::get<Ack>(g.payload), (Ack{100, 104}));
}

TEST(RadioFrame, EncoderRefusesWhatCannotBeSent) {
  std::mt19937_64 rng(1);
  EXPECT_THROW(encode(Frame{1, 1, DataChunk{}}), std::invalid_argument);
  EXPECT_THROW(encode(Frame{1, 1, make_chunk(1, 6, rng)}), std::invalid_argument);
  auto c = make_chunk(1, 3, rng);
  c.records[2].record_id = 9;  // not consecutive
  EXPECT_THROW(encode(Frame{1, 1, c}), std::invalid_argument);
  c = make_chunk(1, 2, rng);
  c.records[1].taken_time_s = c.records[0].taken_time_s + 61;  // not whole minutes
  EXPECT_THROW(encode(Frame{1, 1, c}), std::invalid_argument);
  EXPECT_THROW(encode(Frame{1, 1, Ack{5, 4}}), std::invalid_argument);
}

TEST(RadioFrame, RejectsTruncationEveryLength) {
  std::mt19937_64 rng(3);
  const auto bytes = encode(Frame{9, 9, make_chunk(50, 5, rng)});
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    Frame g;
    const auto r = decode(bytes.data(), n, g);
    EXPECT_FALSE(r.ok()) << "truncated to " << n;
    EXPECT_FALSE(r.message.empty());
  }
}

TEST(RadioFrame, RejectsEverySingleBitFlip) {
  std::mt19937_64 rng(4);
  const auto bytes = encode(Frame{9, 9, make_chunk(50, 4, rng)});
  for (std::size_t i = 0; i < bytes.size() * 8; ++i) {
    auto b = bytes;
    b[i / 8] ^= static_cast<std::uint8_t>(1u << (i % 8));
    Frame g;
    EXPECT_EQ(decode(b, g).error, DecodeError::kBadCrc) << "bit " << i;
  }
}

TEST(RadioFrame, RejectsStructuralErrorsWithValidCrc) {
  auto with_crc = [](std::vector<std::uint8_t> b) {
    const auto c = crc16_ccitt(b.data(), b.size());
    b.push_back(static_cast<std::uint8_t>(c >> 8));
    b.push_back(static_cast<std::uint8_t>(c));
    return b;
  };
  Frame g;
  EXPECT_EQ(decode(with_crc({2, 1, 0, 0, 0, 1, 0, 1}), g).error, DecodeError::kBadVersion);
  EXPECT_EQ(decode(with_crc({1, 9, 0, 0, 0, 1, 0, 1}), g).error, DecodeError::kUnknownKind);
  EXPECT_EQ(decode(with_crc({1, 1, 0, 0, 0, 1, 0, 1, 0}), g).error, DecodeError::kBadLength);
  std::vector<std::uint8_t> chunk0 = {1, 2, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0};
  chunk0.resize(8 + 9 + 6, 0);
  EXPECT_EQ(decode(with_crc(chunk0), g).error, DecodeError::kBadValue);  // count 0
  // Found by the fuzzer: a base time that is not a whole minute could not be re-encoded.
  std::vector<std::uint8_t> odd = {1, 2, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1, 0, 0, 0, 7, 1, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(decode(with_crc(odd), g).error, DecodeError::kBadValue);
  std::vector<std::uint8_t> ack = {1, 3, 0, 0, 0, 1, 0, 1, 0, 0, 0, 9, 0, 0, 0, 3};
  EXPECT_EQ(decode(with_crc(ack), g).error, DecodeError::kBadValue);  // last < first
  std::vector<std::uint8_t> big(60, 0);
  EXPECT_EQ(decode(big, g).error, DecodeError::kTooLong);
}

TEST(RadioFrame, RandomGarbageNeverDecodesAsValidMostOfTheTime) {
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    std::vector<std::uint8_t> b(1 + i % 51);
    for (auto& x : b) x = static_cast<std::uint8_t>(byte(rng));
    Frame g;
    if (decode(b, g).ok()) ++accepted;
  }
  // A CRC-16 lets about 1 in 65536 through, and the structure checks catch most of those.
  EXPECT_LE(accepted, 2);
}

TEST(RadioSoil, QuantizeSaturatesAndRoundTrips) {
  const auto c = SoilCodes::quantize(0.3, 293.15, 0.25);
  EXPECT_NEAR(c.volumetric_water_content(), 0.3, SoilCodes::kVwcStep);
  EXPECT_NEAR(c.soil_temperature_k(), 293.15, SoilCodes::kTemperatureStepK);
  EXPECT_NEAR(c.bulk_conductivity_s_m(), 0.25, SoilCodes::kConductivityStepSM);
  const auto lo = SoilCodes::quantize(-1.0, 0.0, -5.0);
  EXPECT_EQ(lo.vwc, 0);
  EXPECT_EQ(lo.temperature, 0);
  const auto hi = SoilCodes::quantize(5.0, 1000.0, 100.0);
  EXPECT_EQ(hi.vwc, kMaxCode12);
  EXPECT_EQ(hi.conductivity, kMaxCode12);
}

TEST(RadioChirpstack, UplinkRoundTripAndDefaultsOmitted) {
  Uplink up;
  up.application_id = "app-1";
  up.dev_eui = dev_eui_for_node(7);
  up.device_name = "node-7";
  up.f_cnt = 0;  // omitted in JSON, like ChirpStack
  up.f_port = kFramePort;
  up.data = encode(Frame{7, 3, Ack{1, 2}});
  up.has_rx_info = true;
  up.rssi_dbm = -117.0;
  up.snr_db = -12.5;
  up.gateway_id = "0016c001ff10a235";
  const auto json = make_uplink_json(up);
  EXPECT_EQ(json.find("fCnt"), std::string::npos);
  Uplink got;
  std::string err;
  ASSERT_TRUE(parse_uplink(json, got, err)) << err;
  EXPECT_EQ(got.dev_eui, up.dev_eui);
  EXPECT_EQ(got.f_cnt, 0u);
  EXPECT_EQ(got.f_port, kFramePort);
  EXPECT_EQ(got.data, up.data);
  EXPECT_DOUBLE_EQ(got.rssi_dbm, -117.0);
  EXPECT_DOUBLE_EQ(got.snr_db, -12.5);
}

TEST(RadioChirpstack, ParsesARealShapedUplink) {
  const char* json = R"({"deduplicationId":"3ac7e3c4-4401-4b8d-9386-a5c902f9202d","time":"2023-01-01T00:00:00+00:00",
    "deviceInfo":{"tenantId":"t","tenantName":"ChirpStack","applicationId":"17c82e96-be03-4f38-aef3-f83d48582d97",
    "applicationName":"Test","deviceProfileId":"p","deviceProfileName":"E","deviceName":"Test device",
    "devEui":"0101010101010101","tags":{"key":"value"}},"devAddr":"00189440","dr":1,"fCnt":4,"fPort":1,
    "data":"qg==","rxInfo":[{"gatewayId":"0016c001f153a14c","uplinkId":4217106255,"rssi":-36,"snr":10.5,
    "context":"E3OWOQ=="},{"gatewayId":"x","rssi":-90,"snr":1}],"txInfo":{"frequency":867100000,
    "modulation":{"lora":{"bandwidth":125000,"spreadingFactor":11,"codeRate":"CR_4_5"}}}})";
  Uplink got;
  std::string err;
  ASSERT_TRUE(parse_uplink(json, got, err)) << err;
  EXPECT_EQ(got.f_cnt, 4u);
  EXPECT_EQ(got.data, std::vector<std::uint8_t>{0xaa});
  EXPECT_DOUBLE_EQ(got.rssi_dbm, -36.0);
  EXPECT_EQ(got.gateway_id, "0016c001f153a14c");
}

TEST(RadioChirpstack, RejectsBadUplinksWithReasons) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "not valid JSON"},
      {"[1,2]", "not a JSON object"},
      {"{}", "deviceInfo"},
      {R"({"deviceInfo":{"devEui":"XYZ"}})", "devEui"},
      {R"({"deviceInfo":{"devEui":"0101010101010101"},"fCnt":-1})", "fCnt"},
      {R"({"deviceInfo":{"devEui":"0101010101010101"},"fCnt":"7"})", "fCnt"},
      {R"({"deviceInfo":{"devEui":"0101010101010101"},"fPort":300})", "fPort"},
      {R"({"deviceInfo":{"devEui":"0101010101010101"},"data":"@@@"})", "base64"},
      {R"({"deviceInfo":{"devEui":"0101010101010101"},"data":"qh=="})", "base64"},
      {R"({"deviceInfo":{"devEui":"0101010101010101"},"rxInfo":{}})", "rxInfo"},
  };
  for (const auto& [json, why] : cases) {
    Uplink got;
    std::string err;
    EXPECT_FALSE(parse_uplink(json, got, err)) << json;
    EXPECT_NE(err.find(why), std::string::npos) << json << " -> " << err;
  }
}

TEST(RadioChirpstack, TopicsAndDownlink) {
  const std::string eui = dev_eui_for_node(0x1234);
  EXPECT_TRUE(valid_dev_eui(eui));
  std::string app, dev;
  ASSERT_TRUE(parse_uplink_topic(uplink_topic("app-1", eui), app, dev));
  EXPECT_EQ(app, "app-1");
  EXPECT_EQ(dev, eui);
  EXPECT_FALSE(parse_uplink_topic(downlink_topic("app-1", eui), app, dev));
  EXPECT_FALSE(parse_uplink_topic("application//device/" + eui + "/event/up", app, dev));
  Downlink d{eui, false, kFramePort, {1, 2, 3, 250}};
  Downlink g;
  std::string err;
  ASSERT_TRUE(parse_downlink(make_downlink_json(d), g, err)) << err;
  EXPECT_EQ(g.data, d.data);
  EXPECT_EQ(g.f_port, kFramePort);
}

// ChirpStack v4 topics carry the application's UUID (chirpstack/src/integration/mod.rs parses a
// downlink topic's id with Uuid::from_str; Uuid's Display, used for the uplink topics, is lowercase).
TEST(RadioChirpstack, ApplicationIdIsChirpstacksUuid) {
  EXPECT_TRUE(valid_application_id("5f0c1d2e-8a4b-4c3d-9e6f-7a8b9c0d1e2f"));
  for (const char* bad : {"ipt-field", "", "5F0C1D2E-8A4B-4C3D-9E6F-7A8B9C0D1E2F", "5f0c1d2e8a4b4c3d9e6f7a8b9c0d1e2f",
                          "5f0c1d2e-8a4b-4c3d-9e6f-7a8b9c0d1e2", "5f0c1d2e-8a4b-4c3d-9e6f-7a8b9c0d1e2g",
                          "5f0c1d2e-8a4b-4c3d-9e6f_7a8b9c0d1e2f"}) {
    EXPECT_FALSE(valid_application_id(bad)) << bad;
  }
}

// A `data` text longer than any payload of the allowed size is refused by its length, before the
// base64 decoder allocates anything.
TEST(RadioChirpstack, LongDataIsRefusedBeforeDecoding) {
  Uplink up;
  up.dev_eui = "0101010101010101";
  up.data.assign(51, 0xAB);
  Uplink got;
  std::string err;
  ASSERT_TRUE(parse_uplink(make_uplink_json(up), got, err, 51)) << err;
  EXPECT_EQ(got.data, up.data);
  up.data.push_back(0xCD);  // 52 bytes: 72 base64 characters, over the 68 of 51 bytes
  EXPECT_FALSE(parse_uplink(make_uplink_json(up), got, err, 51));
  EXPECT_NE(err.find("72 base64 characters, more than the 68 of a 51-byte payload (not decoded)"), std::string::npos) << err;
  EXPECT_TRUE(got.data.empty());
  // The default limit is LoRaWAN's largest application payload, 242 bytes.
  up.data.assign(242, 1);
  EXPECT_TRUE(parse_uplink(make_uplink_json(up), got, err)) << err;
  up.data.assign(243, 1);
  EXPECT_FALSE(parse_uplink(make_uplink_json(up), got, err));
  // Not a string at all is its own error; the downlink parser applies the same limit.
  EXPECT_FALSE(parse_uplink(R"({"deviceInfo":{"devEui":"0101010101010101"},"data":7})", got, err));
  EXPECT_NE(err.find("'data' is not a string"), std::string::npos) << err;
  Downlink d{"0101010101010101", false, kFramePort, std::vector<std::uint8_t>(60, 2)};
  Downlink gd;
  EXPECT_FALSE(parse_downlink(make_downlink_json(d), gd, err, 51));
  EXPECT_NE(err.find("not decoded"), std::string::npos) << err;
}

TEST(RadioBase64, AllLengths) {
  std::mt19937_64 rng(5);
  for (std::size_t n = 0; n < 64; ++n) {
    std::vector<std::uint8_t> b(n);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    std::vector<std::uint8_t> out;
    ASSERT_TRUE(base64_decode(base64_encode(b), out));
    EXPECT_EQ(out, b);
  }
}

TEST(RadioModem, LinesRoundTripAndJunkIsRejected) {
  const std::vector<std::uint8_t> f = encode(Frame{3, 4, Ack{1, 1}});
  ModemLine m;
  std::string err;
  std::string rx = format_rx_line(f, -120.5, -7.25);
  rx.pop_back();
  ASSERT_TRUE(parse_modem_line(rx, m, err)) << err;
  EXPECT_EQ(m.kind, ModemLine::Kind::kRx);
  EXPECT_EQ(m.frame, f);
  EXPECT_NEAR(m.rssi_dbm, -120.5, 0.05);
  std::string tx = format_tx_line(f);
  tx.pop_back();
  ASSERT_TRUE(parse_modem_line(tx, m, err));
  EXPECT_EQ(m.kind, ModemLine::Kind::kTx);
  for (const char* junk : {"", "RX", "RX zz 1 2", "RX 0a0 1 2", "RX 0a 1", "RX 0a x y", "HELLO", "TX 0a 1"}) {
    EXPECT_FALSE(parse_modem_line(junk, m, err)) << junk;
  }
  LineSplitter s;
  std::vector<std::string> lines;
  const std::string stream = "a\r\n\nb\n" + std::string(300, 'x') + "\nc\n";
  s.feed(stream.data(), stream.size(), [&](std::string_view l) { lines.emplace_back(l); });
  EXPECT_EQ(lines, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(s.overlong_lines(), 1u);
}

TEST(RadioAirtime, MatchesSemtechCalculator) {
  // Reference values of the Semtech LoRa calculator (125 kHz, CR 4/5, 8 symbols preamble, CRC on).
  LoraParams p;
  p.spreading_factor = 7;
  EXPECT_NEAR(lora_time_on_air_s(51 + 13, p), 0.1182, 0.001);
  p.spreading_factor = 12;
  EXPECT_NEAR(lora_time_on_air_s(51 + 13, p), 2.793, 0.01);
  EXPECT_TRUE(p.low_data_rate_optimize());
}
