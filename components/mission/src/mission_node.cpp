#include "ipt/mission/mission_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <type_traits>
#include <utility>

#include "alignmentPubSubTypes.h"
#include "gantryPubSubTypes.h"
#include "ipt/common/event_queue.hpp"
#include "ipt/common/service.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/dds/gantry_msg.hpp"
#include "ipt/dds/sensing_msg.hpp"
#include "ipt/mission/mission_config.hpp"
#include "ipt/mission/mission_machine.hpp"
#include "ipt/mission/mission_journal.hpp"
#include "missionPubSubTypes.h"
#include "nodePubSubTypes.h"
#include "sensingPubSubTypes.h"

namespace ipt::mission {

namespace msg = ipt::msg;
namespace dds = ipt::dds;
using namespace std::chrono_literals;

namespace {

msg::MissionPhase to_msg(Phase p) {
  switch (p) {
    case Phase::kIdle: return msg::MISSION_IDLE;
    case Phase::kAligning: return msg::MISSION_ALIGNING;
    case Phase::kCharging: return msg::MISSION_CHARGING;
    case Phase::kCollecting: return msg::MISSION_COLLECTING;
    case Phase::kCharacterizing: return msg::MISSION_CHARACTERIZING;
    case Phase::kDone: return msg::MISSION_DONE;
    case Phase::kFailed: return msg::MISSION_FAILED;
    case Phase::kAborted: return msg::MISSION_ABORTED;
  }
  return msg::MISSION_IDLE;
}

class DdsOutbox : public Outbox {
 public:
  DdsOutbox(dds::Participant& p, std::string vehicle)
      : vehicle_(std::move(vehicle)),
        status_(p, dds::topics::kMissionStatus, dds::roles::kStateWriter),
        record_(p, dds::topics::kMissionRecord, dds::roles::kRecordWriter),
        control_(p, dds::topics::kAlignmentControl, dds::roles::kCommandWriter),
        gantry_(p, dds::topics::kGantryCommand, dds::roles::kCommandWriter),
        request_(p, dds::topics::kMeasurementRequest, dds::roles::kCommandWriter),
        ack_(optional_ack_writer(p)) {}

  bool estimator_reachable() override { return control_.matched() > 0; }
  void alignment_start(std::uint64_t mission_id, const std::string& node_id, double dmin, double dmax,
                       std::uint64_t seed) override {
    msg::AlignmentControl c;
    c.vehicle_id(vehicle_);
    c.mission_id(mission_id);
    c.kind(msg::ALIGNMENT_START);
    c.node_id(node_id);
    c.distal_min_m(dmin);
    c.distal_max_m(dmax);
    c.seed(seed);
    control_.write(c);
  }
  void alignment_cancel(std::uint64_t mission_id) override {
    msg::AlignmentControl c;
    c.vehicle_id(vehicle_);
    c.mission_id(mission_id);
    c.kind(msg::ALIGNMENT_CANCEL);
    control_.write(c);
  }
  void gantry_move(std::uint64_t id, const Pose& target) override { gantry(id, msg::GANTRY_MOVE_TO, target); }
  void gantry_stop(std::uint64_t id) override { gantry(id, msg::GANTRY_STOP, Pose{}); }
  void measurement_request(std::uint64_t id, bool voltage, const std::string& node_id, const Pose& pose,
                           double window_s, std::uint64_t gantry_command_id) override {
    msg::MeasurementRequest r =
        dds::measurement_request(vehicle_, id, voltage, node_id, pose.x_m, pose.y_m, window_s, gantry_command_id);
    if (!request_.write(r)) spdlog::warn("MeasurementRequest {} refused by DDS", id);
  }
  void node_data_ack(const std::string& node_id, std::uint32_t chunk_id, std::uint32_t last_record_id) override {
    msg::NodeDataAck a;
    a.node_id(node_id);
    a.chunk_id(chunk_id);
    a.last_record_id(last_record_id);
    a.acker_id("mission:" + vehicle_);
    if (ack_) ack_->write(a);
  }
  void status(const Status& s) override {
    msg::MissionStatus m;
    m.vehicle_id(vehicle_);
    m.mission_id(s.mission_id);
    m.command_id(s.command_id);
    m.node_id(s.node_id.substr(0, 32));
    m.phase(to_msg(s.phase));
    m.moves(s.moves);
    m.readings(s.readings);
    m.estimate().x_m(s.estimate.x_m);
    m.estimate().y_m(s.estimate.y_m);
    m.estimate_h_m(s.estimate_h_m);
    m.estimate_spread_m(s.estimate_spread_m);
    m.gantry_pose().x_m(s.gantry_pose.x_m);
    m.gantry_pose().y_m(s.gantry_pose.y_m);
    m.energy_delivered_j(s.energy_delivered_j);
    m.target_energy_j(s.target_energy_j);
    m.received_power_w(s.received_power_w);
    m.efficiency(s.efficiency);
    m.records_collected(s.records_collected);
    m.started_ns(s.started_ns);
    m.ended_ns(s.ended_ns);
    m.duration_s(s.duration_s);
    m.path_m(s.path_m);
    m.result(s.result.substr(0, 63));
    m.error_text(s.error_text.substr(0, 255));
    status_.write(m);
    // A finished mission goes once onto the record topic too: a fleet monitor that was down while
    // this vehicle ran several missions still gets each (the state topic keeps only the newest).
    if (is_final(s.phase) && s.mission_id != 0 && s.mission_id != recorded_mission_id_) {
      if (record_.write(m)) recorded_mission_id_ = s.mission_id;
    }
  }

