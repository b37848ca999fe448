#include "ipt/fleet/monitor_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace ipt::fleet {

namespace {
constexpr int kGantrySettled = 1;  // ipt::msg::GANTRY_SETTLED
constexpr int kGantryMoving = 2;   // ipt::msg::GANTRY_MOVING

bool mission_active(const VehicleView& v) {
  return v.mission && !phase_terminal(v.mission->phase) && v.mission->phase != Phase::kIdle;
}
}  // namespace

std::vector<ParticleF> thin_cloud(const std::vector<ParticleF>& in, int n) {
  if (n <= 0 || static_cast<int>(in.size()) <= n) return in;
  std::vector<ParticleF> out;
  out.reserve(static_cast<std::size_t>(n));
  const double stride = static_cast<double>(in.size()) / n;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    out.push_back(in[static_cast<std::size_t>(i * stride)]);
    sum += out.back().weight;
  }
  if (sum > 0) {
    for (ParticleF& p : out) p.weight = static_cast<float>(p.weight / sum);
  }
  return out;
}

MonitorCore::MonitorCore(Store& store, Metrics& metrics, FleetLimits limits)
    : store_(store), metrics_(metrics), limits_(limits) {}

void MonitorCore::load_history() {
  std::vector<MissionUpdate> latest = store_.latest_mission_per_vehicle();
  std::vector<NodeRow> nodes = store_.nodes();
  std::lock_guard<std::mutex> lock(mutex_);
  for (MissionUpdate& m : latest) {
    VehicleView& v = vehicles_[m.vehicle_id];
    v.vehicle_id = m.vehicle_id;
    v.last_source_ns = m.source_time_ns;
    v.mission = std::move(m);
  }
  for (NodeRow& r : nodes) {
    NodeView& n = nodes_[r.status.node_id];
    n.status = r.status;
    n.has_status = r.status.source_time_ns != 0;
    n.last_charge_ns = r.last_charge_ns;
    n.records_stored = r.records_stored;
    n.last_record_id = r.last_record_id;
  }
  ++version_;
  spdlog::info("history: {} vehicles, {} nodes, {} missions, {} soil records", vehicles_.size(),
               nodes_.size(), store_.count("missions"), store_.count("soil"));
}

void MonitorCore::apply(const Event& e, std::vector<NodeDataAckOut>& acks) {
  std::visit(
      [&](const auto& r) {
        using T = std::decay_t<decltype(r)>;
        if constexpr (std::is_same_v<T, MissionUpdate>) on_mission(r);
        if constexpr (std::is_same_v<T, EstimateUpdate>) on_estimate(r);
        if constexpr (std::is_same_v<T, CloudUpdate>) on_cloud(r);
        if constexpr (std::is_same_v<T, GantryUpdate>) on_gantry(r);
        if constexpr (std::is_same_v<T, NodeStatusUpdate>) on_node_status(r);
        if constexpr (std::is_same_v<T, NodeDataUpdate>) on_node_data(r, acks);
      },
      e);
}

VehicleView* MonitorCore::vehicle_slot(const std::string& id) {
  auto it = vehicles_.find(id);
  if (it != vehicles_.end()) return &it->second;
  if (static_cast<int>(vehicles_.size()) >= limits_.max_vehicles) return nullptr;
  VehicleView& v = vehicles_[id];
  v.vehicle_id = id;
  return &v;
}

NodeView* MonitorCore::node_slot(const std::string& id) {
  auto it = nodes_.find(id);
  if (it != nodes_.end()) return &it->second;
  if (static_cast<int>(nodes_.size()) >= limits_.max_nodes) return nullptr;
  NodeView& n = nodes_[id];
  n.status.node_id = id;
  return &n;
}

MissionDetail& MonitorCore::detail(const MissionKey& key) {
  auto it = details_.find(key);
  if (it != details_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.second);
    return it->second.first;
  }
  MissionDetail d;
  d.key = key;
  // A mission resumed after a restart continues its stored path and clouds.
  d.path = store_.path(key);
  if (!d.path.empty()) d.last_path_ns = d.path.back().time_ns;
  std::vector<CloudRow> clouds = store_.clouds(key);
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    const std::uint32_t slot = std::min<std::uint32_t>(clouds[i].iteration,
                                                       static_cast<std::uint32_t>(limits_.clouds_first_kept));
    d.clouds[slot] = std::move(clouds[i]);
  }
  lru_.push_front(key);
  auto& entry = details_[key];
  entry.first = std::move(d);
  entry.second = lru_.begin();
  while (static_cast<int>(lru_.size()) > std::max(1, limits_.mission_details_cached)) {
    details_.erase(lru_.back());
    lru_.pop_back();
  }
  return entry.first;
}

