// The recharge mission as a state machine with no DDS in it (ipt-mission wires it to the topics;
// tests drive it with explicit times and a fake outbox).
//
// Phases (MissionStatus.phase; what each means physically):
//   IDLE            nothing runs; the mission commands neither gantry nor estimator.
//   ALIGNING        the estimator owns the gantry: it measures at settled poses and moves to the
//                   next pose until its stopping rule holds. The mission watches every peer.
//   CHARGING        the gantry holds over the estimate; the transmitter drives the receiver and the
//                   delivered energy is integrated: P_out = V_Rout^2 / R_out from ReceiverSample
//                   when the node's samples are fresh, else P_out = eta_model(h) * V_in * I_in from
//                   TransmitterSample and the signal model's efficiency at the estimated h.
//   COLLECTING      charged; the node uploads stored soil readings over the field link (NodeData,
//                   acknowledged with NodeDataAck). Skipped with a note when no bridge is configured.
//   CHARACTERIZING  calibration: align, then linear sweeps through the peak (Section 3.1 of the
//                   paper) with a settled reading at each point, fitted into an empirical model.
//   DONE            finished; `result` says what was achieved (terminal until the next command).
//   FAILED          stopped by a fault; `error_text` names the peer and the reason.
//   ABORTED         stopped by MISSION_ABORT; the estimator was cancelled and the gantry stopped.
// Transitions:
//   IDLE|DONE|FAILED|ABORTED --RECHARGE|ALIGN--> ALIGNING --converged--> CHARGING (RECHARGE) | DONE (ALIGN)
//   IDLE|DONE|FAILED|ABORTED --CHARGE--> CHARGING --energy >= target--> COLLECTING --stored 0--> DONE
//                                        (CHARGING --> DONE directly for MISSION_CHARGE)
//   IDLE|DONE|FAILED|ABORTED --CHARACTERIZE--> CHARACTERIZING --fitted--> DONE
//   any running phase --fault--> FAILED; --ABORT--> ABORTED.
// COLLECTING ends DONE only when the node's NodeStatus says 0 stored readings. When no new data
// came for collect_idle_s and the node's latest NodeStatus (received after the last new chunk)
// still counts N > 0, or no NodeStatus came since the data stopped (node or bridge frozen), the
// phase goes on waiting until collect_timeout_s, then FAILED "collect incomplete: N readings still
// on node X after M arrived" (result and error_text carry the counts; records_collected is M).
// Faults: actuator silent (no GantryState for faults.actuator_silent_s), gantry FAULT (GRBL alarm),
// a move REFUSED/FAILED, sensor silent (no TransmitterSample for faults.sensor_silent_s),
// estimator FAILED or silent, peers never seen at start, phase timeouts.
// A command_id seen before is a duplicate and ignored; a new mission while one runs is refused
// (logged) except ABORT. A command out of its bounds (ipt/mission/command_check.hpp: energy NaN,
// negative or above the maximum, a bad h prior, an unknown kind) is refused: when idle it ends
// FAILED at once (result "rejected", error_text naming the field, the value and the bound), while
// a mission runs it is logged and the running mission goes on.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ipt/common/gantry.hpp"

