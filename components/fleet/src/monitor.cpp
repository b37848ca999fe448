#include "ipt/fleet/monitor.hpp"

#include <spdlog/spdlog.h>

#include <fstream>

#include "ipt/common/service.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/fleet/dds_adapter.hpp"

namespace ipt::fleet {

ipt::config::Schema monitor_schema() {
  ipt::config::Schema s;
  s.add_string("monitor.id", "fleet-1", "Name of this monitor: the acker_id of its NodeDataAck samples");
  s.add_string("history.path", "fleet-history.sqlite",
               "SQLite file holding the mission, node, battery and soil history (created when missing)");
  s.add_double("history.commit_period_s", 0.2, 0.01, 10.0, "s",
               "Writes are batched into one transaction per period; acks go out after each commit");
  s.add_double("history.prune_period_s", 60.0, 1.0, 86400.0, "s", "How often retention limits are applied").advanced();
  s.add_double("history.battery_interval_s", 60.0, 0.0, 86400.0, "s",
               "At most one stored battery point per node per interval (decimation)");
  s.add_int("history.battery_points_per_node", 1000, 10, 1000000, "",
            "Battery points kept per node; older ones are deleted");
  s.add_int("history.cloud_missions_kept", 500, 1, 10000000, "",
            "Particle clouds are kept for this many most recent missions (mission rows are kept forever)");
  s.add_int("memory.mission_details_cached", 64, 1, 100000, "",
            "Missions whose gantry path and clouds stay in memory (least recently updated evicted first)");
  s.add_int("memory.path_points_per_mission", 2000, 10, 1000000, "", "Gantry path points kept per mission");
  s.add_double("memory.path_min_interval_s", 0.25, 0.0, 60.0, "s",
               "Moving gantry poses closer in time than this are not kept (settled poses always are)");
  s.add_int("memory.clouds_first_kept", 5, 0, 1000, "",
            "Particle clouds of iterations 0..N-1 are kept per mission, plus the latest one");
  s.add_int("memory.cloud_particles_kept", 500, 10, 2000, "", "Stored clouds are thinned to this many particles");
  s.add_int("memory.max_vehicles", 10000, 1, 1000000, "", "Vehicle ids beyond this many are ignored").advanced();
  s.add_int("memory.max_nodes", 100000, 1, 10000000, "", "Node ids beyond this many are ignored").advanced();
  s.add_int("memory.max_queue", 200000, 100, 10000000, "",
            "Ingest queue bound; beyond it samples are dropped and counted (NodeData is then re-sent "
            "by the bridge, which sees no ack)").advanced();
  s.add_double("nodes.charge_due_soc", 0.3, 0.0, 1.0, "", "A node below this state of charge is due for charging");
  s.add_double("nodes.charge_due_age_s", 7 * 86400.0, 1.0, 1e9, "s",
               "A node whose last successful charge is older than this is due");
  s.add_double("nodes.offline_s", 3600.0, 1.0, 1e9, "s", "A node not heard for this long is shown silent");
  s.add_double("vehicles.offline_s", 10.0, 0.5, 1e9, "s",
               "A vehicle with no sample for this long is shown offline (its states heartbeat at >= 1 Hz)");
  s.add_string("http.bind_address", "127.0.0.1",
               "Address the dashboard listens on (0.0.0.0 for every interface)");
  s.add_int("http.port", 8780, 0, 65535, "", "Dashboard TCP port; 0 picks a free one (see http.port_file)");
  s.add_string("http.port_file", "", "When set, the bound port is written to this file (for scripts and tests)");
  s.add_int("http.threads", 4, 1, 64, "", "HTTP worker threads");
  s.add_double("http.poll_period_s", 0.5, 0.1, 60.0, "s", "How often the dashboard polls the API");
  s.add_string("http.title", "IPT fleet", "Title shown on the dashboard");
  s.add_int("dds.max_instances", 4096, 16, 1000000, "",
            "Keyed instances (vehicles, nodes) each reader tracks; Fast DDS defaults to only 10").advanced();
  return s;
}

MonitorOptions monitor_options(const ipt::config::Config& c) {
  MonitorOptions o;
  o.monitor_id = c.get_string("monitor.id");
  o.db_path = c.get_string("history.path");
  o.ingest.commit_period_s = c.get_double("history.commit_period_s");
  o.ingest.prune_period_s = c.get_double("history.prune_period_s");
  o.ingest.max_queue = static_cast<std::size_t>(c.get_int("memory.max_queue"));
  o.store.battery_interval_s = c.get_double("history.battery_interval_s");
  o.store.battery_points_per_node = static_cast<int>(c.get_int("history.battery_points_per_node"));
  o.store.cloud_missions_kept = static_cast<int>(c.get_int("history.cloud_missions_kept"));
  o.limits.mission_details_cached = static_cast<int>(c.get_int("memory.mission_details_cached"));
  o.limits.path_points_per_mission = static_cast<int>(c.get_int("memory.path_points_per_mission"));
  o.limits.path_min_interval_s = c.get_double("memory.path_min_interval_s");
  o.limits.clouds_first_kept = static_cast<int>(c.get_int("memory.clouds_first_kept"));
  o.limits.cloud_particles_kept = static_cast<int>(c.get_int("memory.cloud_particles_kept"));
  o.limits.max_vehicles = static_cast<int>(c.get_int("memory.max_vehicles"));
  o.limits.max_nodes = static_cast<int>(c.get_int("memory.max_nodes"));
  o.limits.charge_due_soc = c.get_double("nodes.charge_due_soc");
  o.limits.charge_due_age_s = c.get_double("nodes.charge_due_age_s");
  o.limits.node_offline_s = c.get_double("nodes.offline_s");
  o.limits.vehicle_offline_s = c.get_double("vehicles.offline_s");
  o.http.bind_address = c.get_string("http.bind_address");
  o.http.port = static_cast<int>(c.get_int("http.port"));
  o.http.threads = static_cast<int>(c.get_int("http.threads"));
  o.http.poll_period_s = c.get_double("http.poll_period_s");
  o.http.title = c.get_string("http.title");
  o.port_file = c.get_string("http.port_file");
  o.max_instances = static_cast<int>(c.get_int("dds.max_instances"));
  return o;
}

int run_monitor(const MonitorOptions& o, const std::string& profiles_path, int domain_id,
                const std::string& qos_set) {
  using namespace ipt::msg;
  namespace topics = ipt::dds::topics;
  namespace roles = ipt::dds::roles;

  Store store(o.db_path, o.store);
  Metrics metrics;
  MonitorCore core(store, metrics, o.limits);
  core.load_history();

  ipt::dds::Participant participant(profiles_path, domain_id, "ipt-fleet", qos_set);
  FleetWriter<NodeDataAckPubSubType> ack_writer(participant, topics::kNodeDataAck, roles::kCommandWriter,
                                                o.max_instances);
  std::mutex ack_mutex;
  Ingest ingest(core, metrics, o.ingest, [&](const NodeDataAckOut& a) {
    NodeDataAck msg;
    to_msg(a, o.monitor_id, msg);
    std::lock_guard<std::mutex> lock(ack_mutex);
    if (!ack_writer.write(msg, ipt::time::now_ns())) spdlog::warn("NodeDataAck for {} refused", a.node_id);
  });
  ingest.start();

  auto feed = [&ingest](auto record, std::int64_t reception_ns) {
    record.received_ns = reception_ns != 0 ? reception_ns : ipt::time::now_ns();
    ingest.push(std::move(record));
  };
  const int n = o.max_instances;
  // Readers after the ack writer and ingest: destroyed first, so no callback outlives them.
  FleetReader<MissionStatusPubSubType> r_mission(participant, topics::kMissionStatus, roles::kStateReader, n,
      [&](const MissionStatus& s, std::int64_t t) { feed(to_record(s), t); });
  // Finished missions, the last 32 per vehicle: those that ran while this monitor was down.
  FleetReader<MissionStatusPubSubType> r_record(participant, topics::kMissionRecord, roles::kRecordReader, n,
      [&](const MissionStatus& s, std::int64_t t) { feed(to_record(s), t); });
  FleetReader<AlignmentEstimatePubSubType> r_estimate(participant, topics::kAlignmentEstimate, roles::kStateReader, n,
      [&](const AlignmentEstimate& s, std::int64_t t) { feed(to_record(s), t); });
  FleetReader<ParticleCloudPubSubType> r_cloud(participant, topics::kParticleCloud, roles::kStreamReader, n,
      [&](const ParticleCloud& s, std::int64_t t) { feed(to_record(s), t); });
  FleetReader<GantryStatePubSubType> r_gantry(participant, topics::kGantryState, roles::kStateReader, n,
      [&](const GantryState& s, std::int64_t t) { feed(to_record(s), t); });
  FleetReader<NodeStatusPubSubType> r_node(participant, topics::kNodeStatus, roles::kStateReader, n,
      [&](const NodeStatus& s, std::int64_t t) { feed(to_record(s), t); });
  FleetReader<NodeDataPubSubType> r_data(participant, topics::kNodeData, roles::kFieldLinkReader, n,
      [&](const NodeData& s, std::int64_t t) { feed(to_record(s), t); });

  metrics.set_gauges([&] {
    const std::int64_t now = ipt::time::now_ns();
    return std::vector<Metrics::Gauge>{
        {"ipt_fleet_vehicles", "Vehicles the monitor knows (seen live or in the history).",
         static_cast<double>(core.vehicle_count())},
        {"ipt_fleet_nodes", "Buried nodes the monitor knows (seen live or in the history).",
         static_cast<double>(core.node_count())},
        {"ipt_fleet_nodes_charge_due", "Nodes due for a charge (low state of charge, never or long ago charged).",
         static_cast<double>(core.charge_due_count(now))},
        {"ipt_fleet_mission_details_cached", "Missions whose gantry path and clouds are held in memory (LRU).",
         static_cast<double>(core.details_cached())},
        {"ipt_fleet_ingest_queue_depth", "Samples received but not yet applied by the ingest thread.",
         static_cast<double>(ingest.queue_depth())},
        {"ipt_fleet_history_missions", "Mission rows in the history file.",
         static_cast<double>(store.count("missions"))},
        {"ipt_fleet_history_soil_records", "Soil record rows in the history file.",
         static_cast<double>(store.count("soil"))},
        {"process_resident_memory_bytes", "Resident memory of the monitor process in bytes.", resident_memory_bytes()},
    };
  });

  HttpServer http(core, metrics, o.http);
  http.start();
  if (!o.port_file.empty()) {
    const std::string tmp = o.port_file + ".tmp";
    std::ofstream(tmp) << http.port() << "\n";
    std::rename(tmp.c_str(), o.port_file.c_str());
  }
  spdlog::info("ipt-fleet monitoring domain {} into {}", domain_id, o.db_path);
  ipt::service::Watchdog watchdog;
  ipt::service::notify_ready("dashboard on port " + std::to_string(http.port()));
  while (!ipt::shutdown::requested()) {
    watchdog.kick();
    ipt::shutdown::wait_for(std::chrono::milliseconds(500));
  }
  ipt::service::notify_stopping();
  spdlog::info("shutting down: committing history");
  http.stop();
  ingest.stop();
  ack_writer.wait_acknowledged(std::chrono::milliseconds(500));
  return 0;
}

}  // namespace ipt::fleet