void MonitorCore::on_mission(const MissionUpdate& m) {
  const bool became_terminal = store_.upsert_mission(m);
  if (became_terminal) metrics_.mission_finished(phase_name(m.phase));
  std::lock_guard<std::mutex> lock(mutex_);
  ++version_;
  VehicleView* v = vehicle_slot(m.vehicle_id);
  if (v == nullptr) return;
  v->last_heard_ns = std::max(v->last_heard_ns, m.received_ns);
  v->last_source_ns = std::max(v->last_source_ns, m.source_time_ns);
  // Mission id 0 = no mission yet (ipt-mission's IDLE status at start): liveness only.
  if (m.mission_id == 0) return;
  // Out-of-order redelivery of an older mission must not replace the current one.
  if (v->mission && (v->mission->mission_id > m.mission_id ||
                     (v->mission->mission_id == m.mission_id &&
                      v->mission->source_time_ns > m.source_time_ns))) {
    return;
  }
  v->mission = m;
  if (m.phase == Phase::kDone && m.energy_delivered_j > 0) {
    if (NodeView* n = node_slot(m.node_id)) {
      n->last_charge_ns = std::max(n->last_charge_ns, m.ended_ns != 0 ? m.ended_ns : m.source_time_ns);
    }
  }
}

void MonitorCore::on_estimate(const EstimateUpdate& e) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++version_;
  VehicleView* v = vehicle_slot(e.vehicle_id);
  if (v == nullptr) return;
  v->last_heard_ns = std::max(v->last_heard_ns, e.received_ns);
  v->last_source_ns = std::max(v->last_source_ns, e.source_time_ns);
  v->estimate = e;
  if (e.mission_id != 0) detail(MissionKey{e.vehicle_id, e.mission_id}).estimate = e;
}

void MonitorCore::on_cloud(const CloudUpdate& c) {
  CloudRow row;
  row.iteration = c.iteration;
  row.time_ns = c.source_time_ns;
  row.gantry_x_m = c.gantry_x_m;
  row.gantry_y_m = c.gantry_y_m;
  row.particles = thin_cloud(c.particles, limits_.cloud_particles_kept);
  const std::uint32_t slot =
      std::min<std::uint32_t>(c.iteration, static_cast<std::uint32_t>(limits_.clouds_first_kept));
  const MissionKey key{c.vehicle_id, c.mission_id};
  store_.put_cloud(key, slot, row);
  std::lock_guard<std::mutex> lock(mutex_);
  ++version_;
  VehicleView* v = vehicle_slot(c.vehicle_id);
  if (v == nullptr) return;
  v->last_heard_ns = std::max(v->last_heard_ns, c.received_ns);
  detail(key).clouds[slot] = std::move(row);
}

void MonitorCore::on_gantry(const GantryUpdate& g) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++version_;
  VehicleView* v = vehicle_slot(g.vehicle_id);
  if (v == nullptr) return;
  const std::optional<GantryUpdate> previous = v->gantry;
  v->gantry = g;
  v->last_heard_ns = std::max(v->last_heard_ns, g.received_ns);
  v->last_source_ns = std::max(v->last_source_ns, g.source_time_ns);
  if (!mission_active(*v)) return;
  // The gantry path of the vehicle's running mission: every settled pose (a reading was taken
  // there) and moving poses thinned in time.
  const bool settled = g.phase == kGantrySettled;
  if (!settled && g.phase != kGantryMoving) return;
  MissionDetail& d = detail(MissionKey{g.vehicle_id, v->mission->mission_id});
  if (static_cast<int>(d.path.size()) >= limits_.path_points_per_mission) return;
  if (!d.path.empty()) {
    const PathPoint& last = d.path.back();
    if (g.source_time_ns <= last.time_ns) return;
    const bool same_pose = std::hypot(g.x_m - last.x_m, g.y_m - last.y_m) < 1e-4;
    if (settled && same_pose && last.settled) return;  // settled heartbeat
    if (!settled && (g.source_time_ns - d.last_path_ns) <
                        static_cast<std::int64_t>(limits_.path_min_interval_s * 1e9)) {
      return;
    }
  }
  (void)previous;
  PathPoint p{g.source_time_ns, g.x_m, g.y_m, settled};
  d.path.push_back(p);
  d.last_path_ns = p.time_ns;
  store_.append_path(d.key, p);
}

