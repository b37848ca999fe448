#include <spdlog/spdlog.h>

#include <atomic>
#include <deque>
#include <mutex>

#include "ipt/bridge/bridge_app.hpp"
#include "ipt/bridge/sqlite.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/radio/service.hpp"
#include "nodePubSubTypes.h"

namespace ipt::bridge {

config::Schema archive_schema() {
  config::Schema s;
  s.add_string("archive.path", "/var/lib/ipt/node-archive.sqlite", "SQLite file holding every reading once");
  s.add_string("archive.acker_id", "fleet-archive", "acker_id of the NodeDataAck this archive sends");
  return s;
}

int run_archive(const cli::Context& ctx) {
  const auto& cfg = ctx.config;
  const std::string acker = cfg.get_string("archive.acker_id");
  ipt::shutdown::install_handlers();
  Database db(cfg.get_string("archive.path"));
  db.exec(
      "CREATE TABLE IF NOT EXISTS readings(node TEXT NOT NULL, record_id INTEGER NOT NULL, "
      "taken_ns INTEGER NOT NULL, vwc REAL, temperature_k REAL, conductivity_s_m REAL, "
      "received_ns INTEGER NOT NULL, PRIMARY KEY(node, record_id))");
  db.exec("CREATE TABLE IF NOT EXISTS stats(name TEXT PRIMARY KEY, value INTEGER NOT NULL)");
  Statement insert(db,
                   "INSERT OR IGNORE INTO readings(node, record_id, taken_ns, vwc, temperature_k, "
                   "conductivity_s_m, received_ns) VALUES(?,?,?,?,?,?,?)");
  Statement bump(db,
                 "INSERT INTO stats(name, value) VALUES(?, ?) ON CONFLICT(name) DO UPDATE SET value=value+excluded.value");

  ipt::dds::Participant participant(ctx.options.profiles_path, ctx.options.domain_id, "ipt-node-archive", ctx.options.qos_set);
  ipt::dds::Writer<ipt::msg::NodeDataAckPubSubType> ack_writer(participant, ipt::dds::topics::kNodeDataAck,
                                                               ipt::dds::roles::kCommandWriter);
  std::mutex mutex;
  std::deque<ipt::msg::NodeData> queue;
  std::atomic<bool> store_failing{false};
  ipt::dds::Reader<ipt::msg::NodeDataPubSubType> reader(
      participant, ipt::dds::topics::kNodeData, ipt::dds::roles::kFieldLinkReader,
      [&](const ipt::msg::NodeData& d, const ipt::dds::SampleContext&) {
        // While commits fail, hold only a little: what is not acknowledged comes again (the
        // bridge republishes it), so memory stays flat however long the disk stays full.
        std::lock_guard<std::mutex> lock(mutex);
        if (queue.size() < (store_failing ? 1000u : 100000u)) queue.push_back(d);
      });

  std::uint64_t fresh_total = 0, dup_total = 0, acks_refused = 0, store_failures = 0;
  double failing_since_s = 0.0, retry_at_s = 0.0, retry_delay_s = 0.5;
  ipt::service::Watchdog watchdog;
  ipt::service::notify_ready("archiving");
  double last_log_s = ipt::time::monotonic_s();
  while (!ipt::shutdown::requested()) {
    // A chunk is acknowledged only once it is committed. A commit that fails (disk full, file
    // made read-only, I/O error) is rolled back, nothing is acknowledged, and the chunk and all
    // after it wait in the queue for the next try, with backoff: the bridge and the node keep
    // their copies, so nothing is lost, and the archive recovers by itself when space returns.
    std::deque<ipt::msg::NodeData> batch;
    if (!store_failing || ipt::time::monotonic_s() >= retry_at_s) {
      std::lock_guard<std::mutex> lock(mutex);
      batch.swap(queue);
    }
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const auto& d = batch[i];
      if (d.records().empty()) continue;
      std::int64_t fresh = 0;
      std::uint32_t last = 0;
      try {
        Transaction tx(db);
        for (const auto& r : d.records()) {
          insert.bind(1, d.node_id().to_string()).bind(2, std::int64_t{r.record_id()}).bind(3, std::int64_t{r.taken_time_ns()});
          insert.bind(4, r.volumetric_water_content()).bind(5, r.soil_temperature_k());
          insert.bind(6, r.bulk_conductivity_s_m()).bind(7, ipt::time::now_ns());
          fresh += insert.run();
          last = std::max(last, r.record_id());
        }
        const std::int64_t dup = static_cast<std::int64_t>(d.records().size()) - fresh;
        bump.bind(1, std::string("records_new")).bind(2, fresh).run();
        bump.bind(1, std::string("records_duplicate")).bind(2, dup).run();
        // Durable before the ack, power cuts included (Database runs synchronous=FULL: the WAL is
        // fsynced by COMMIT): the bridge may forget, and the node delete, only what is on our disk.
        tx.commit();
        fresh_total += static_cast<std::uint64_t>(fresh);
        dup_total += static_cast<std::uint64_t>(dup);
      } catch (const std::runtime_error& e) {
        const double now = ipt::time::monotonic_s();
        if (!store_failing) failing_since_s = now;
        retry_delay_s = store_failing ? std::min(10.0, retry_delay_s * 2.0) : 0.5;
        store_failing = true;
        retry_at_s = now + retry_delay_s;
        ++store_failures;
        spdlog::error("archive: cannot store {} chunk {} ({} readings): {}; not acknowledged (the bridge keeps "
                      "them), retrying in {:.1f} s (failing for {:.0f} s, {} failed commits)",
                      d.node_id().to_string(), d.chunk_id(), d.records().size(), e.what(), retry_delay_s,
                      now - failing_since_s, store_failures);
        ipt::service::notify_status("store failing: " + std::string(e.what()));
        std::lock_guard<std::mutex> lock(mutex);
        queue.insert(queue.begin(), batch.begin() + static_cast<std::ptrdiff_t>(i), batch.end());
        break;
      }
      if (store_failing) {
        spdlog::warn("archive: storing again after {:.0f} s ({} failed commits)",
                     ipt::time::monotonic_s() - failing_since_s, store_failures);
        ipt::service::notify_status("archiving");
        store_failing = false;
      }
      ipt::msg::NodeDataAck ack;
      ack.node_id(d.node_id());
      ack.chunk_id(d.chunk_id());
      ack.last_record_id(last);
      ack.acker_id(acker);
      if (!ack_writer.write(ack)) {
        // The bridge republishes what stays unacknowledged, so this heals itself if it passes;
        // if it does not, the readings still are on our disk but the node cannot free its store.
        if (acks_refused++ % 100 == 0) {
          spdlog::error("archive: DDS refused the ack of {} chunk {} ({} refused so far; resource limits "
                        "of the command role?)", d.node_id().to_string(), d.chunk_id(), acks_refused);
        }
      }
      spdlog::debug("archive: {} chunk {}: {} new, {} duplicate; acknowledged", d.node_id().to_string(),
                    d.chunk_id(), fresh, static_cast<std::int64_t>(d.records().size()) - fresh);
    }
    watchdog.kick();
    const double now = ipt::time::monotonic_s();
    if (now - last_log_s > 10.0) {
      last_log_s = now;
      spdlog::info("archive: readings new={} duplicate={}", fresh_total, dup_total);
    }
    if (batch.empty() || store_failing) ipt::shutdown::wait_for(std::chrono::milliseconds(20));
  }
  ipt::service::notify_stopping();
  spdlog::info("archive: stopped; readings new={} duplicate={}", fresh_total, dup_total);
  return 0;
}

}  // namespace ipt::bridge
