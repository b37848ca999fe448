// History file: a mission seen twice is one row, older statuses never overwrite newer ones, a
// terminal record is final, soil records are unique per (node, record), battery history is
// decimated and capped, and everything survives closing and reopening the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <sqlite3.h>

#include <filesystem>

#include "ipt/fleet/store.hpp"

namespace ipt::fleet {
namespace {

std::string temp_db(const char* name) {
  const auto p = std::filesystem::temp_directory_path() /
                 (std::string("ipt-fleet-") + name + "-" + std::to_string(getpid()) + ".sqlite");
  std::filesystem::remove(p);
  std::filesystem::remove(p.string() + "-wal");
  std::filesystem::remove(p.string() + "-shm");
  return p.string();
}

MissionUpdate mission(const std::string& v, std::uint64_t id, Phase ph, std::int64_t t) {
  MissionUpdate m;
  m.vehicle_id = v;
  m.mission_id = id;
  m.node_id = "node-1";
  m.phase = ph;
  m.started_ns = static_cast<std::int64_t>(id);
  m.source_time_ns = t;
  m.received_ns = t;
  m.energy_delivered_j = ph == Phase::kDone ? 10.0 : 0.0;
  m.ended_ns = phase_terminal(ph) ? t : 0;
  return m;
}

TEST(FleetStore, MissionSeenTwiceIsStoredOnceAndTerminalIsFinal) {
  const std::string path = temp_db("missions");
  Store s(path, StoreLimits{});
  s.begin();
  EXPECT_FALSE(s.upsert_mission(mission("v1", 100, Phase::kAligning, 1000)));
  EXPECT_FALSE(s.upsert_mission(mission("v1", 100, Phase::kCharging, 2000)));
  EXPECT_TRUE(s.upsert_mission(mission("v1", 100, Phase::kDone, 3000)));
  // Re-delivered after a restart: same terminal status again, and an older one.
  EXPECT_FALSE(s.upsert_mission(mission("v1", 100, Phase::kDone, 3000)));
  EXPECT_FALSE(s.upsert_mission(mission("v1", 100, Phase::kCharging, 2000)));
  EXPECT_FALSE(s.upsert_mission(mission("v2", 100, Phase::kAligning, 1500)));
  s.commit();
  EXPECT_EQ(s.count("missions"), 2);
  auto m = s.mission({"v1", 100});
  ASSERT_TRUE(m);
  EXPECT_EQ(m->phase, Phase::kDone);
  EXPECT_EQ(m->source_time_ns, 3000);
  MissionQuery q;
  q.outcome = "DONE";
  EXPECT_EQ(s.missions(q).size(), 1u);
  q.outcome = "running";
  EXPECT_EQ(s.missions(q).size(), 1u);
  // A DONE mission with energy counts as the node's last successful charge.
  auto n = s.node("node-1");
  ASSERT_TRUE(n);
  EXPECT_EQ(n->last_charge_ns, 3000);
}

// Every ipt-mission publishes an IDLE MissionStatus with mission_id 0 at start, before any
// command: that is the vehicle saying it is alive, not a mission (issue 16 item 8: the fleet
// stored a phantom mission 0 beside the real one).
TEST(FleetStore, StatusWithoutAMissionIsNeverAMissionRow) {
  const std::string path = temp_db("idle");
  {
    Store s(path, StoreLimits{});
    s.begin();
    EXPECT_FALSE(s.upsert_mission(mission("v1", 0, Phase::kIdle, 500)));
    EXPECT_FALSE(s.upsert_mission(mission("v1", 100, Phase::kAligning, 1000)));
    EXPECT_FALSE(s.upsert_mission(mission("v1", 0, Phase::kIdle, 2000)));  // the node restarted
    s.commit();
    EXPECT_EQ(s.count("missions"), 1);
    EXPECT_FALSE(s.mission({"v1", 0}));
    const auto all = s.missions(MissionQuery{});
    ASSERT_EQ(all.size(), 1u);
    EXPECT_EQ(all[0].mission_id, 100u);
    ASSERT_EQ(s.latest_mission_per_vehicle().size(), 1u);
    EXPECT_EQ(s.latest_mission_per_vehicle()[0].mission_id, 100u);
  }
  // A history written before this rule holds such a row: reopening drops it.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "INSERT INTO missions(vehicle_id, mission_id, phase, status_time_ns) "
                             "VALUES ('v2', 0, 'IDLE', 1)", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  Store s(path, StoreLimits{});
  EXPECT_EQ(s.count("missions"), 1);
  EXPECT_FALSE(s.mission({"v2", 0}));
}

TEST(FleetStore, SoilRecordsAreUniquePerNode) {
  Store s(temp_db("soil"), StoreLimits{});
  NodeDataUpdate d;
  d.node_id = "n1";
  d.chunk_id = 1;
  for (std::uint32_t i = 1; i <= 16; ++i) d.records.push_back(SoilRecord{i, 10, 0.2, 290, 0.05});
  s.begin();
  EXPECT_EQ(s.insert_soil(d), 16);
  EXPECT_EQ(s.insert_soil(d), 0);  // re-sent chunk
  d.node_id = "n2";
  EXPECT_EQ(s.insert_soil(d), 16);  // same record ids, another node
  s.commit();
  EXPECT_EQ(s.count("soil"), 32);
  EXPECT_EQ(s.soil("n1", 5).size(), 5u);
  EXPECT_EQ(s.soil("n1", 5).front().record.record_id, 16u);
}

TEST(FleetStore, BatteryHistoryIsDecimatedAndCapped) {
  StoreLimits lim;
  lim.battery_interval_s = 10.0;
  lim.battery_points_per_node = 5;
  Store s(temp_db("battery"), lim);
  s.begin();
  for (int i = 0; i < 100; ++i) {  // one status per second for 100 s
    NodeStatusUpdate n;
    n.node_id = "n1";
    n.state_of_charge = 0.5;
    n.source_time_ns = static_cast<std::int64_t>(i) * 1000000000LL + 1;
    s.upsert_node(n);
  }
  s.commit();
  EXPECT_EQ(s.battery("n1", 1000).size(), 10u);
  s.begin();
  s.prune();
  s.commit();
  auto b = s.battery("n1", 1000);
  ASSERT_EQ(b.size(), 5u);
  EXPECT_EQ(b.back().time_ns, 90LL * 1000000000LL + 1);  // the newest are kept
}

TEST(FleetStore, OlderNodeStatusDoesNotOverwrite) {
  Store s(temp_db("nodes"), StoreLimits{});
  NodeStatusUpdate a;
  a.node_id = "n1";
  a.state_of_charge = 0.8;
  a.source_time_ns = 2000;
  NodeStatusUpdate b = a;
  b.state_of_charge = 0.1;
  b.source_time_ns = 1000;
  s.begin();
  s.upsert_node(a);
  s.upsert_node(b);
  s.commit();
  EXPECT_NEAR(s.node("n1")->status.state_of_charge, 0.8, 1e-12);
}

TEST(FleetStore, ReopenKeepsEverything) {
  const std::string path = temp_db("reopen");
  {
    Store s(path, StoreLimits{});
    s.begin();
    s.upsert_mission(mission("v1", 7, Phase::kFailed, 50));
    s.append_path({"v1", 7}, PathPoint{10, 0.1, 0.2, true});
    CloudRow c;
    c.iteration = 2;
    c.particles = {ParticleF{0.1f, 0.2f, 0.15f, 0.5f}, ParticleF{0.3f, 0.4f, 0.2f, 0.5f}};
    s.put_cloud({"v1", 7}, 2, c);
    s.commit();
  }
  Store s(path, StoreLimits{});
  EXPECT_EQ(s.count("missions"), 1);
  EXPECT_EQ(s.path({"v1", 7}).size(), 1u);
  auto clouds = s.clouds({"v1", 7});
  ASSERT_EQ(clouds.size(), 1u);
  ASSERT_EQ(clouds[0].particles.size(), 2u);
  EXPECT_NEAR(clouds[0].particles[1].y_m, 0.4f, 1e-6);
  EXPECT_EQ(s.latest_mission_per_vehicle().size(), 1u);
}

TEST(FleetStore, UnwritablePathIsNamedInTheError) {
  try {
    Store s("/nonexistent-dir/x/history.sqlite", StoreLimits{});
    FAIL() << "opened an impossible path";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x/history.sqlite"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ipt::fleet