void MonitorCore::on_node_status(const NodeStatusUpdate& s) {
  store_.upsert_node(s);
  std::lock_guard<std::mutex> lock(mutex_);
  ++version_;
  NodeView* n = node_slot(s.node_id);
  if (n == nullptr) return;
  if (n->has_status && n->status.source_time_ns > s.source_time_ns) return;
  n->status = s;
  n->has_status = true;
  n->last_charge_ns = std::max(n->last_charge_ns, s.last_charge_time_ns);
}

void MonitorCore::on_node_data(const NodeDataUpdate& d, std::vector<NodeDataAckOut>& acks) {
  const int added = store_.insert_soil(d);
  metrics_.soil_records_stored(added);
  std::uint32_t last = 0;
  for (const SoilRecord& r : d.records) last = std::max(last, r.record_id);
  // Acknowledge duplicates too: the bridge re-sends until it hears an ack.
  acks.push_back(NodeDataAckOut{d.node_id, d.chunk_id, last});
  std::lock_guard<std::mutex> lock(mutex_);
  ++version_;
  NodeView* n = node_slot(d.node_id);
  if (n == nullptr) return;
  n->records_stored += added;
  if (!d.records.empty()) n->last_record_id = std::max<std::int64_t>(n->last_record_id, last);
  n->last_data_ns = std::max(n->last_data_ns, d.received_ns);
}

void MonitorCore::evaluate_due(NodeView& n, std::int64_t now_ns) const {
  n.charge_due = false;
  n.charge_due_reason.clear();
  if (n.has_status && n.status.state_of_charge < limits_.charge_due_soc) {
    n.charge_due = true;
    n.charge_due_reason = "low charge";
  } else if (n.last_charge_ns == 0) {
    n.charge_due = true;
    n.charge_due_reason = "never charged";
  } else if (static_cast<double>(now_ns - n.last_charge_ns) * 1e-9 > limits_.charge_due_age_s) {
    n.charge_due = true;
    n.charge_due_reason = "charge overdue";
  }
}

std::vector<VehicleView> MonitorCore::vehicles() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<VehicleView> out;
  out.reserve(vehicles_.size());
  for (const auto& [id, v] : vehicles_) out.push_back(v);
  return out;
}

std::optional<VehicleView> MonitorCore::vehicle(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = vehicles_.find(id);
  if (it == vehicles_.end()) return std::nullopt;
  return it->second;
}

std::vector<NodeView> MonitorCore::nodes(std::int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<NodeView> out;
  out.reserve(nodes_.size());
  for (const auto& [id, n] : nodes_) {
    out.push_back(n);
    evaluate_due(out.back(), now_ns);
  }
  return out;
}

std::optional<NodeView> MonitorCore::node(const std::string& id, std::int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = nodes_.find(id);
  if (it == nodes_.end()) return std::nullopt;
  NodeView n = it->second;
  evaluate_due(n, now_ns);
  return n;
}

std::optional<MissionDetail> MonitorCore::mission_detail(const MissionKey& key) const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = details_.find(key);
    if (it != details_.end()) return it->second.first;
  }
  // Not cached: read the history without caching it (browsing old missions must not evict the
  // running ones).
  MissionDetail d;
  d.key = key;
  d.path = store_.path(key);
  for (CloudRow& c : store_.clouds(key)) {
    const std::uint32_t slot = std::min<std::uint32_t>(c.iteration,
                                                       static_cast<std::uint32_t>(limits_.clouds_first_kept));
    d.clouds[slot] = std::move(c);
  }
  if (d.path.empty() && d.clouds.empty() && !store_.mission(key)) return std::nullopt;
  return d;
}

std::optional<MissionUpdate> MonitorCore::mission(const MissionKey& key) const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = vehicles_.find(key.vehicle_id);
    if (it != vehicles_.end() && it->second.mission && it->second.mission->mission_id == key.mission_id) {
      return it->second.mission;
    }
  }
  return store_.mission(key);
}

std::uint64_t MonitorCore::version() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return version_;
}

std::size_t MonitorCore::details_cached() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return details_.size();
}

std::size_t MonitorCore::vehicle_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return vehicles_.size();
}

std::size_t MonitorCore::node_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return nodes_.size();
}

std::size_t MonitorCore::charge_due_count(std::int64_t now_ns) const {
  std::size_t n = 0;
  for (const NodeView& v : nodes(now_ns)) n += v.charge_due ? 1 : 0;
  return n;
}

}  // namespace ipt::fleet
