// Tier 3: the bridge's logic and custody store, with recorded outputs instead of DDS.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <cmath>
#include <random>

#include "ipt/bridge/bridge_core.hpp"
#include "ipt/radio/frame.hpp"

using namespace ipt::bridge;
using namespace ipt::radio;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  TempDir() {
    char tmpl[] = "/tmp/ipt-field-bridge-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string path;
};

struct Recorder : BridgeOutputs {
  std::vector<StatusEvent> statuses;
  std::vector<DataEvent> data_events;
  std::vector<Ack> acks;
  void status(const StatusEvent& e) override { statuses.push_back(e); }
  bool data(const DataEvent& e) override {
    data_events.push_back(e);
    return true;
  }
  void downlink(const std::string&, std::uint32_t, const std::string&, const std::vector<std::uint8_t>& f) override {
    Frame fr;
    ASSERT_TRUE(decode(f, fr).ok());
    acks.push_back(std::get<Ack>(fr.payload));
  }
};

std::vector<std::uint8_t> chunk_frame(std::uint32_t first, std::size_t n, std::uint16_t seq) {
  DataChunk c;
  for (std::size_t i = 0; i < n; ++i) {
    c.records.push_back({first + static_cast<std::uint32_t>(i), 1700000040u + 3600u * static_cast<std::uint32_t>(i),
                         {static_cast<std::uint16_t>(100 + i), 2000, 300}});
  }
  return encode(Frame{1, seq, c});
}

constexpr std::int64_t kT0 = 1700000000LL * 1000000000LL;

}  // namespace

TEST(BridgeCoreTest, StatusBecomesEventWithLossEstimate) {
  TempDir dir;
  BridgeStore store(dir.path + "/b.sqlite");
  Recorder out;
  BridgeCore core(BridgeParams{}, store, out);
  for (std::uint16_t seq : {10, 11, 15, 16}) {
    const auto f = encode(Frame{1, seq, StatusReport{3900, 12000, 150, true, false, 5, 1}});
    core.on_uplink(f.data(), f.size(), RxMeta{-110, -3, ""}, kT0);
  }
  ASSERT_EQ(out.statuses.size(), 4u);
  EXPECT_EQ(out.statuses.back().node, "node-1");
  EXPECT_NEAR(out.statuses.back().report.rectified_voltage_v(), 12.0, 1e-9);
  EXPECT_GT(out.statuses.back().loss_ratio, 0.05);  // 3 of 7 frames missing
  EXPECT_EQ(out.statuses.back().last_charge_ns, kT0);
}

TEST(BridgeCoreTest, GarbageIsCountedNeverPublished) {
  TempDir dir;
  BridgeStore store(dir.path + "/b.sqlite");
  Recorder out;
  BridgeCore core(BridgeParams{}, store, out);
  std::mt19937_64 rng(1);
  for (int i = 0; i < 500; ++i) {
    std::vector<std::uint8_t> junk(1 + i % 60);
    for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
    core.on_uplink(junk.data(), junk.size(), RxMeta{}, kT0);
  }
  auto ok = chunk_frame(1, 3, 1);
  ok[12] ^= 0x40;
  core.on_uplink(ok.data(), ok.size(), RxMeta{}, kT0);
  const auto ack = encode(Frame{1, 2, Ack{1, 2}});
  core.on_uplink(ack.data(), ack.size(), RxMeta{}, kT0);
  EXPECT_EQ(core.counters().frames_bad, 502u);
  EXPECT_GE(core.counters().bad_by_reason.at("bad CRC"), 1u);
  EXPECT_EQ(core.counters().bad_by_reason.at("ack on uplink"), 1u);
  EXPECT_TRUE(out.data_events.empty());
  EXPECT_EQ(store.total_count(), 0u);
}

TEST(BridgeCoreTest, DuplicatesAddNothingAndAckReachesNodeAsContiguousRuns) {
  TempDir dir;
  BridgeStore store(dir.path + "/b.sqlite");
  Recorder out;
  BridgeCore core(BridgeParams{}, store, out);
  const auto f = chunk_frame(10, 5, 1);
  core.on_uplink(f.data(), f.size(), RxMeta{}, kT0);
  core.on_uplink(f.data(), f.size(), RxMeta{}, kT0);            // same frame: dropped early
  const auto again = chunk_frame(10, 5, 2);                       // resent chunk, new sequence
  core.on_uplink(again.data(), again.size(), RxMeta{}, kT0);
  EXPECT_EQ(core.counters().frames_duplicate, 1u);
  EXPECT_EQ(core.counters().records_new, 5u);
  EXPECT_EQ(core.counters().records_duplicate, 5u);
  ASSERT_EQ(out.data_events.size(), 1u);
  EXPECT_EQ(out.data_events[0].chunk_id, 10u);
  // Partial ack (fleet holds 10..12): only that run goes down.
  core.on_ack("node-1", 10, 12, "fleet", kT0);
  ASSERT_EQ(out.acks.size(), 1u);
  EXPECT_EQ(out.acks[0], (Ack{10, 12}));
  EXPECT_EQ(store.unacked_count(), 2u);
  // The node resends 10..14 (lost our ack): 10..12 re-acked at once, 13..14 still pending.
  const auto third = chunk_frame(10, 5, 3);
  core.on_uplink(third.data(), third.size(), RxMeta{}, kT0);
  EXPECT_EQ(out.acks.back(), (Ack{10, 12}));
  // Unknown nodes and other bridges' nodes are ignored.
  core.on_ack("node-x", 10, 12, "fleet", kT0);
  core.on_ack("other-1", 10, 12, "fleet", kT0);
  EXPECT_EQ(core.counters().acks_ignored, 2u);
}