namespace ipt::mission {

enum class Phase { kIdle, kAligning, kCharging, kCollecting, kCharacterizing, kDone, kFailed, kAborted };
const char* to_string(Phase p);
bool is_final(Phase p);

// kUnknown: a MissionCommandKind this build does not know (refused, never run as a recharge).
enum class CommandKind { kRecharge, kAlign, kCharge, kCharacterize, kAbort, kUnknown };
using GantryPhase = gantry::Phase;
using CommandResult = gantry::CommandResult;
enum class RunState { kIdle, kRunning, kConverged, kFailed, kCancelled };

struct Pose {
  double x_m{0.0};
  double y_m{0.0};
};

struct MissionConfig {
  std::string node_id{"node-1"};
  double target_energy_j{30.0};
  double distal_min_m{0.0};  // default prior handed to the estimator (0,0 = estimator's own)
  double distal_max_m{0.0};
  std::uint64_t seed{1};     // estimator seed of the first mission; mission k uses seed + k
  double status_period_s{1.0};
  // Faults.
  double startup_wait_s{10.0};
  double actuator_silent_s{6.0};
  double sensor_silent_s{6.0};
  double estimator_silent_s{8.0};
  double control_retry_s{2.0};
  // Phases.
  double aligning_timeout_s{600.0};
  double load_ohm{200.0};
  double receiver_stale_s{1.0};
  // A node that reports more slowly than receiver_stale_s (a LoRa node every 10 s): a sample
  // taken while charging stays the power reading for 1.5 of its report periods, up to this.
  double receiver_stale_max_s{30.0};
  double max_sample_gap_s{0.5};
  double charging_timeout_s{600.0};
  double assumed_efficiency{0.408};  // used only when no model efficiency is available
  double default_distal_m{0.1975};   // h for the model efficiency when no estimate has one
  bool bridge{false};
  double collect_timeout_s{60.0};
  double collect_idle_s{5.0};
  // Characterisation.
  double sweep_half_length_m{0.30};
  double sweep_step_m{0.01};
  int sweep_repeats{3};
  std::string sweep_axis{"x"};
  double sweep_window_s{0.3};
  double sweep_distal_m{0.1975};     // the rig's distal separation (in sim: the sensor's plant.distal_m)
  std::string characterize_output{"empirical_characterized.yaml"};
  std::string characterize_data{""};  // CSV accumulating sweeps across runs at different h; "" = none
  double command_ack_timeout_s{1.0};
  int command_tries{3};
  double move_timeout_s{90.0};
  double measurement_timeout_s{2.0};
  int measurement_tries{3};
};

struct Command {
  std::uint64_t command_id{0};
  CommandKind kind{CommandKind::kRecharge};
  std::string node_id;
  double target_energy_j{0.0};
  double distal_min_m{0.0};
  double distal_max_m{0.0};
  std::string output_path;
};

struct GantryObservation {
  GantryPhase phase{GantryPhase::kUnknown};
  Pose pose;
  std::uint64_t command_id{0};
  CommandResult result{CommandResult::kNone};
  std::int64_t fault_code{0};
  std::string fault_text;
  Pose workspace_max{0.8, 0.8};  // soft limits the actuator reports
  bool ready{true};              // the actuator's bring-up is over: it accepts commands
  std::int64_t incarnation_ns{0};  // the actuator process's start: a new value is a restarted actuator
};

struct EstimateObservation {
  std::uint64_t mission_id{0};
  RunState run_state{RunState::kIdle};
  std::uint32_t moves{0};
  std::uint32_t readings{0};
  Pose estimate;              // the estimator's posterior mode (the estimate to act on)
  double estimate_h_m{0.0};
  double spread_m{0.0};
  std::string fault_text;
};

struct TransmitterObservation {
  double input_current_a{0.0};
  double input_voltage_v{0.0};
  double input_power_w{0.0};
  bool inverter_on{true};
  std::int64_t source_time_ns{0};
};

struct AnswerObservation {
  std::uint64_t request_id{0};
  bool voltage{false};
  bool ok{false};
  double value{0.0};
  std::string error_text;
};

struct Status {
  std::uint64_t mission_id{0};
  std::uint64_t command_id{0};
  std::string node_id;
  Phase phase{Phase::kIdle};
  std::uint32_t moves{0};
  std::uint32_t readings{0};
  Pose estimate;
  double estimate_h_m{0.0};
  double estimate_spread_m{0.0};
  Pose gantry_pose;
  double energy_delivered_j{0.0};
  double target_energy_j{0.0};
  double received_power_w{0.0};
  double efficiency{0.0};
  std::uint32_t records_collected{0};
  std::int64_t started_ns{0};
  std::int64_t ended_ns{0};
  double duration_s{0.0};
  double path_m{0.0};
  std::string result;
  std::string error_text;
};

class Outbox {
 public:
  virtual ~Outbox() = default;
  virtual bool estimator_reachable() = 0;  // the AlignmentControl writer has matched a reader
  virtual void alignment_start(std::uint64_t mission_id, const std::string& node_id, double distal_min_m,
                               double distal_max_m, std::uint64_t seed) = 0;
  virtual void alignment_cancel(std::uint64_t mission_id) = 0;
  virtual void gantry_move(std::uint64_t command_id, const Pose& target) = 0;
  virtual void gantry_stop(std::uint64_t command_id) = 0;
  virtual void measurement_request(std::uint64_t request_id, bool voltage, const std::string& node_id,
                                   const Pose& pose, double window_s, std::uint64_t gantry_command_id) = 0;
  virtual void node_data_ack(const std::string& node_id, std::uint32_t chunk_id, std::uint32_t last_record_id) = 0;
  virtual void status(const Status& status) = 0;
};

// One characterisation sample (lateral offset from the peak along the sweep line).
struct SweepPoint {
  double distal_m{0.0};
  double lateral_m{0.0};
  double input_current_a{0.0};
  double rectified_voltage_v{0.0};  // 0 when no bridge: V_Rout is only measured underground
  int repeat{0};
};

// Hooks into the physics library, injected so this machine stays testable without it.
// What survives a restart of ipt-mission (ipt/mission/mission_journal.hpp writes it to disk on
// every change that matters: phase, energy per joule, collected chunks, moves).
struct Snapshot {
  Status status;
  CommandKind kind{CommandKind::kRecharge};
  double distal_min_m{0.0};
  double distal_max_m{0.0};
  std::vector<std::uint32_t> chunks_seen;  // this mission's node data chunks already counted
};

struct ModelHooks {
  // End-to-end efficiency P_out / P_in the model predicts at perfect alignment and distal h.
  std::function<std::optional<double>(double distal_m)> efficiency_at;
  // Fits and writes the model; returns a one-line summary or throws with the reason.
  std::function<std::string(const std::vector<SweepPoint>& points, const std::string& output_path,
                            const std::string& data_path)> fit_and_save;
};

class MissionMachine {
 public:
  MissionMachine(MissionConfig config, Outbox& outbox, ModelHooks hooks,
                 std::function<std::int64_t()> wall_ns, std::uint64_t first_id);

