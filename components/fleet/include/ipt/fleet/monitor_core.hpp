// The monitor without DDS: applies fleet records to an in-memory view (what the dashboard shows
// now) and to the SQLite history (what survives a restart).
//
// Threads: one ingest thread calls apply() (and owns the store's write connection); HTTP threads
// call the const snapshot functions. Memory is bounded: per-mission paths and clouds are capped and
// only the `mission_details_cached` most recently updated missions are kept in memory (LRU); older
// ones are read back from the history on demand.
#pragma once

#include <cstdint>
#include <list>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "ipt/fleet/metrics.hpp"
#include "ipt/fleet/records.hpp"
#include "ipt/fleet/store.hpp"

namespace ipt::fleet {

struct FleetLimits {
  int mission_details_cached{64};     // missions whose path and clouds stay in memory
  int path_points_per_mission{2000};  // path points kept (memory and history) per mission
  double path_min_interval_s{0.25};   // moving poses closer in time than this are not kept
  int clouds_first_kept{5};           // iterations 0..N-1 are kept, plus the latest one
  int cloud_particles_kept{500};      // clouds are thinned to this many particles
  int max_vehicles{10000};            // ids beyond this are ignored (protects memory)
  int max_nodes{100000};
  double charge_due_soc{0.3};         // state of charge below which a node is due, 0..1
  double charge_due_age_s{7 * 86400.0};  // a node not charged for this long is due, s
  double vehicle_offline_s{10.0};     // no sample for this long: vehicle shown offline, s
  double node_offline_s{3600.0};      // no status for this long: node shown silent, s
};

struct VehicleView {
  std::string vehicle_id;
  std::optional<MissionUpdate> mission;
  std::optional<EstimateUpdate> estimate;
  std::optional<GantryUpdate> gantry;
  std::int64_t last_heard_ns{0};   // reception time of the latest sample; 0 = only from history
  std::int64_t last_source_ns{0};  // source time of the latest sample
};

struct NodeView {
  NodeStatusUpdate status;
  bool has_status{false};
  std::int64_t last_charge_ns{0};  // last successful charge (node report or a DONE mission)
  std::int64_t records_stored{0};
  std::int64_t last_record_id{-1};
  std::int64_t last_data_ns{0};
  bool charge_due{false};
  std::string charge_due_reason;
};

struct MissionDetail {
  MissionKey key;
  std::vector<PathPoint> path;
  std::map<std::uint32_t, CloudRow> clouds;  // by slot
  std::optional<EstimateUpdate> estimate;
  std::int64_t last_path_ns{0};
};

class MonitorCore {
 public:
  MonitorCore(Store& store, Metrics& metrics, FleetLimits limits);

  // Rebuilds the in-memory view from the history (vehicles' latest missions, nodes).
  void load_history();

  // Applies one record; returns the acks to publish once the current transaction commits.
  void apply(const Event& e, std::vector<NodeDataAckOut>& acks);

  // Snapshots (copies, so the lock is short).
  std::vector<VehicleView> vehicles() const;
  std::optional<VehicleView> vehicle(const std::string& id) const;
  std::vector<NodeView> nodes(std::int64_t now_ns) const;
  std::optional<NodeView> node(const std::string& id, std::int64_t now_ns) const;
  // From memory when cached, else from the history; nullopt when the mission is unknown.
  std::optional<MissionDetail> mission_detail(const MissionKey& key) const;
  // The live mission record (memory), falling back to the history.
  std::optional<MissionUpdate> mission(const MissionKey& key) const;

  // Increments on every applied record: clients poll "has anything changed".
  std::uint64_t version() const;
  std::size_t details_cached() const;
  std::size_t vehicle_count() const;
  std::size_t node_count() const;
  std::size_t charge_due_count(std::int64_t now_ns) const;
  const FleetLimits& limits() const { return limits_; }
  Store& store() { return store_; }
  const Store& store() const { return store_; }

 private:
  void on_mission(const MissionUpdate& m);
  void on_estimate(const EstimateUpdate& e);
  void on_cloud(const CloudUpdate& c);
  void on_gantry(const GantryUpdate& g);
  void on_node_status(const NodeStatusUpdate& n);
  void on_node_data(const NodeDataUpdate& d, std::vector<NodeDataAckOut>& acks);
  VehicleView* vehicle_slot(const std::string& id);
  NodeView* node_slot(const std::string& id);
  MissionDetail& detail(const MissionKey& key);  // loads from the history when not cached
  void evaluate_due(NodeView& n, std::int64_t now_ns) const;

  Store& store_;
  Metrics& metrics_;
  FleetLimits limits_;
  mutable std::mutex mutex_;
  std::map<std::string, VehicleView> vehicles_;
  std::map<std::string, NodeView> nodes_;
  std::list<MissionKey> lru_;  // front = most recent
  std::map<MissionKey, std::pair<MissionDetail, std::list<MissionKey>::iterator>> details_;
  std::uint64_t version_{0};
};

// Thins a cloud to at most `n` particles by taking every k-th and renormalising the weights.
std::vector<ParticleF> thin_cloud(const std::vector<ParticleF>& in, int n);

}  // namespace ipt::fleet
