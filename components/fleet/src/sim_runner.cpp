#include "ipt/fleet/sim_runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/fleet/dds_adapter.hpp"

namespace ipt::fleet {

SimRunOptions sim_run_options(const ipt::config::Config& c) {
  SimRunOptions o;
  o.params = sim_params(c);
  o.seed = static_cast<std::uint64_t>(c.get_int("fleet.seed"));
  o.tick_s = c.get_double("fleet.tick_s");
  o.duration_s = c.get_double("fleet.duration_s");
  o.linger_s = c.get_double("fleet.linger_s");
  o.truth_path = c.get_string("fleet.truth_path");
  return o;
}

namespace {

using namespace ipt::msg;

class DdsSink : public Sink {
 public:
  DdsSink(ipt::dds::Participant& p, int n)
      : mission_(p, ipt::dds::topics::kMissionStatus, ipt::dds::roles::kStateWriter, n),
        record_(p, ipt::dds::topics::kMissionRecord, ipt::dds::roles::kRecordWriter, n),
        estimate_(p, ipt::dds::topics::kAlignmentEstimate, ipt::dds::roles::kStateWriter, n),
        cloud_(p, ipt::dds::topics::kParticleCloud, ipt::dds::roles::kStreamWriter, n),
        gantry_(p, ipt::dds::topics::kGantryState, ipt::dds::roles::kStateWriter, n),
        node_(p, ipt::dds::topics::kNodeStatus, ipt::dds::roles::kStateWriter, n),
        data_(p, ipt::dds::topics::kNodeData, ipt::dds::roles::kFieldLinkWriter, n) {}

  void publish(const Event& e) override {
    std::visit([this](const auto& r) { write(r); }, e);
  }
  SimRunStats stats;

 private:
  template <class W, class M>
  void put(W& w, M& msg, std::int64_t t) {
    ++stats.samples_written;
    if (!w.write(msg, t)) {
      if (stats.writes_refused++ % 1000 == 0) spdlog::warn("DDS refused a write ({} so far)", stats.writes_refused);
    }
  }
  void write(const MissionUpdate& r) {
    MissionStatus m;
    to_msg(r, m);
    put(mission_, m, r.source_time_ns);
    // Once per mission, as ipt-mission does.
    if (phase_terminal(r.phase) && recorded_[r.vehicle_id] != r.mission_id) {
      recorded_[r.vehicle_id] = r.mission_id;
      put(record_, m, r.source_time_ns);
    }
  }
  void write(const EstimateUpdate& r) { AlignmentEstimate m; to_msg(r, m); put(estimate_, m, r.source_time_ns); }
  void write(const CloudUpdate& r) { ParticleCloud m; to_msg(r, m); put(cloud_, m, r.source_time_ns); }
  void write(const GantryUpdate& r) { GantryState m; to_msg(r, m); put(gantry_, m, r.source_time_ns); }
  void write(const NodeStatusUpdate& r) { NodeStatus m; to_msg(r, m); put(node_, m, r.source_time_ns); }
  void write(const NodeDataUpdate& r) { NodeData m; to_msg(r, m); put(data_, m, r.source_time_ns); }