 private:
  void gantry(std::uint64_t id, msg::GantryCommandKind kind, const Pose& target) {
    msg::GantryCommand c;
    c.vehicle_id(vehicle_);
    c.command_id(id);
    c.kind(kind);
    c.target().x_m(target.x_m);
    c.target().y_m(target.y_m);
    c.issuer("mission");
    gantry_.write(c);
  }

  std::string vehicle_;
  dds::Writer<msg::MissionStatusPubSubType> status_;
  dds::Writer<msg::MissionStatusPubSubType> record_;
  std::uint64_t recorded_mission_id_{0};
  dds::Writer<msg::AlignmentControlPubSubType> control_;
  dds::Writer<msg::GantryCommandPubSubType> gantry_;
  dds::Writer<msg::MeasurementRequestPubSubType> request_;
  std::unique_ptr<dds::Writer<msg::NodeDataAckPubSubType>> ack_;

  // The mission's own NodeDataAck is informational (the bridge releases node data on the archive's
  // ack only, dds.required_acker). Under DDS-Security only the archive may publish NodeDataAck
  // (deploy/security/make-pki.sh), so a refused writer means: run without it.
  static std::unique_ptr<dds::Writer<msg::NodeDataAckPubSubType>> optional_ack_writer(dds::Participant& p) {
    try {
      return std::make_unique<dds::Writer<msg::NodeDataAckPubSubType>>(p, dds::topics::kNodeDataAck,
                                                                       dds::roles::kCommandWriter);
    } catch (const dds::EntityError& e) {
      spdlog::warn("ipt-mission: no NodeDataAck writer ({}): not permitted to this identity? The mission "
                   "does not acknowledge node data; the archive does", e.what());
      return nullptr;
    }
  }
};

// The posterior mode is the estimate to act on; an estimator that reports none (mode_mass 0,
// e.g. before its first reading) gives its best particle.
Pose mode_or_best(const msg::AlignmentEstimate& e) {
  return e.mode_mass() > 0.0 ? Pose{e.mode_x_m(), e.mode_y_m()} : Pose{e.best_x_m(), e.best_y_m()};
}

RunState from_msg(msg::AlignmentRunState s) {
  switch (s) {
    case msg::ALIGNMENT_RUNNING: return RunState::kRunning;
    case msg::ALIGNMENT_CONVERGED: return RunState::kConverged;
    case msg::ALIGNMENT_FAILED: return RunState::kFailed;
    case msg::ALIGNMENT_CANCELLED: return RunState::kCancelled;
    default: return RunState::kIdle;
  }
}

CommandKind from_msg(msg::MissionCommandKind k) {
  switch (k) {
    case msg::MISSION_ALIGN: return CommandKind::kAlign;
    case msg::MISSION_CHARGE: return CommandKind::kCharge;
    case msg::MISSION_CHARACTERIZE: return CommandKind::kCharacterize;
    case msg::MISSION_RECHARGE: return CommandKind::kRecharge;
    case msg::MISSION_ABORT: return CommandKind::kAbort;
    default: return CommandKind::kUnknown;
  }
}

// The ids go onto bounded IDL strings (idl/mission.idl: string<32>): one that does not fit is a
// config error, never cut to the bound.
void check_id_length(const config::Config& cfg, const std::string& key, std::size_t bound) {
  const std::string& v = cfg.get_string(key);
  if (v.empty() || v.size() > bound) {
    throw config::ConfigError(cfg.origin() + ": key '" + key + "' = '" + v + "': expected 1.." +
                              std::to_string(bound) + " characters (" + std::to_string(v.size()) +
                              " given; the IDL bound of MissionStatus." + key + ")");
  }
}

}  // namespace

int run_mission_node(const cli::StandardOptions& options, const config::Config& cfg) {
  using VehicleIdField = std::decay_t<decltype(std::declval<msg::MissionStatus&>().vehicle_id())>;
  using NodeIdField = std::decay_t<decltype(std::declval<msg::MissionStatus&>().node_id())>;
  check_id_length(cfg, "vehicle_id", VehicleIdField::max_size);
  check_id_length(cfg, "node_id", NodeIdField::max_size);
  const MissionConfig mcfg = mission_config_from(cfg);
  ModelHooks hooks = make_model_hooks(cfg);
  const std::string vehicle = cfg.get_string("vehicle_id");

  ipt::shutdown::install_handlers();
  dds::Participant participant(options.profiles_path, options.domain_id, "ipt-mission", options.qos_set);
  DdsOutbox outbox(participant, vehicle);
  MissionMachine machine(mcfg, outbox, hooks, [] { return ipt::time::now_ns(); },
                         static_cast<std::uint64_t>(ipt::time::now_ns() / 1000) + 500000000ULL);
  EventQueue events;
  auto now = [] { return ipt::time::monotonic_s(); };
  // The journal: a mission this process's predecessor left running goes on (or ends with the
  // reason) before any command is read.
  const MissionJournal journal(cfg.get_string("state.path"), vehicle);
  if (std::optional<Snapshot> snap = journal.load()) machine.resume(*snap, now());
  machine.set_journal([&journal](const Snapshot& s) {
    try {
      journal.save(s);
    } catch (const std::exception& e) {
      // The mission goes on; only a restart would lose this step.
      spdlog::error("{}", e.what());
    }
  });
  auto mine = [&](const auto& id) { return id.to_string() == vehicle; };

  dds::Reader<msg::MissionCommandPubSubType> commands(
      participant, dds::topics::kMissionCommand, dds::roles::kCommandReader,
      [&](const msg::MissionCommand& c, const dds::SampleContext&) {
        if (!mine(c.vehicle_id())) return;
        Command m{c.command_id(), from_msg(c.kind()), c.node_id().to_string(), c.target_energy_j(),
                  c.distal_min_m(), c.distal_max_m(), c.output_path().to_string()};
        spdlog::info("MissionCommand {} kind {} from '{}'", c.command_id(), static_cast<int>(c.kind()), c.issuer().to_string());
        events.post([&machine, m, now] { machine.on_command(m, now()); });
      });
  dds::Reader<msg::GantryStatePubSubType> gantry(
      participant, dds::topics::kGantryState, dds::roles::kStateReader,
      [&](const msg::GantryState& g, const dds::SampleContext&) {
        if (!mine(g.vehicle_id())) return;
        GantryObservation o{dds::from_msg(g.phase()), {g.pose().x_m(), g.pose().y_m()}, g.command_id(),
                            dds::from_msg(g.command_result()), g.fault_code(), g.fault_text().to_string(),
                            {g.workspace_max().x_m(), g.workspace_max().y_m()}, g.ready(),
                            g.meta().incarnation_ns()};
        events.post([&machine, o, now] { machine.on_gantry_state(o, now()); });
      });
  dds::Reader<msg::AlignmentEstimatePubSubType> estimates(
      participant, dds::topics::kAlignmentEstimate, dds::roles::kStateReader,
      [&](const msg::AlignmentEstimate& e, const dds::SampleContext&) {
        if (!mine(e.vehicle_id())) return;
        EstimateObservation o{e.mission_id(), from_msg(e.run_state()), e.moves(), e.readings(),
                              mode_or_best(e), e.mode_mass() > 0.0 ? e.mode_h_m() : e.best_h_m(), e.spread_m(),
                              e.fault_text().to_string()};
        events.post([&machine, o, now] { machine.on_estimate(o, now()); });
      });
  dds::Reader<msg::TransmitterSamplePubSubType> transmitter(
      participant, dds::topics::kTransmitterSample, dds::roles::kStreamReader,
      [&](const msg::TransmitterSample& t, const dds::SampleContext&) {
        if (!mine(t.vehicle_id())) return;
        TransmitterObservation o{t.input_current_a(), t.input_voltage_v(), t.input_power_w(),
                                 t.inverter_state() == msg::INVERTER_ON, t.meta().source_time_ns()};
        events.post([&machine, o, now] { machine.on_transmitter(o, now()); });
      });
  dds::Reader<msg::ReceiverSamplePubSubType> receiver(
      participant, dds::topics::kReceiverSample, dds::roles::kStreamReader,
      [&](const msg::ReceiverSample& r, const dds::SampleContext&) {
        const std::string node = r.node_id().to_string();
        const double v = r.rectified_voltage_v();
        events.post([&machine, node, v, now] { machine.on_receiver(node, v, now()); });
      });
  dds::Reader<msg::MeasurementAnswerPubSubType> answers(
      participant, dds::topics::kMeasurementAnswer, dds::roles::kCommandReader,
      [&](const msg::MeasurementAnswer& a, const dds::SampleContext&) {
        if (!mine(a.vehicle_id())) return;
        AnswerObservation o{a.request_id(), a.kind() == msg::SIGNAL_RECTIFIED_VOLTAGE,
                            a.status() == msg::MEASUREMENT_OK, a.value(), a.error_text().to_string()};
        events.post([&machine, o, now] { machine.on_answer(o, now()); });
      });
  dds::Reader<msg::NodeStatusPubSubType> node_status(
      participant, dds::topics::kNodeStatus, dds::roles::kStateReader,
      [&](const msg::NodeStatus& n, const dds::SampleContext&) {
        const std::string node = n.node_id().to_string();
        const std::uint32_t stored = n.stored_records();
        events.post([&machine, node, stored, now] { machine.on_node_status(node, stored, now()); });
      });
  dds::Reader<msg::NodeDataPubSubType> node_data(
      participant, dds::topics::kNodeData, dds::roles::kFieldLinkReader,
      [&](const msg::NodeData& d, const dds::SampleContext&) {
        const std::string node = d.node_id().to_string();
        const std::uint32_t chunk = d.chunk_id();
        const auto n = static_cast<std::uint32_t>(d.records().size());
        const std::uint32_t last = d.records().empty() ? 0 : d.records().back().record_id();
        events.post([&machine, node, chunk, n, last, now] { machine.on_node_data(node, chunk, n, last, now()); });
      });

  spdlog::info("ipt-mission ready for vehicle {} on domain {} (bridge {})", vehicle, options.domain_id,
               mcfg.bridge ? "configured" : "not configured");
  ipt::service::Watchdog watchdog;
  ipt::service::notify_ready("vehicle " + vehicle);
  while (!ipt::shutdown::requested()) {
    watchdog.kick();
    events.run_for(50ms);
    machine.on_tick(now());
  }
  ipt::service::notify_stopping();
  spdlog::info("ipt-mission stopping");
  return 0;
}

}  // namespace ipt::mission