  void on_command(const Command& c, double now_s);
  void on_gantry_state(const GantryObservation& g, double now_s);
  void on_estimate(const EstimateObservation& e, double now_s);
  void on_transmitter(const TransmitterObservation& t, double now_s);
  void on_receiver(const std::string& node_id, double rectified_voltage_v, double now_s);
  void on_answer(const AnswerObservation& a, double now_s);
  void on_node_status(const std::string& node_id, std::uint32_t stored_records, double now_s);
  void on_node_data(const std::string& node_id, std::uint32_t chunk_id, std::uint32_t records,
                    std::uint32_t last_record_id, double now_s);
  void on_tick(double now_s);

  const Status& status() const { return status_; }
  Phase phase() const { return status_.phase; }

  // Restart of ipt-mission: `s` is the journal of the previous process. A running mission goes on
  // under its own id: ALIGNING re-sends START (the estimator ignores it while it still runs that
  // mission, else re-aligns from where the gantry stands), CHARGING keeps the energy delivered so
  // far, COLLECTING collects again (chunks already counted stay counted); CHARACTERIZING cannot be
  // resumed and ends FAILED "mission process restarted in CHARACTERIZING". A final mission is
  // shown again as it ended. MissionStatus goes out at once.
  void resume(const Snapshot& s, double now_s);
  Snapshot snapshot() const;
  // Called with the snapshot whenever a persisted field changed (at most once per publish).
  void set_journal(std::function<void(const Snapshot&)> journal) { journal_ = std::move(journal); }

 private:
  enum class Step { kNone, kWaitPeers, kWaitAligned, kSweepMove, kSweepMeasure, kRealign };

