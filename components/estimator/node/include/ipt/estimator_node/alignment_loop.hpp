// The measurement protocol of one alignment, as a state machine with no DDS in it.
//
// The ipt-estimator node feeds it what arrives on the topics (AlignmentControl, GantryState,
// MeasurementAnswer, TransmitterSample) and a clock tick; it answers through an Outbox
// (GantryCommand, MeasurementRequest, AlignmentEstimate, ParticleCloud). Tests drive it with
// explicit times and a fake outbox.
//
// States (what they mean physically):
//   kIdle          no run; the gantry is not commanded by the estimator.
//   kWaitSettled   run started; waiting for the gantry to report SETTLED so that the first reading
//                  belongs to a pose (after a HOME when the gantry reported UNKNOWN).
//   kMeasuring     the gantry is settled at `pose`; MeasurementRequest(s) outstanding. A request is
//                  re-sent with the SAME request_id after measurement_timeout_s (the answerer
//                  treats it as a duplicate), at most measurement_tries times, then FAILED.
//   kMoving        a GantryCommand is outstanding. Re-sent with the same command_id until a
//                  GantryState names it (command_ack_timeout_s, command_tries), then waited for
//                  until SETTLED + COMPLETED (move_timeout_s). REFUSED/FAILED/CANCELLED -> FAILED.
//                  With sensing on the move, transmitter samples taken meanwhile are fused, each
//                  stamped with the pose interpolated from GantryState at its source time.
//   kConverged     the stopping rule was met at the gantry's settled pose (terminal).
//   kFailed        gave up; fault_text says why (terminal).
//   kCancelled     ended by ALIGNMENT_CANCEL (terminal).
// Transitions: Idle -START-> WaitSettled -SETTLED-> Measuring -answer-> (Converged | Moving |
// Failed); Moving -SETTLED+COMPLETED-> Measuring; any running state -> Failed on a fault (GANTRY_FAULT,
// refused move, silent actuator or sensor, no convergence within max_moves) or -> Cancelled. A new
// START from any state begins a fresh run (the mission is the authority); a repeated START for the
// running mission is ignored.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ipt/common/gantry.hpp"
#include "ipt/estimator/alignment_session.hpp"

namespace ipt::estimator::node {

enum class LoopState { kIdle, kWaitSettled, kMeasuring, kMoving, kConverged, kFailed, kCancelled };
const char* to_string(LoopState s);

using GantryPhase = gantry::Phase;
using CommandResult = gantry::CommandResult;
using GantryCommandKind = gantry::CommandKind;
enum class AnswerStatus { kOk, kUnavailable, kRejected };

struct ProtocolConfig {
  double measurement_window_s{0.5};    // averaging window asked of the sensor
  double measurement_timeout_s{2.0};   // per try, on top of the window
  int measurement_tries{3};
  double command_ack_timeout_s{1.0};   // until a GantryState names our command_id
  int command_tries{3};
  double move_timeout_s{90.0};         // acknowledged move until SETTLED + COMPLETED
  double gantry_silent_s{6.0};         // no GantryState at all for this long -> FAILED
  double settle_timeout_s{20.0};       // waiting for the first SETTLED (incl. homing)
  bool home_if_unknown{true};          // GANTRY_UNKNOWN at start -> send GANTRY_HOME first
  double speed_m_s{0.0};               // requested feed speed, 0 = actuator's default
  double heartbeat_s{1.0};             // AlignmentEstimate re-published at least this often
  int cloud_points{300};               // ParticleCloud size, 0 = no clouds
  double on_move_max_gap_s{0.5};       // GantryState poses further apart cannot stamp a sample
  // A mission's single h with a planes/continuous filter: prior h +- this (inside the model's
  // range); 0 = the 2D filter at that h.
  double known_distal_uncertainty_m{0.0};
  // A declared alignment must agree with the model: the reading at the final pose, above the
  // model's far-field floor, must be at least this share of what the model expects there at the
  // estimated h. Below it the belief is wrong (model or receiver mismatch, a sensor reading the
  // wrong pose) and the run FAILS instead of charging off the coil. 0 = no check.
  double converge_min_fraction{0.5};
  // Signals requested at each settled pose (from SessionConfig::signal).
  bool request_current{true};
  bool request_voltage{false};
};

// Whether a reading taken at `r_m` from the estimated receiver agrees with a declared alignment:
// above the model's far-field floor (its value at 1 m) it must reach `min_fraction` of what the
// model expects there at `distal_m`. Empty when it does (or the check is off), else why not.
std::string alignment_inconsistency(const model::SignalModel& model, model::SignalKind kind, double measured,
                                    double r_m, double distal_m, double min_fraction);

struct StartRequest {
  std::uint64_t mission_id{0};
  std::string node_id;
  double distal_min_m{0.0};  // 0,0 = configured default; equal = known h
  double distal_max_m{0.0};
  std::uint64_t seed{0};
};

struct GantryObservation {
  GantryPhase phase{GantryPhase::kUnknown};
  Pose2 pose;
  std::uint64_t command_id{0};
  CommandResult result{CommandResult::kNone};
  std::int64_t fault_code{0};
  std::string fault_text;
  std::int64_t source_time_ns{0};
  bool ready{true};  // the actuator's bring-up is over: it accepts commands
  std::int64_t incarnation_ns{0};  // the actuator process's start: a new value is a restarted actuator
};

struct AnswerObservation {
  std::uint64_t request_id{0};
  bool voltage{false};  // kind SIGNAL_RECTIFIED_VOLTAGE
  AnswerStatus status{AnswerStatus::kOk};
  double value{0.0};
  double stddev{0.0};
  std::uint32_t sample_count{0};
  std::string error_text;
};

struct EstimateReport {
  std::uint64_t mission_id{0};
  std::uint32_t iteration{0};
  std::uint32_t moves{0};
  std::uint32_t readings{0};
  Estimate estimate;
  bool converged{false};
  Pose2 next_pose;
  std::string planner;
  LoopState state{LoopState::kIdle};
  std::string fault_text;
};

struct CloudReport {
  std::uint64_t mission_id{0};
  std::uint32_t iteration{0};
  Pose2 gantry_pose;
  std::vector<CloudPoint> points;
};

class Outbox {
 public:
  virtual ~Outbox() = default;
  // `via`: a bent MOVE_TO's points before target (empty: straight).
  virtual void gantry_command(std::uint64_t command_id, GantryCommandKind kind, const Pose2& target,
                              const std::vector<Pose2>& via, double speed_m_s) = 0;
  virtual void measurement_request(std::uint64_t request_id, bool voltage, const std::string& node_id,
                                   const Pose2& pose, double window_s,
                                   std::uint64_t gantry_command_id) = 0;
  virtual void estimate(const EstimateReport& report) = 0;
  virtual void cloud(const CloudReport& report) = 0;
};

class AlignmentLoop {
 public:
  // `first_id`: command and request ids start here and increase; pass something unique across
  // restarts (the node uses the start time in microseconds) so an actuator never sees a reused id.
  AlignmentLoop(std::shared_ptr<const model::SignalModel> model, SessionConfig session,
                ProtocolConfig protocol, Outbox& outbox, std::uint64_t first_id);

