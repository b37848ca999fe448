// Tier 1/3: the simulated node alone (store persistence, upload protocol, duty cycle, channel).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include "ipt/node_sim/channel.hpp"
#include "ipt/node_sim/node_sim_app.hpp"
#include "ipt/node_sim/sim_node.hpp"

using namespace ipt::node_sim;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  TempDir() {
    char tmpl[] = "/tmp/ipt-field-node-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string path;
};

constexpr std::uint32_t kNow = 1700000000;

RadioParams lossless_radio() {
  RadioParams r;
  r.duty_cycle = 0.5;
  r.uplink = {0.0, 1.0, 0.0, 0.0};
  r.downlink = {0.0, 1.0, 0.0, 0.0};
  return r;
}

SeedParams seed_params_days(double days) { return {days, 21600.0, 0.5}; }

}  // namespace

TEST(NodeChannel, GilbertElliottMatchesItsStationaryLoss) {
  GilbertElliottParams p{0.05, 0.3, 0.02, 0.6};
  GilbertElliott ch(p);
  std::mt19937_64 rng(42);
  int lost = 0, bursts = 0;
  bool prev = false;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const bool l = ch.lose(rng);
    lost += l;
    bursts += l && !prev;
    prev = l;
  }
  const double ratio = static_cast<double>(lost) / n;
  EXPECT_NEAR(ratio, p.stationary_loss(), 0.01) << "stationary " << p.stationary_loss();
  // Bursty: losses cluster, so there are fewer loss runs than losses.
  EXPECT_LT(bursts, lost * 0.85);
}

TEST(NodeStoreTest, SeedsThenReloadsExactly) {
  TempDir dir;
  const std::string path = dir.path + "/n.store";
  std::mt19937_64 rng(1);
  auto s = NodeStore::open(path, 7, seed_params_days(30), kNow, rng);
  EXPECT_EQ(s.records().size(), 120u);
  EXPECT_EQ(s.remove_range(1, 10), 10u);
  s.take_sequence();
  s.save();
  std::mt19937_64 other(99);
  auto t = NodeStore::open(path, 7, seed_params_days(30), kNow, other);
  EXPECT_EQ(t.records(), s.records());
  EXPECT_EQ(t.next_record_id(), 121u);
  EXPECT_EQ(t.next_sequence(), 1u);
  EXPECT_THROW(NodeStore::open(path, 8, seed_params_days(30), kNow, other), std::runtime_error);
}

// The twin's ledger lists every reading the node ever created, once, as the store had it, even
// when the process dies between a store save and its ledger append (the restart catches up).
TEST(NodeStoreTest, LedgerListsEveryCreatedReadingOnceAcrossDeletionsAndRestarts) {
  TempDir dir;
  const std::string path = dir.path + "/n.store", ledger = dir.path + "/n.ledger";
  std::mt19937_64 rng(1);
  auto s = NodeStore::open(path, 7, seed_params_days(2), kNow, rng);
  s.set_ledger(ledger);
  const auto seeded = s.records();
  s.remove_range(1, 4);  // acknowledged and deleted: stays in the ledger
  s.save();
  s.take_reading(kNow + 3600, rng);
  const auto made = s.records().rbegin()->second;
  s.save();  // the ledger gets the new reading after the store holding it is on disk
  // A crash after the store save but before the ledger append: the ledger lacks the next one.
  s.take_reading(kNow + 7200, rng);
  const auto unlogged = s.records().rbegin()->second;
  s.set_ledger("");
  s.save();
  std::mt19937_64 other(2);
  auto t = NodeStore::open(path, 7, seed_params_days(2), kNow, other);
  t.set_ledger(ledger);  // the restart appends what the store has beyond the ledger
  std::ifstream in(ledger);
  std::map<std::uint32_t, std::string> lines;
  std::string line;
  int count = 0;
  while (std::getline(in, line)) {
    ++count;
    std::istringstream ls(line);
    std::string r;
    std::uint32_t id = 0;
    ls >> r >> id;
    lines[id] = line;
  }
  auto text = [](const ipt::radio::StoredReading& x) {
    return "R " + std::to_string(x.record_id) + " " + std::to_string(x.taken_time_s) + " " +
           std::to_string(x.codes.vwc) + " " + std::to_string(x.codes.temperature) + " " +
           std::to_string(x.codes.conductivity);
  };
  EXPECT_EQ(count, static_cast<int>(seeded.size()) + 2) << "a reading is listed twice or missing";
  for (const auto& [id, r] : seeded) EXPECT_EQ(lines[id], text(r));
  EXPECT_EQ(lines[made.record_id], text(made));
  EXPECT_EQ(lines[unlogged.record_id], text(unlogged));
}

