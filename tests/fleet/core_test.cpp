// In-memory view: bounded (LRU of mission details, capped paths and clouds), acks for every
// NodeData chunk, and a restart rebuilds the view from the history.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "ipt/fleet/monitor_core.hpp"

namespace ipt::fleet {
namespace {

std::string temp_db(const char* name) {
  const auto p = std::filesystem::temp_directory_path() /
                 (std::string("ipt-fleet-core-") + name + "-" + std::to_string(getpid()) + ".sqlite");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + suffix);
  return p.string();
}

MissionUpdate running(const std::string& v, std::uint64_t id, std::int64_t t) {
  MissionUpdate m;
  m.vehicle_id = v;
  m.mission_id = id;
  m.node_id = "node-1";
  m.phase = Phase::kAligning;
  m.started_ns = static_cast<std::int64_t>(id);
  m.source_time_ns = t;
  return m;
}

void apply(MonitorCore& core, Store& store, const Event& e, std::vector<NodeDataAckOut>* acks = nullptr) {
  std::vector<NodeDataAckOut> a;
  store.begin();
  core.apply(e, a);
  store.commit();
  if (acks) acks->insert(acks->end(), a.begin(), a.end());
}

TEST(FleetCore, MissionDetailsAreAnLruWithCappedPaths) {
  Store store(temp_db("lru"), StoreLimits{});
  Metrics metrics;
  FleetLimits lim;
  lim.mission_details_cached = 3;
  lim.path_points_per_mission = 10;
  lim.path_min_interval_s = 0.0;
  MonitorCore core(store, metrics, lim);
  for (int k = 0; k < 8; ++k) {
    const std::string v = "v" + std::to_string(k);
    apply(core, store, running(v, 100 + k, 1000));
    for (int i = 0; i < 50; ++i) {
      GantryUpdate g;
      g.vehicle_id = v;
      g.phase = 2;  // moving
      g.x_m = 0.001 * i;
      g.source_time_ns = 2000 + i;
      apply(core, store, g);
    }
  }
  EXPECT_EQ(core.details_cached(), 3u);
  auto d = core.mission_detail({"v7", 107});
  ASSERT_TRUE(d);
  EXPECT_EQ(d->path.size(), 10u);
  // Evicted from memory, still in the history.
  auto old = core.mission_detail({"v0", 100});
  ASSERT_TRUE(old);
  EXPECT_EQ(old->path.size(), 10u);
  EXPECT_FALSE(core.mission_detail({"v0", 999}));
}

TEST(FleetCore, CloudsKeepFirstIterationsAndTheLatestThinned) {
  Store store(temp_db("clouds"), StoreLimits{});
  Metrics metrics;
  FleetLimits lim;
  lim.clouds_first_kept = 2;
  lim.cloud_particles_kept = 50;
  MonitorCore core(store, metrics, lim);
  apply(core, store, running("v", 1, 10));
  for (std::uint32_t it = 0; it < 6; ++it) {
    CloudUpdate c;
    c.vehicle_id = "v";
    c.mission_id = 1;
    c.iteration = it;
    c.particles.assign(400, ParticleF{0.1f, 0.1f, 0.2f, 1.0f / 400});
    c.source_time_ns = 100 + it;
    apply(core, store, c);
  }
  auto d = core.mission_detail({"v", 1});
  ASSERT_TRUE(d);
  ASSERT_EQ(d->clouds.size(), 3u);
  EXPECT_EQ(d->clouds.at(0).iteration, 0u);
  EXPECT_EQ(d->clouds.at(1).iteration, 1u);
  EXPECT_EQ(d->clouds.at(2).iteration, 5u);  // the latest slot
  EXPECT_EQ(d->clouds.at(2).particles.size(), 50u);
  double sum = 0;
  for (const ParticleF& p : d->clouds.at(2).particles) sum += p.weight;
  EXPECT_NEAR(sum, 1.0, 1e-5);
}

TEST(FleetCore, NodeDataIsAckedEvenWhenDuplicate) {
  Store store(temp_db("acks"), StoreLimits{});
  Metrics metrics;
  MonitorCore core(store, metrics, FleetLimits{});
  NodeDataUpdate d;
  d.node_id = "n1";
  d.chunk_id = 4;
  d.records = {SoilRecord{7, 1, 0.2, 290, 0.1}, SoilRecord{8, 2, 0.2, 290, 0.1}};
  std::vector<NodeDataAckOut> acks;
  apply(core, store, d, &acks);
  apply(core, store, d, &acks);
  ASSERT_EQ(acks.size(), 2u);
  EXPECT_EQ(acks[1].chunk_id, 4u);
  EXPECT_EQ(acks[1].last_record_id, 8u);
  EXPECT_EQ(core.node("n1", 0)->records_stored, 2);
}

TEST(FleetCore, RestartRebuildsTheViewFromHistory) {
  const std::string path = temp_db("restart");
  {
    Store store(path, StoreLimits{});
    Metrics metrics;
    MonitorCore core(store, metrics, FleetLimits{});
    MissionUpdate m = running("v1", 5, 10);
    m.phase = Phase::kDone;
    m.energy_delivered_j = 3.0;
    m.ended_ns = 20;
    apply(core, store, m);
    NodeStatusUpdate n;
    n.node_id = "node-1";
    n.state_of_charge = 0.1;
    n.source_time_ns = 30;
    apply(core, store, n);
  }
  Store store(path, StoreLimits{});
  Metrics metrics;
  MonitorCore core(store, metrics, FleetLimits{});
  core.load_history();
  auto v = core.vehicle("v1");
  ASSERT_TRUE(v && v->mission);
  EXPECT_EQ(v->mission->phase, Phase::kDone);
  auto n = core.node("node-1", 40);
  ASSERT_TRUE(n);
  EXPECT_TRUE(n->charge_due);
  EXPECT_EQ(n->charge_due_reason, "low charge");
  EXPECT_EQ(n->last_charge_ns, 20);
}

TEST(FleetCore, OutOfOrderOlderMissionDoesNotReplaceTheCurrent) {
  Store store(temp_db("order"), StoreLimits{});
  Metrics metrics;
  MonitorCore core(store, metrics, FleetLimits{});
  apply(core, store, running("v1", 200, 50));
  apply(core, store, running("v1", 100, 60));  // an older mission's late status
  EXPECT_EQ(core.vehicle("v1")->mission->mission_id, 200u);
  EXPECT_EQ(store.count("missions"), 2);
}

// ipt-mission's IDLE status at start (mission_id 0) keeps the vehicle online but is no mission:
// not the vehicle's mission, not in the history, and it does not hide a real one after it.
TEST(FleetCore, IdleStatusWithoutMissionIsLivenessOnly) {
  Store store(temp_db("idle"), StoreLimits{});
  Metrics metrics;
  MonitorCore core(store, metrics, FleetLimits{});
  MissionUpdate idle = running("v1", 0, 40);
  idle.phase = Phase::kIdle;
  idle.node_id.clear();
  idle.started_ns = 0;
  idle.received_ns = 41;
  apply(core, store, idle);
  auto v = core.vehicle("v1");
  ASSERT_TRUE(v);
  EXPECT_EQ(v->last_heard_ns, 41);
  EXPECT_FALSE(v->mission);
  EXPECT_EQ(store.count("missions"), 0);
  EXPECT_FALSE(core.mission({"v1", 0}));
  apply(core, store, running("v1", 300, 50));
  idle.source_time_ns = 60;  // the mission node restarted after mission 300
  idle.received_ns = 61;
  apply(core, store, idle);
  v = core.vehicle("v1");
  ASSERT_TRUE(v && v->mission);
  EXPECT_EQ(v->mission->mission_id, 300u);
  EXPECT_EQ(v->last_heard_ns, 61);
  EXPECT_EQ(store.count("missions"), 1);
}

}  // namespace
}  // namespace ipt::fleet