  // `now_s` is a monotonic clock in seconds; every timeout is measured on it.
  void on_start(const StartRequest& start, double now_s);
  void on_cancel(std::uint64_t mission_id, double now_s);
  void on_gantry_state(const GantryObservation& state, double now_s);
  void on_answer(const AnswerObservation& answer, double now_s);
  // One transmitter sample from the stream (sensing on the move).
  void on_transmitter_sample(double input_current_a, std::int64_t source_time_ns, double now_s);
  void on_tick(double now_s);

  LoopState state() const { return state_; }
  bool running() const;
  const std::string& fault_text() const { return fault_text_; }
  std::uint64_t mission_id() const { return mission_id_; }
  const AlignmentSession& session() const { return session_; }

 private:
  struct Pending {
    std::uint64_t id{0};
    bool voltage{false};
    int tries{0};
    double deadline_s{0.0};
    std::optional<double> value;
  };
  struct PoseStamp {
    std::int64_t t_ns;
    Pose2 pose;
  };

  void fail(const std::string& why, double now_s);
  void begin_measurement(const Pose2& pose, std::uint64_t gantry_command_id, double now_s);
  void send_request(Pending& p, double now_s);
  void fuse_measurement(double now_s);
  // Empty when the final reading agrees with a declared alignment, else why not.
  std::string inconsistent_alignment(const SignalValues& v) const;
  void send_command(double now_s);
  void command(GantryCommandKind kind, const Pose2& target, double now_s, std::vector<Pose2> via = {});
  void publish(double now_s);
  void publish_cloud();
  void fuse_on_move_samples();
  std::optional<Pose2> pose_at(std::int64_t t_ns) const;

  AlignmentSession session_;
  SessionConfig base_config_;
  ProtocolConfig protocol_;
  Outbox& out_;
  std::uint64_t next_id_;

  LoopState state_{LoopState::kIdle};
  std::string fault_text_;
  std::uint64_t mission_id_{0};
  std::string node_id_;
  std::uint32_t iteration_{0};
  std::string last_reason_;

  // Gantry as last seen.
  std::optional<GantryObservation> gantry_;
  double gantry_seen_s_{-1.0};
  double run_started_s_{0.0};
  double settle_deadline_s_{0.0};

  // Outstanding measurement.
  Pose2 measure_pose_;
  std::uint64_t measure_command_id_{0};
  std::vector<Pending> pending_;

  // Outstanding command.
  std::uint64_t command_id_{0};
  GantryCommandKind command_kind_{GantryCommandKind::kMoveTo};
  Pose2 command_target_;
  std::vector<Pose2> command_via_;
  int command_tries_{0};
  bool command_acked_{false};
  double command_deadline_s_{0.0};
  std::int64_t move_started_ns_{0};

  Pose2 next_pose_;
  double last_publish_s_{-1e9};

  // Sensing on the move.
  std::deque<PoseStamp> history_;
  std::deque<std::pair<std::int64_t, double>> on_move_buffer_;
};

}  // namespace ipt::estimator::node
