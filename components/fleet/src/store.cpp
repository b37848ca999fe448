#include "ipt/fleet/store.hpp"

#include <cstring>
#include <set>

namespace ipt::fleet {

namespace {

// RAII prepared statement with positional binding helpers.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &st_, nullptr) != SQLITE_OK) {
      throw StoreError(std::string("sqlite prepare failed: ") + sqlite3_errmsg(db) + " in: " + sql);
    }
  }
  ~Stmt() { sqlite3_finalize(st_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, std::int64_t v) { sqlite3_bind_int64(st_, i, v); return *this; }
  Stmt& bind(int i, std::uint64_t v) { return bind(i, static_cast<std::int64_t>(v)); }
  Stmt& bind(int i, int v) { sqlite3_bind_int64(st_, i, v); return *this; }
  Stmt& bind(int i, std::uint32_t v) { sqlite3_bind_int64(st_, i, v); return *this; }
  Stmt& bind(int i, double v) { sqlite3_bind_double(st_, i, v); return *this; }
  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(st_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind_blob(int i, const void* data, std::size_t n) {
    sqlite3_bind_blob(st_, i, data, static_cast<int>(n), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind_null(int i) { sqlite3_bind_null(st_, i); return *this; }

  // Returns true while rows come; throws on error.
  bool step() {
    const int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw StoreError(std::string("sqlite step failed: ") + sqlite3_errmsg(db_));
  }
  void run() { while (step()) {} }
  void reset() {
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
  }

  std::int64_t i64(int c) const { return sqlite3_column_int64(st_, c); }
  double dbl(int c) const { return sqlite3_column_double(st_, c); }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(st_, c);
    return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
  }
  const void* blob(int c, int& n) const {
    n = sqlite3_column_bytes(st_, c);
    return sqlite3_column_blob(st_, c);
  }
  bool is_null(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }

 private:
  sqlite3* db_;
  sqlite3_stmt* st_{nullptr};
};

const char* kSchemaSql = R"SQL(
CREATE TABLE IF NOT EXISTS missions(
  vehicle_id TEXT NOT NULL, mission_id INTEGER NOT NULL, command_id INTEGER, node_id TEXT,
  phase TEXT, outcome TEXT, moves INTEGER, readings INTEGER,
  estimate_x_m REAL, estimate_y_m REAL, estimate_h_m REAL, estimate_spread_m REAL,
  gantry_x_m REAL, gantry_y_m REAL, energy_delivered_j REAL, target_energy_j REAL,
  received_power_w REAL, efficiency REAL, records_collected INTEGER,
  started_ns INTEGER, ended_ns INTEGER, duration_s REAL, path_m REAL, result TEXT, error_text TEXT,
  status_time_ns INTEGER, first_seen_ns INTEGER, updated_ns INTEGER,
  PRIMARY KEY(vehicle_id, mission_id));
CREATE INDEX IF NOT EXISTS missions_by_node ON missions(node_id, mission_id);
CREATE INDEX IF NOT EXISTS missions_by_start ON missions(started_ns);
CREATE TABLE IF NOT EXISTS nodes(
  node_id TEXT PRIMARY KEY, battery_voltage_v REAL, state_of_charge REAL, rectified_voltage_v REAL,
  stored_records INTEGER, reported_last_charge_ns INTEGER, last_charge_ns INTEGER,
  link_rssi_dbm REAL, link_loss_ratio REAL, last_heard_ns INTEGER, status_time_ns INTEGER,
  received_ns INTEGER, last_battery_log_ns INTEGER);
CREATE TABLE IF NOT EXISTS node_battery(
  node_id TEXT NOT NULL, time_ns INTEGER NOT NULL, battery_voltage_v REAL, state_of_charge REAL,
  PRIMARY KEY(node_id, time_ns)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS soil(
  node_id TEXT NOT NULL, record_id INTEGER NOT NULL, taken_ns INTEGER,
  volumetric_water_content REAL, soil_temperature_k REAL, bulk_conductivity_s_m REAL,
  chunk_id INTEGER, received_ns INTEGER,
  PRIMARY KEY(node_id, record_id)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS mission_path(
  vehicle_id TEXT NOT NULL, mission_id INTEGER NOT NULL, time_ns INTEGER NOT NULL,
  x_m REAL, y_m REAL, settled INTEGER,
  PRIMARY KEY(vehicle_id, mission_id, time_ns)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS mission_cloud(
  vehicle_id TEXT NOT NULL, mission_id INTEGER NOT NULL, slot INTEGER NOT NULL, iteration INTEGER,
  time_ns INTEGER, gantry_x_m REAL, gantry_y_m REAL, particles BLOB,
  PRIMARY KEY(vehicle_id, mission_id, slot)) WITHOUT ROWID;
)SQL";

constexpr const char* kMissionColumns =
    "vehicle_id, mission_id, command_id, node_id, phase, moves, readings, estimate_x_m, "
    "estimate_y_m, estimate_h_m, estimate_spread_m, gantry_x_m, gantry_y_m, energy_delivered_j, "
    "target_energy_j, received_power_w, efficiency, records_collected, started_ns, ended_ns, "
    "duration_s, path_m, result, error_text, status_time_ns, updated_ns";

MissionUpdate read_mission(const Stmt& s) {
  MissionUpdate m;
  m.vehicle_id = s.text(0);
  m.mission_id = static_cast<std::uint64_t>(s.i64(1));
  m.command_id = static_cast<std::uint64_t>(s.i64(2));
  m.node_id = s.text(3);
  parse_phase(s.text(4), m.phase);
  m.moves = static_cast<std::uint32_t>(s.i64(5));
  m.readings = static_cast<std::uint32_t>(s.i64(6));
  m.estimate_x_m = s.dbl(7);
  m.estimate_y_m = s.dbl(8);
  m.estimate_h_m = s.dbl(9);
  m.estimate_spread_m = s.dbl(10);
  m.gantry_x_m = s.dbl(11);
  m.gantry_y_m = s.dbl(12);
  m.energy_delivered_j = s.dbl(13);
  m.target_energy_j = s.dbl(14);
  m.received_power_w = s.dbl(15);
  m.efficiency = s.dbl(16);
  m.records_collected = static_cast<std::uint32_t>(s.i64(17));
  m.started_ns = s.i64(18);
  m.ended_ns = s.i64(19);
  m.duration_s = s.dbl(20);
  m.path_m = s.dbl(21);
  m.result = s.text(22);
  m.error_text = s.text(23);
  m.source_time_ns = s.i64(24);
  m.received_ns = s.i64(25);
  return m;
}

NodeRow read_node(const Stmt& s) {
  NodeRow n;
  n.status.node_id = s.text(0);
  n.status.battery_voltage_v = s.dbl(1);
  n.status.state_of_charge = s.dbl(2);
  n.status.rectified_voltage_v = s.dbl(3);
  n.status.stored_records = static_cast<std::uint32_t>(s.i64(4));
  n.status.last_charge_time_ns = s.i64(5);
  n.last_charge_ns = s.i64(6);
  n.status.link_rssi_dbm = s.dbl(7);
  n.status.link_loss_ratio = s.dbl(8);
  n.status.last_heard_ns = s.i64(9);
  n.status.source_time_ns = s.i64(10);
  n.status.received_ns = s.i64(11);
  n.records_stored = s.i64(12);
  n.last_record_id = s.is_null(13) ? -1 : s.i64(13);
  return n;
}

constexpr const char* kNodeSelect =
    "SELECT n.node_id, n.battery_voltage_v, n.state_of_charge, n.rectified_voltage_v, "
    "n.stored_records, n.reported_last_charge_ns, n.last_charge_ns, n.link_rssi_dbm, "
    "n.link_loss_ratio, n.last_heard_ns, n.status_time_ns, n.received_ns, "
    "(SELECT count(*) FROM soil s WHERE s.node_id = n.node_id), "
    "(SELECT max(record_id) FROM soil s WHERE s.node_id = n.node_id) FROM nodes n";

}  // namespace

Store::Store(const std::string& path, StoreLimits limits) : path_(path), limits_(limits) {
  auto open = [&](sqlite3** db, int flags) {
    if (sqlite3_open_v2(path.c_str(), db, flags | SQLITE_OPEN_NOMUTEX, nullptr) != SQLITE_OK) {
      std::string msg = *db ? sqlite3_errmsg(*db) : "out of memory";
      sqlite3_close(*db);
      *db = nullptr;
      throw StoreError("cannot open history database '" + path + "': " + msg);
    }
    sqlite3_busy_timeout(*db, 5000);
  };
  open(&wdb_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  try {
    exec(wdb_, "PRAGMA journal_mode=WAL;");
    // FULL, not NORMAL: Ingest publishes NodeDataAck right after a commit, and a bridge whose
    // dds.required_acker is empty or this monitor's id releases the readings on that ack and the
    // node deletes them. With NORMAL a power cut may roll the commit back after the ack went out.
    // One fsync per commit period (ingest.commit_period_s), not per sample.
    exec(wdb_, "PRAGMA synchronous=FULL;");
    exec(wdb_, kSchemaSql);
    // Mission id 0 is "no mission" (the IDLE status every ipt-mission publishes at start, before
    // its first command): never a mission. Histories written before that rule held one per vehicle.
    exec(wdb_, "DELETE FROM missions WHERE mission_id=0;");
    open(&rdb_, SQLITE_OPEN_READONLY);
  } catch (...) {
    sqlite3_close(wdb_);
    sqlite3_close(rdb_);
    throw;
  }
}

Store::~Store() {
  if (in_tx_) {
    try {
      commit();
    } catch (...) {
    }
  }
  sqlite3_close(rdb_);
  sqlite3_close(wdb_);
}

void Store::exec(sqlite3* db, const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "?";
    sqlite3_free(err);
    throw StoreError("sqlite error on '" + path_ + "': " + msg);
  }
}

void Store::begin() {
  if (in_tx_) return;
  exec(wdb_, "BEGIN IMMEDIATE;");
  in_tx_ = true;
}

void Store::commit() {
  if (!in_tx_) return;
  in_tx_ = false;
  try {
    exec(wdb_, "COMMIT;");
  } catch (...) {
    // A COMMIT that failed (SQLITE_FULL, read-only, I/O) may leave the transaction open: end it,
    // so the next begin() starts clean and the failure does not repeat forever.
    sqlite3_exec(wdb_, "ROLLBACK;", nullptr, nullptr, nullptr);
    throw;
  }
}

bool Store::upsert_mission(const MissionUpdate& m) {
  // A status without a mission (id 0: the IDLE status of a mission controller that has had no
  // command yet) is the vehicle's liveness only, never a mission row.
  if (m.mission_id == 0) return false;
  bool was_terminal = false;
  bool existed = false;
  std::int64_t stored_time = 0;
  {
    Stmt q(wdb_, "SELECT outcome, status_time_ns FROM missions WHERE vehicle_id=?1 AND mission_id=?2");
    q.bind(1, m.vehicle_id).bind(2, m.mission_id);
    if (q.step()) {
      existed = true;
      was_terminal = !q.is_null(0);
      stored_time = q.i64(1);
    }
  }
  // A terminal record is final; an older status (re-delivered after a restart) never overwrites
  // a newer one.
  if (existed && (was_terminal || stored_time > m.source_time_ns)) return false;
  const bool terminal = phase_terminal(m.phase);
  Stmt s(wdb_,
         "INSERT INTO missions(vehicle_id, mission_id, command_id, node_id, phase, outcome, moves, "
         "readings, estimate_x_m, estimate_y_m, estimate_h_m, estimate_spread_m, gantry_x_m, "
         "gantry_y_m, energy_delivered_j, target_energy_j, received_power_w, efficiency, "
         "records_collected, started_ns, ended_ns, duration_s, path_m, result, error_text, "
         "status_time_ns, first_seen_ns, updated_ns) VALUES (?1,?2,?3,?4,?5,?6,?7,?8,?9,?10,?11,"
         "?12,?13,?14,?15,?16,?17,?18,?19,?20,?21,?22,?23,?24,?25,?26,?27,?27) "
         "ON CONFLICT(vehicle_id, mission_id) DO UPDATE SET command_id=excluded.command_id, "
         "node_id=excluded.node_id, phase=excluded.phase, outcome=excluded.outcome, "
         "moves=excluded.moves, readings=excluded.readings, estimate_x_m=excluded.estimate_x_m, "
         "estimate_y_m=excluded.estimate_y_m, estimate_h_m=excluded.estimate_h_m, "
         "estimate_spread_m=excluded.estimate_spread_m, gantry_x_m=excluded.gantry_x_m, "
         "gantry_y_m=excluded.gantry_y_m, energy_delivered_j=excluded.energy_delivered_j, "
         "target_energy_j=excluded.target_energy_j, received_power_w=excluded.received_power_w, "
         "efficiency=excluded.efficiency, records_collected=excluded.records_collected, "
         "started_ns=excluded.started_ns, ended_ns=excluded.ended_ns, "
         "duration_s=excluded.duration_s, path_m=excluded.path_m, result=excluded.result, "
         "error_text=excluded.error_text, status_time_ns=excluded.status_time_ns, "
         "updated_ns=excluded.updated_ns");
  s.bind(1, m.vehicle_id).bind(2, m.mission_id).bind(3, m.command_id).bind(4, m.node_id);
  s.bind(5, std::string(phase_name(m.phase)));
  if (terminal) {
    s.bind(6, std::string(phase_name(m.phase)));
  } else {
    s.bind_null(6);
  }
  s.bind(7, m.moves).bind(8, m.readings).bind(9, m.estimate_x_m).bind(10, m.estimate_y_m);
  s.bind(11, m.estimate_h_m).bind(12, m.estimate_spread_m).bind(13, m.gantry_x_m);
  s.bind(14, m.gantry_y_m).bind(15, m.energy_delivered_j).bind(16, m.target_energy_j);
  s.bind(17, m.received_power_w).bind(18, m.efficiency).bind(19, m.records_collected);
  s.bind(20, m.started_ns).bind(21, m.ended_ns).bind(22, m.duration_s).bind(23, m.path_m);
  s.bind(24, m.result).bind(25, m.error_text).bind(26, m.source_time_ns).bind(27, m.received_ns);
  s.run();
  if (terminal && m.phase == Phase::kDone && m.energy_delivered_j > 0 && !m.node_id.empty()) {
    note_charge(m.node_id, m.ended_ns != 0 ? m.ended_ns : m.source_time_ns);
  }
  return terminal;
}

void Store::note_charge(const std::string& node_id, std::int64_t time_ns) {
  Stmt s(wdb_,
         "INSERT INTO nodes(node_id, last_charge_ns) VALUES (?1, ?2) ON CONFLICT(node_id) DO UPDATE "
         "SET last_charge_ns = max(coalesce(last_charge_ns, 0), excluded.last_charge_ns)");
  s.bind(1, node_id).bind(2, time_ns).run();
}

void Store::append_path(const MissionKey& key, const PathPoint& p) {
  Stmt s(wdb_,
         "INSERT OR IGNORE INTO mission_path(vehicle_id, mission_id, time_ns, x_m, y_m, settled) "
         "VALUES (?1,?2,?3,?4,?5,?6)");
  s.bind(1, key.vehicle_id).bind(2, key.mission_id).bind(3, p.time_ns).bind(4, p.x_m);
  s.bind(5, p.y_m).bind(6, p.settled ? 1 : 0).run();
}

void Store::put_cloud(const MissionKey& key, std::uint32_t slot, const CloudRow& c) {
  Stmt s(wdb_,
         "INSERT OR REPLACE INTO mission_cloud(vehicle_id, mission_id, slot, iteration, time_ns, "
         "gantry_x_m, gantry_y_m, particles) VALUES (?1,?2,?3,?4,?5,?6,?7,?8)");
  s.bind(1, key.vehicle_id).bind(2, key.mission_id).bind(3, slot).bind(4, c.iteration);
  s.bind(5, c.time_ns).bind(6, c.gantry_x_m).bind(7, c.gantry_y_m);
  // float32 x, y, h, weight per particle, host byte order (x86-64 and arm64 are little endian).
  s.bind_blob(8, c.particles.data(), c.particles.size() * sizeof(ParticleF));
  s.run();
}

void Store::upsert_node(const NodeStatusUpdate& n) {
  std::int64_t last_log = 0;
  {
    Stmt q(wdb_, "SELECT coalesce(last_battery_log_ns, 0), coalesce(status_time_ns, 0) FROM nodes "
                 "WHERE node_id=?1");
    q.bind(1, n.node_id);
    if (q.step()) {
      last_log = q.i64(0);
      if (q.i64(1) > n.source_time_ns) return;  // older than what is stored
    }
  }
  const bool log_battery =
      last_log == 0 ||
      n.source_time_ns - last_log >= static_cast<std::int64_t>(limits_.battery_interval_s * 1e9);
  Stmt s(wdb_,
         "INSERT INTO nodes(node_id, battery_voltage_v, state_of_charge, rectified_voltage_v, "
         "stored_records, reported_last_charge_ns, last_charge_ns, link_rssi_dbm, link_loss_ratio, "
         "last_heard_ns, status_time_ns, received_ns, last_battery_log_ns) "
         "VALUES (?1,?2,?3,?4,?5,?6,?6,?7,?8,?9,?10,?11,?12) ON CONFLICT(node_id) DO UPDATE SET "
         "battery_voltage_v=excluded.battery_voltage_v, state_of_charge=excluded.state_of_charge, "
         "rectified_voltage_v=excluded.rectified_voltage_v, stored_records=excluded.stored_records, "
         "reported_last_charge_ns=excluded.reported_last_charge_ns, "
         "last_charge_ns=max(coalesce(last_charge_ns, 0), excluded.last_charge_ns), "
         "link_rssi_dbm=excluded.link_rssi_dbm, link_loss_ratio=excluded.link_loss_ratio, "
         "last_heard_ns=excluded.last_heard_ns, status_time_ns=excluded.status_time_ns, "
         "received_ns=excluded.received_ns, last_battery_log_ns=excluded.last_battery_log_ns");
  s.bind(1, n.node_id).bind(2, n.battery_voltage_v).bind(3, n.state_of_charge);
  s.bind(4, n.rectified_voltage_v).bind(5, n.stored_records).bind(6, n.last_charge_time_ns);
  s.bind(7, n.link_rssi_dbm).bind(8, n.link_loss_ratio).bind(9, n.last_heard_ns);
  s.bind(10, n.source_time_ns).bind(11, n.received_ns).bind(12, log_battery ? n.source_time_ns : last_log);
  s.run();
  if (log_battery) {
    Stmt b(wdb_,
           "INSERT OR IGNORE INTO node_battery(node_id, time_ns, battery_voltage_v, state_of_charge) "
           "VALUES (?1,?2,?3,?4)");
    b.bind(1, n.node_id).bind(2, n.source_time_ns).bind(3, n.battery_voltage_v);
    b.bind(4, n.state_of_charge).run();
  }
}

int Store::insert_soil(const NodeDataUpdate& d) {
  Stmt s(wdb_,
         "INSERT OR IGNORE INTO soil(node_id, record_id, taken_ns, volumetric_water_content, "
         "soil_temperature_k, bulk_conductivity_s_m, chunk_id, received_ns) "
         "VALUES (?1,?2,?3,?4,?5,?6,?7,?8)");
  int added = 0;
  for (const SoilRecord& r : d.records) {
    s.reset();
    s.bind(1, d.node_id).bind(2, r.record_id).bind(3, r.taken_time_ns);
    s.bind(4, r.volumetric_water_content).bind(5, r.soil_temperature_k);
    s.bind(6, r.bulk_conductivity_s_m).bind(7, d.chunk_id).bind(8, d.received_ns).run();
    added += sqlite3_changes(wdb_);
  }
  return added;
}

void Store::prune() {
  // Battery history: keep the newest N points per node.
  {
    Stmt s(wdb_,
           "DELETE FROM node_battery WHERE (node_id, time_ns) IN (SELECT node_id, time_ns FROM "
           "(SELECT node_id, time_ns, row_number() OVER (PARTITION BY node_id ORDER BY time_ns DESC) "
           "AS rn FROM node_battery) WHERE rn > ?1)");
    s.bind(1, limits_.battery_points_per_node).run();
  }
  // Particle clouds: keep them for the newest N missions only.
  {
    Stmt s(wdb_,
           "DELETE FROM mission_cloud WHERE (vehicle_id, mission_id) NOT IN (SELECT vehicle_id, "
           "mission_id FROM missions ORDER BY started_ns DESC LIMIT ?1) AND (vehicle_id, mission_id) "
           "IN (SELECT vehicle_id, mission_id FROM missions)");
    s.bind(1, limits_.cloud_missions_kept).run();
  }
}

std::vector<MissionUpdate> Store::missions(const MissionQuery& q) const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  std::string sql = std::string("SELECT ") + kMissionColumns + " FROM missions WHERE 1=1";
  if (!q.vehicle_id.empty()) sql += " AND vehicle_id=?1";
  if (!q.node_id.empty()) sql += " AND node_id=?2";
  if (q.outcome == "running") {
    sql += " AND outcome IS NULL";
  } else if (!q.outcome.empty()) {
    sql += " AND outcome=?3";
  }
  sql += " ORDER BY started_ns DESC, vehicle_id LIMIT ?4 OFFSET ?5";
  Stmt s(rdb_, sql.c_str());
  if (!q.vehicle_id.empty()) s.bind(1, q.vehicle_id);
  if (!q.node_id.empty()) s.bind(2, q.node_id);
  if (!q.outcome.empty() && q.outcome != "running") s.bind(3, q.outcome);
  s.bind(4, q.limit).bind(5, q.offset);
  std::vector<MissionUpdate> out;
  while (s.step()) out.push_back(read_mission(s));
  return out;
}

std::optional<MissionUpdate> Store::mission(const MissionKey& key) const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  std::string sql = std::string("SELECT ") + kMissionColumns +
                    " FROM missions WHERE vehicle_id=?1 AND mission_id=?2";
  Stmt s(rdb_, sql.c_str());
  s.bind(1, key.vehicle_id).bind(2, key.mission_id);
  if (s.step()) return read_mission(s);
  return std::nullopt;
}

std::vector<MissionUpdate> Store::latest_mission_per_vehicle() const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  std::string sql = std::string("SELECT ") + kMissionColumns +
                    " FROM missions m WHERE mission_id = (SELECT max(mission_id) FROM missions "
                    "WHERE vehicle_id = m.vehicle_id)";
  Stmt s(rdb_, sql.c_str());
  std::vector<MissionUpdate> out;
  while (s.step()) out.push_back(read_mission(s));
  return out;
}