TEST(NodeStoreTest, SameSeedSameReadings) {
  TempDir dir;
  std::mt19937_64 a(5), b(5);
  auto s = NodeStore::open(dir.path + "/a", 1, seed_params_days(10), kNow, a);
  auto t = NodeStore::open(dir.path + "/b", 1, seed_params_days(10), kNow, b);
  EXPECT_EQ(s.records(), t.records());
}

TEST(SimNodeTest, UploadsEverythingOnceAndDeletesOnlyOnAck) {
  TempDir dir;
  std::mt19937_64 rng(3);
  auto store = NodeStore::open(dir.path + "/n", 1, seed_params_days(5), kNow, rng);
  const auto initial = store.records();
  UploadParams up;
  up.report_period_s = 1000.0;
  up.ack_timeout_s = 2.0;
  SimNode node(lossless_radio(), up, BatteryParams{}, 21600.0, store);
  std::map<std::uint32_t, ipt::radio::StoredReading> received;
  double t = 0.0;
  int chunks = 0;
  for (int i = 0; i < 4000 && !store.records().empty(); ++i, t += 0.01) {
    // kNow - 60: the next live reading is not due yet, so the store holds just the seeded ones.
    for (const auto& u : node.step(t, kNow - 60, 0.0, rng)) {
      ipt::radio::Frame f;
      ASSERT_TRUE(ipt::radio::decode(u.bytes, f).ok());
      if (f.kind() != ipt::radio::PayloadKind::kChunk) continue;
      ++chunks;
      const auto& c = std::get<ipt::radio::DataChunk>(f.payload);
      for (const auto& r : c.records) received[r.record_id] = r;
      // Nothing is deleted before the ack.
      EXPECT_TRUE(store.records().count(c.first_record_id()));
      if (chunks % 3 != 0) {  // every third ack is "lost": the node must resend that chunk
        ipt::radio::Frame ack{1, 0, ipt::radio::Ack{c.first_record_id(), c.last_record_id()}};
        node.on_downlink(ipt::radio::encode(ack), rng);
      }
    }
  }
  EXPECT_TRUE(store.records().empty()) << store.records().size() << " left";
  EXPECT_EQ(received, initial);
  EXPECT_GT(node.stats().chunk_retries, 0u);
}

TEST(SimNodeTest, DutyCycleBoundsTimeOnAir) {
  TempDir dir;
  std::mt19937_64 rng(4);
  auto store = NodeStore::open(dir.path + "/n", 1, seed_params_days(60), kNow, rng);
  auto radio = lossless_radio();
  radio.duty_cycle = 0.05;
  UploadParams up;
  up.report_period_s = 0.5;
  SimNode node(radio, up, BatteryParams{}, 21600.0, store);
  const double span = 60.0;
  for (double t = 0.0; t < span; t += 0.01) node.step(t, kNow, 0.0, rng);
  const double used = node.stats().airtime_s / span;
  EXPECT_LE(used, 0.05 + 0.005) << "time on air fraction " << used;
  EXPECT_GT(used, 0.03) << "the node should use most of its allowance";
}

TEST(SimNodeTest, ChargesWhenPoweredAndBrownsOutRadio) {
  TempDir dir;
  std::mt19937_64 rng(5);
  SeedParams seed{1, 21600.0, 0.019};
  auto store = NodeStore::open(dir.path + "/n", 1, seed, kNow, rng);
  BatteryParams b;
  b.capacity_j = 10.0;
  SimNode node(lossless_radio(), UploadParams{}, b, 21600.0, store);
  EXPECT_TRUE(node.battery().brownout());
  EXPECT_TRUE(node.step(0.0, kNow, 0.0, rng).empty()) << "radio must be off in brownout";
  for (double t = 0.0; t < 2.0; t += 0.01) node.step(t, kNow, 10.0, rng);  // 10 V into 50 ohm
  EXPECT_TRUE(node.charging());
  EXPECT_FALSE(node.battery().brownout());
  EXPECT_GT(node.battery().soc(), 0.1) << "soc " << node.battery().soc();
}

TEST(NodeSimConfig, RejectsInvalidValues) {
  const auto schema = node_sim_schema();
  EXPECT_THROW(ipt::config::Config::load_string(schema, "radio: {duty_cycle: 2.0}"), ipt::config::ConfigError);
  EXPECT_THROW(ipt::config::Config::load_string(schema, "transport: {backend: wifi}"), ipt::config::ConfigError);
  const auto bad = ipt::config::Config::load_string(schema, "store: {interval_s: 90}");
  EXPECT_THROW(seed_params(bad), ipt::config::ConfigError);
  const auto ok = ipt::config::Config::defaults(schema);
  EXPECT_NO_THROW(radio_params(ok));
}
