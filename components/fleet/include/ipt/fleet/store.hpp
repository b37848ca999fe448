// The monitor's history in one SQLite file.
//
// Tables (see docs/fleet.md): missions (one row per (vehicle_id, mission_id), upserted, so a
// mission seen twice, or again after a restart, is stored once), nodes (latest status and last
// successful charge), node_battery (decimated and capped per node), soil (unique on
// (node_id, record_id)), mission_path and mission_cloud (capped per mission, old clouds pruned).
//
// One connection writes (the monitor's ingest thread, batching writes in transactions); a second
// connection serves the HTTP queries. WAL journaling lets both run at once.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ipt/fleet/records.hpp"

namespace ipt::fleet {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct StoreLimits {
  double battery_interval_s{60.0};       // at most one battery point per node per interval
  int battery_points_per_node{1000};     // oldest points beyond this are deleted
  int cloud_missions_kept{500};         // particle clouds are kept for the newest N missions
};

struct NodeRow {
  NodeStatusUpdate status;
  std::int64_t last_charge_ns{0};        // max of the node's own report and successful missions
  std::int64_t records_stored{0};        // soil records in the history
  std::int64_t last_record_id{-1};
};

struct BatteryPoint {
  std::int64_t time_ns{0};
  double battery_voltage_v{0};
  double state_of_charge{0};
};

struct StoredSoil {
  SoilRecord record;
  std::uint32_t chunk_id{0};
  std::int64_t received_ns{0};
};

struct CloudRow {
  std::uint32_t iteration{0};
  std::int64_t time_ns{0};
  double gantry_x_m{0}, gantry_y_m{0};
  std::vector<ParticleF> particles;
};

struct MissionQuery {
  std::string vehicle_id;  // empty = any
  std::string node_id;     // empty = any
  std::string outcome;     // "", "running", or a terminal phase name
  int limit{100};
  int offset{0};
};

class Store {
 public:
  // Opens (creating when missing) the database at `path`; throws StoreError naming the path.
  Store(const std::string& path, StoreLimits limits);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // Writes between begin() and commit() are one transaction (the ingest thread batches).
  void begin();
  void commit();

  // Upserts the mission row unless the stored row is newer (by status source time). Returns true
  // when this write made the mission terminal for the first time.
  bool upsert_mission(const MissionUpdate& m);
  void note_charge(const std::string& node_id, std::int64_t time_ns);
  void append_path(const MissionKey& key, const PathPoint& p);
  // Replaces the stored cloud of `slot` (an iteration number, or the "latest" slot).
  void put_cloud(const MissionKey& key, std::uint32_t slot, const CloudRow& cloud);
  void upsert_node(const NodeStatusUpdate& s);
  // Returns the number of records that were new (not stored before).
  int insert_soil(const NodeDataUpdate& d);
  // Deletes what exceeds the retention limits.
  void prune();

  // Queries (any thread).
  std::vector<MissionUpdate> missions(const MissionQuery& q) const;
  std::optional<MissionUpdate> mission(const MissionKey& key) const;
  std::vector<MissionUpdate> latest_mission_per_vehicle() const;
  std::vector<PathPoint> path(const MissionKey& key) const;
  std::vector<CloudRow> clouds(const MissionKey& key) const;
  std::vector<NodeRow> nodes() const;
  std::optional<NodeRow> node(const std::string& node_id) const;
  std::vector<BatteryPoint> battery(const std::string& node_id, int limit) const;
  std::vector<StoredSoil> soil(const std::string& node_id, int limit) const;
  std::int64_t count(const std::string& table) const;

  const std::string& path_name() const { return path_; }

 private:
  void exec(sqlite3* db, const char* sql) const;
  std::string path_;
  StoreLimits limits_;
  sqlite3* wdb_{nullptr};
  sqlite3* rdb_{nullptr};
  mutable std::mutex read_mutex_;
  bool in_tx_{false};
};

}  // namespace ipt::fleet