std::vector<PathPoint> Store::path(const MissionKey& key) const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  Stmt s(rdb_, "SELECT time_ns, x_m, y_m, settled FROM mission_path WHERE vehicle_id=?1 AND "
               "mission_id=?2 ORDER BY time_ns");
  s.bind(1, key.vehicle_id).bind(2, key.mission_id);
  std::vector<PathPoint> out;
  while (s.step()) out.push_back(PathPoint{s.i64(0), s.dbl(1), s.dbl(2), s.i64(3) != 0});
  return out;
}

std::vector<CloudRow> Store::clouds(const MissionKey& key) const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  Stmt s(rdb_, "SELECT iteration, time_ns, gantry_x_m, gantry_y_m, particles FROM mission_cloud "
               "WHERE vehicle_id=?1 AND mission_id=?2 ORDER BY iteration, time_ns");
  s.bind(1, key.vehicle_id).bind(2, key.mission_id);
  std::vector<CloudRow> out;
  while (s.step()) {
    CloudRow c;
    c.iteration = static_cast<std::uint32_t>(s.i64(0));
    c.time_ns = s.i64(1);
    c.gantry_x_m = s.dbl(2);
    c.gantry_y_m = s.dbl(3);
    int n = 0;
    const void* b = s.blob(4, n);
    c.particles.resize(static_cast<std::size_t>(n) / sizeof(ParticleF));
    if (!c.particles.empty()) std::memcpy(c.particles.data(), b, c.particles.size() * sizeof(ParticleF));
    out.push_back(std::move(c));
  }
  return out;
}