TEST(BridgeCoreTest, RequiredAckerAndRestartRepublish) {
  TempDir dir;
  const std::string path = dir.path + "/b.sqlite";
  {
    BridgeStore store(path);
    Recorder out;
    BridgeParams p;
    p.required_acker = "fleet-archive";
    BridgeCore core(p, store, out);
    const auto f = chunk_frame(1, 5, 1);
    core.on_uplink(f.data(), f.size(), RxMeta{}, kT0);
    core.on_ack("node-1", 1, 5, "mission", kT0);  // not the required acker: keeps custody
    EXPECT_TRUE(out.acks.empty());
    EXPECT_EQ(store.unacked_count(), 5u);
  }
  // A restarted bridge republishes what is still unacknowledged, at its first tick.
  BridgeStore store(path);
  Recorder out;
  BridgeCore core(BridgeParams{}, store, out);
  core.tick(kT0 + 1);
  ASSERT_EQ(out.data_events.size(), 1u);
  EXPECT_EQ(out.data_events[0].records.size(), 5u);
  core.tick(kT0 + 2);  // not again before republish_s
  EXPECT_EQ(out.data_events.size(), 1u);
  core.on_ack("node-1", 1, 5, "fleet-archive", kT0 + 3);
  EXPECT_EQ(out.acks.back(), (Ack{1, 5}));
  core.tick(kT0 + 60LL * 1000000000LL);
  EXPECT_EQ(out.data_events.size(), 1u) << "acknowledged data is not republished";
}

TEST(BridgeCoreTest, PruneBoundsTheStore) {
  TempDir dir;
  BridgeStore store(dir.path + "/b.sqlite");
  Recorder out;
  BridgeCore core(BridgeParams{}, store, out);
  const auto f = chunk_frame(1, 5, 1);
  core.on_uplink(f.data(), f.size(), RxMeta{}, kT0);
  core.on_ack("node-1", 1, 5, "a", kT0);
  EXPECT_EQ(store.prune(kT0 + 1), 5u);
  EXPECT_EQ(store.total_count(), 0u);
}

#include "ipt/bridge/voltage_desk.hpp"

TEST(VoltageDeskTest, AveragesReportsAfterTheRequestAndCachesRetries) {
  VoltageDesk desk(5.0, 2);
  desk.on_report("node-1", 99.0, 0.0);  // before the request: never used
  VoltageAnswer a;
  EXPECT_FALSE(desk.on_request({"vehicle-1", 7, "node-1", 0.1, 0.2, 0.5}, 1.0, a));
  desk.on_report("node-1", 10.0, 1.2);
  desk.on_report("node-2", 50.0, 1.3);  // another node
  EXPECT_TRUE(desk.poll(1.6).empty()) << "one report is not enough (min_samples 2)";
  desk.on_report("node-1", 12.0, 2.0);
  const auto out = desk.poll(2.1);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].ok);
  EXPECT_NEAR(out[0].mean_v, 11.0, 1e-12);
  EXPECT_NEAR(out[0].stddev_v, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(out[0].count, 2u);
  EXPECT_TRUE(desk.on_request({"vehicle-1", 7, "node-1", 0.1, 0.2, 0.5}, 3.0, a)) << "retry answered from cache";
  EXPECT_NEAR(a.mean_v, 11.0, 1e-12);
}

TEST(VoltageDeskTest, SilentNodeIsUnavailableWithAReason) {
  VoltageDesk desk(2.0, 1);
  VoltageAnswer a;
  desk.on_request({"vehicle-1", 1, "node-9", 0, 0, 0.3}, 0.0, a);
  EXPECT_TRUE(desk.poll(1.0).empty());
  const auto out = desk.poll(2.5);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FALSE(out[0].ok);
  EXPECT_NE(out[0].error_text.find("node-9"), std::string::npos) << out[0].error_text;
}

// Issue 12: an ack (archive -> bridge, bridge -> node) follows a COMMIT, so the commit must survive
// a power cut: synchronous=FULL (2) on WAL, not NORMAL (1), whose last commits may roll back.
TEST(StoreDurabilityTest, BridgeAndArchiveCommitsAreSyncedFull) {
  TempDir dir;
  BridgeStore store(dir.path + "/bridge.sqlite");
  EXPECT_EQ(store.pragma("synchronous"), 2) << "bridge custody store";
  Database archive(dir.path + "/archive.sqlite");  // run_archive opens its archive.path exactly so
  EXPECT_EQ(archive.pragma("synchronous"), 2) << "node archive";
  Statement mode(archive, "PRAGMA journal_mode");
  ASSERT_TRUE(mode.step());
  EXPECT_EQ(mode.col_text(0), "wal");
  mode.reset();
}