  FleetWriter<MissionStatusPubSubType> mission_;
  FleetWriter<MissionStatusPubSubType> record_;
  std::map<std::string, std::uint64_t> recorded_;  // vehicle -> last mission put on the record topic
  FleetWriter<AlignmentEstimatePubSubType> estimate_;
  FleetWriter<ParticleCloudPubSubType> cloud_;
  FleetWriter<GantryStatePubSubType> gantry_;
  FleetWriter<NodeStatusPubSubType> node_;
  FleetWriter<NodeDataPubSubType> data_;
};

}  // namespace

SimRunStats run_sim(const SimRunOptions& o, ipt::dds::Participant& participant, const std::atomic<bool>& stop) {
  std::mt19937_64 rng(o.seed);
  const std::int64_t start_ns = ipt::time::now_ns();
  FleetSim sim(o.params, rng, start_ns);
  DdsSink sink(participant, o.max_instances);
  std::mutex ack_mutex;
  std::vector<NodeDataAckOut> acks;
  std::uint64_t acks_received = 0;
  FleetReader<NodeDataAckPubSubType> ack_reader(
      participant, ipt::dds::topics::kNodeDataAck, ipt::dds::roles::kCommandReader, o.max_instances,
      [&](const NodeDataAck& a, std::int64_t) {
        std::lock_guard<std::mutex> lock(ack_mutex);
        acks.push_back(to_record(a));
      });
  spdlog::info("ipt-fleet-sim: {} vehicles, {} nodes, seed {}", o.params.vehicles, o.params.nodes, o.seed);

  const auto tick = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(o.tick_s));
  auto next = std::chrono::steady_clock::now();
  double quota_done_at_s = -1;
  std::size_t reported = 0;
  double slowest_step_s = 0;
  std::uint64_t slow_steps = 0;
  while (!stop.load() && !ipt::shutdown::requested()) {
    const std::int64_t now = ipt::time::now_ns();
    const double t = static_cast<double>(now - start_ns) * 1e-9;
    if (o.duration_s > 0 && t >= o.duration_s) break;
    {
      std::lock_guard<std::mutex> lock(ack_mutex);
      for (const NodeDataAckOut& a : acks) sim.on_ack(a);
      acks_received += acks.size();
      acks.clear();
    }
    const auto step_start = std::chrono::steady_clock::now();
    sim.step(now, sink);
    const double step_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start).count();
    if (step_s > slowest_step_s) slowest_step_s = step_s;
    if (step_s > 0.5) {
      // A step only computes and writes; this long means DDS writes blocked (or the host starved us).
      ++slow_steps;
      spdlog::warn("simulation step took {:.2f} s at t = {:.1f} s ({} slow steps so far)", step_s, t, slow_steps);
    }
    for (; reported < sim.finished().size(); ++reported) {
      const MissionTruth& m = sim.finished()[reported];
      const int quota = o.params.missions_per_vehicle * o.params.vehicles;
      spdlog::info("t = {:.1f} s: {} mission {} at {}: {} (error {:.1f} mm), {} finished{}", t, m.vehicle_id,
                   m.mission_id, m.node_id, phase_name(m.outcome), m.error_m * 1000, reported + 1,
                   quota > 0 ? fmt::format(" of {}", quota) : std::string());
    }
    if (sim.quota_done()) {
      if (quota_done_at_s < 0) {
        quota_done_at_s = t;
        spdlog::info("mission quota reached after {:.1f} s", t);
      }
      const double since = t - quota_done_at_s;
      // Wait for the acks of the last chunks, but not forever (no monitor may be running).
      if (o.linger_s > 0 && since >= o.linger_s && (sim.unacked_chunks() == 0 || since >= 3 * o.linger_s)) break;
    }
    next += tick;
    const auto now_steady = std::chrono::steady_clock::now();
    if (next < now_steady) next = now_steady;  // fell behind: do not try to catch up in a burst
    std::this_thread::sleep_until(next);
  }
  if (!o.truth_path.empty()) {
    const std::string tmp = o.truth_path + ".tmp";
    std::ofstream(tmp) << sim.truth_json() << "\n";
    std::rename(tmp.c_str(), o.truth_path.c_str());
  }
  SimRunStats stats = sink.stats;
  stats.acks_received = acks_received;
  stats.missions_finished = sim.finished().size();
  spdlog::info("ipt-fleet-sim: {} samples written ({} refused), {} missions finished, {} records sent, "
               "{} acks, {} chunks unacknowledged",
               stats.samples_written, stats.writes_refused, stats.missions_finished, sim.records_sent(),
               acks_received, sim.unacked_chunks());
  spdlog::info("ipt-fleet-sim: slowest step {:.3f} s, {} steps over 0.5 s", slowest_step_s, slow_steps);
  return stats;
}

}  // namespace ipt::fleet