std::vector<NodeRow> Store::nodes() const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  Stmt s(rdb_, (std::string(kNodeSelect) + " ORDER BY n.node_id").c_str());
  std::vector<NodeRow> out;
  while (s.step()) out.push_back(read_node(s));
  return out;
}

std::optional<NodeRow> Store::node(const std::string& node_id) const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  Stmt s(rdb_, (std::string(kNodeSelect) + " WHERE n.node_id=?1").c_str());
  s.bind(1, node_id);
  if (s.step()) return read_node(s);
  return std::nullopt;
}

std::vector<BatteryPoint> Store::battery(const std::string& node_id, int limit) const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  Stmt s(rdb_, "SELECT time_ns, battery_voltage_v, state_of_charge FROM (SELECT * FROM node_battery "
               "WHERE node_id=?1 ORDER BY time_ns DESC LIMIT ?2) ORDER BY time_ns");
  s.bind(1, node_id).bind(2, limit);
  std::vector<BatteryPoint> out;
  while (s.step()) out.push_back(BatteryPoint{s.i64(0), s.dbl(1), s.dbl(2)});
  return out;
}

std::vector<StoredSoil> Store::soil(const std::string& node_id, int limit) const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  Stmt s(rdb_, "SELECT record_id, taken_ns, volumetric_water_content, soil_temperature_k, "
               "bulk_conductivity_s_m, chunk_id, received_ns FROM soil WHERE node_id=?1 "
               "ORDER BY record_id DESC LIMIT ?2");
  s.bind(1, node_id).bind(2, limit);
  std::vector<StoredSoil> out;
  while (s.step()) {
    StoredSoil r;
    r.record.record_id = static_cast<std::uint32_t>(s.i64(0));
    r.record.taken_time_ns = s.i64(1);
    r.record.volumetric_water_content = s.dbl(2);
    r.record.soil_temperature_k = s.dbl(3);
    r.record.bulk_conductivity_s_m = s.dbl(4);
    r.chunk_id = static_cast<std::uint32_t>(s.i64(5));
    r.received_ns = s.i64(6);
    out.push_back(r);
  }
  return out;
}

std::int64_t Store::count(const std::string& table) const {
  static const std::set<std::string> kTables{"missions", "nodes", "node_battery", "soil",
                                             "mission_path", "mission_cloud"};
  if (kTables.count(table) == 0) throw StoreError("unknown table " + table);
  std::lock_guard<std::mutex> lock(read_mutex_);
  Stmt s(rdb_, ("SELECT count(*) FROM " + table).c_str());
  s.step();
  return s.i64(0);
}

}  // namespace ipt::fleet