  void begin(const Command& c, Phase phase, double now_s);
  void reject(const Command& c, const std::string& why, double now_s);
  void finish(Phase phase, const std::string& result, const std::string& error, double now_s);
  void fail(const std::string& why, double now_s) { finish(Phase::kFailed, "failed", why, now_s); }
  void publish(double now_s);
  void changed() { dirty_ = true; }
  void start_alignment(double now_s);
  void start_charging(double now_s);
  void after_charging(double now_s);
  void check_peers(double now_s);
  void plan_sweep();
  void next_sweep_point(double now_s);
  void send_move(double now_s);
  void on_actuator_restart(double now_s);
  void send_request(double now_s);
  void complete_sweep(double now_s);
  bool running() const;

  MissionConfig cfg_;
  std::function<void(const Snapshot&)> journal_;
  std::string journaled_;  // key of the last journaled snapshot
  double resumed_s_{-1e18};       // when this process resumed a journaled mission
  bool resume_baseline_{false};   // take the next GantryState's command as the baseline
  Outbox& out_;
  ModelHooks hooks_;
  std::function<std::int64_t()> wall_ns_;
  std::uint64_t next_id_;
  std::uint64_t missions_started_{0};
  std::vector<std::uint64_t> seen_commands_;

  Status status_;
  CommandKind kind_{CommandKind::kRecharge};
  Step step_{Step::kNone};
  double started_s_{0.0};
  double phase_started_s_{0.0};
  bool dirty_{false};
  double last_publish_s_{-1e9};
  double distal_min_m_{0.0}, distal_max_m_{0.0};

  // Peers.
  std::optional<GantryObservation> gantry_;
  double gantry_seen_s_{-1.0};
  std::uint64_t baseline_command_id_{0};
  std::optional<Pose> last_pose_;
  double estimator_seen_s_{-1.0};
  double control_sent_s_{-1.0};
  bool estimator_ack_{false};
  double sensor_seen_s_{-1.0};
  std::optional<TransmitterObservation> last_tx_;
  double receiver_v_{0.0};
  double receiver_seen_s_{-1.0};
  double receiver_period_s_{0.0};  // between this node's last two ReceiverSamples (0: unknown)

  // Charging.
  double model_efficiency_{0.0};
  std::string power_source_;
  // Where charging stands (the gantry's settled pose when it began): a restarted actuator may have
  // moved the gantry (GRBL homes after its reboot), so the mission moves it back here (Step
  // kRealign) and counts no energy until it has SETTLED here again.
  std::optional<Pose> charge_pose_;
  double realign_since_s_{0.0};

  // Collecting. DONE needs the node's own word: a NodeStatus with stored_records 0. A quiet link
  // (collect_idle_s without new data) is no proof: the node or the bridge may be frozen.
  std::optional<std::uint32_t> stored_records_;  // the latest NodeStatus of this mission's node
  double node_heard_s_{-1.0};                    // latest NodeStatus or NodeData
  double status_heard_s_{-1.0};                  // latest NodeStatus
  double data_heard_s_{-1.0};                    // latest new (not duplicate) NodeData chunk
  bool idle_noted_{false};                       // the idle-but-not-empty warning was logged
  std::vector<std::uint32_t> chunks_seen_;
  void fail_collect(double now_s);

  // Characterisation.
  Pose peak_;
  std::vector<std::pair<Pose, double>> sweep_plan_;  // pose, signed lateral offset
  std::vector<int> sweep_repeat_;
  std::size_t sweep_index_{0};
  std::vector<SweepPoint> sweep_points_;
  Pose move_target_;  // of command_id_ (a sweep point, or the charging pose)
  std::uint64_t command_id_{0};
  int command_tries_{0};
  bool command_acked_{false};
  double command_deadline_s_{0.0};
  std::uint64_t request_id_{0};
  int request_tries_{0};
  double request_deadline_s_{0.0};
  std::size_t skipped_points_{0};
};

}  // namespace ipt::mission
