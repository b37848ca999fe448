#include "ipt/mission/mission_machine.hpp"

#include "ipt/mission/command_check.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace ipt::mission {

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kIdle: return "IDLE";
    case Phase::kAligning: return "ALIGNING";
    case Phase::kCharging: return "CHARGING";
    case Phase::kCollecting: return "COLLECTING";
    case Phase::kCharacterizing: return "CHARACTERIZING";
    case Phase::kDone: return "DONE";
    case Phase::kFailed: return "FAILED";
    case Phase::kAborted: return "ABORTED";
  }
  return "?";
}

bool is_final(Phase p) { return p == Phase::kDone || p == Phase::kFailed || p == Phase::kAborted; }

namespace {
std::string fmt_s(double s) { return std::to_string(static_cast<int>(std::lround(s))) + " s"; }
}  // namespace

MissionMachine::MissionMachine(MissionConfig config, Outbox& outbox, ModelHooks hooks,
                               std::function<std::int64_t()> wall_ns, std::uint64_t first_id)
    : cfg_(std::move(config)), out_(outbox), hooks_(std::move(hooks)), wall_ns_(std::move(wall_ns)), next_id_(first_id) {
  status_.node_id = cfg_.node_id;
  dirty_ = true;
}

bool MissionMachine::running() const {
  return status_.phase != Phase::kIdle && !is_final(status_.phase);
}

void MissionMachine::on_command(const Command& c, double now_s) {
  if (std::find(seen_commands_.begin(), seen_commands_.end(), c.command_id) != seen_commands_.end()) return;
  seen_commands_.push_back(c.command_id);
  if (seen_commands_.size() > 256) seen_commands_.erase(seen_commands_.begin());
  if (c.kind == CommandKind::kAbort) {
    if (!running()) {
      spdlog::info("ABORT {} ignored: no mission running", c.command_id);
      return;
    }
    out_.alignment_cancel(status_.mission_id);
    out_.gantry_stop(next_id_++);
    finish(Phase::kAborted, "aborted", "", now_s);
    return;
  }
  if (const std::string why = command_error(c); !why.empty()) {
    if (running()) {
      spdlog::error("command {} refused ({}); mission {} goes on", c.command_id, why, status_.mission_id);
      return;
    }
    reject(c, why, now_s);
    return;
  }
  if (running()) {
    spdlog::warn("command {} refused: mission {} is {}", c.command_id, status_.mission_id, to_string(status_.phase));
    return;
  }
  switch (c.kind) {
    case CommandKind::kRecharge:
    case CommandKind::kAlign:
      begin(c, Phase::kAligning, now_s);
      step_ = Step::kWaitPeers;
      check_peers(now_s);
      break;
    case CommandKind::kCharge:
      begin(c, Phase::kCharging, now_s);
      start_charging(now_s);
      break;
    case CommandKind::kCharacterize:
      begin(c, Phase::kCharacterizing, now_s);
      if (!c.output_path.empty()) cfg_.characterize_output = c.output_path;
      step_ = Step::kWaitPeers;
      check_peers(now_s);
      break;
    case CommandKind::kAbort:
    case CommandKind::kUnknown:
      break;
  }
  publish(now_s);
}

void MissionMachine::reject(const Command& c, const std::string& why, double now_s) {
  // A mission that ends where it starts: the operator sees which field was wrong under the
  // command's own id, and nothing was sent to the gantry, estimator or sensor.
  Status s;
  s.mission_id = static_cast<std::uint64_t>(wall_ns_());
  s.command_id = c.command_id;
  s.node_id = c.node_id.empty() ? cfg_.node_id : c.node_id;
  s.phase = Phase::kFailed;
  s.started_ns = s.ended_ns = static_cast<std::int64_t>(s.mission_id);
  s.gantry_pose = status_.gantry_pose;
  s.result = "rejected";
  s.error_text = ("command refused: " + why).substr(0, 255);
  status_ = s;
  step_ = Step::kNone;
  started_s_ = phase_started_s_ = now_s;
  spdlog::error("command {} refused: {}", c.command_id, why);
  changed();
  publish(now_s);
}

void MissionMachine::begin(const Command& c, Phase phase, double now_s) {
  kind_ = c.kind;
  Status s;
  s.mission_id = static_cast<std::uint64_t>(wall_ns_());
  s.command_id = c.command_id;
  s.node_id = c.node_id.empty() ? cfg_.node_id : c.node_id;
  s.phase = phase;
  s.target_energy_j = c.target_energy_j > 0 ? c.target_energy_j : cfg_.target_energy_j;
  s.started_ns = static_cast<std::int64_t>(s.mission_id);
  s.gantry_pose = status_.gantry_pose;
  status_ = s;
  distal_min_m_ = c.distal_min_m > 0 || c.distal_max_m > 0 ? c.distal_min_m : cfg_.distal_min_m;
  distal_max_m_ = c.distal_min_m > 0 || c.distal_max_m > 0 ? c.distal_max_m : cfg_.distal_max_m;
  started_s_ = phase_started_s_ = now_s;
  step_ = Step::kNone;
  estimator_ack_ = false;
  control_sent_s_ = -1.0;
  baseline_command_id_ = gantry_ ? gantry_->command_id : 0;
  last_pose_.reset();
  if (gantry_) last_pose_ = gantry_->pose;
  sweep_points_.clear();
  stored_records_.reset();
  chunks_seen_.clear();
  node_heard_s_ = status_heard_s_ = data_heard_s_ = -1.0;
  idle_noted_ = false;
  ++missions_started_;
  spdlog::info("mission {} ({}) started for node {}: phase {}", status_.mission_id, c.command_id,
               status_.node_id, to_string(phase));
  changed();
}

void MissionMachine::finish(Phase phase, const std::string& result, const std::string& error, double now_s) {
  if (phase == Phase::kFailed) {
    spdlog::error("mission {} FAILED in {}: {}", status_.mission_id, to_string(status_.phase), error);
    if (status_.phase == Phase::kAligning || status_.phase == Phase::kCharacterizing) {
      out_.alignment_cancel(status_.mission_id);
    }
  } else {
    spdlog::info("mission {} {}: {}", status_.mission_id, to_string(phase), result);
  }
  status_.phase = phase;
  status_.result = result.substr(0, 63);
  status_.error_text = error.substr(0, 255);
  status_.ended_ns = wall_ns_();
  status_.duration_s = now_s - started_s_;
  step_ = Step::kNone;
  changed();
  publish(now_s);
}

void MissionMachine::check_peers(double now_s) {
  const bool gantry_ok = gantry_seen_s_ >= 0 && now_s - gantry_seen_s_ <= cfg_.actuator_silent_s;
  const bool estimator_ok = estimator_seen_s_ >= 0 && out_.estimator_reachable();
  // A gantry in FAULT at start may be an actuator still (re)connecting to its controller: it gets
  // the start-up allowance before the mission gives up on it.
  const bool faulted = gantry_ok && gantry_->phase == GantryPhase::kFault;
  // A controller still in its bring-up would refuse the first command: it gets the allowance too.
  // A start-up homing cycle ($H) is not waited for here: the estimator waits for its SETTLED
  // (protocol.settle_timeout_s covers homing).
  const bool starting = gantry_ok && !faulted && !gantry_->ready && gantry_->phase != GantryPhase::kHoming;
  if (gantry_ok && estimator_ok && !faulted && !starting) {
    start_alignment(now_s);
    return;
  }
  if (now_s - phase_started_s_ <= cfg_.startup_wait_s) return;
  if (faulted) {
    fail("gantry in fault at start" +
             (gantry_->fault_code ? " (code " + std::to_string(gantry_->fault_code) + ")" : std::string()) + ": " +
             gantry_->fault_text + " (reset the actuator)",
         now_s);
    return;
  }
  std::string missing;
  if (!gantry_ok) missing = gantry_seen_s_ < 0 ? "actuator never seen (no GantryState)" : "actuator silent (no GantryState)";
  if (starting) missing = "actuator not ready (controller bring-up not finished)";
  if (!estimator_ok) missing += std::string(missing.empty() ? "" : "; ") + "estimator not seen (no AlignmentEstimate)";
  fail(missing + " within " + fmt_s(cfg_.startup_wait_s) + " of the command", now_s);
}

void MissionMachine::start_alignment(double now_s) {
  step_ = Step::kWaitAligned;
  control_sent_s_ = now_s;
  out_.alignment_start(status_.mission_id, status_.node_id, distal_min_m_, distal_max_m_, cfg_.seed + missions_started_ - 1);
  changed();
}

void MissionMachine::start_charging(double now_s) {
  status_.phase = Phase::kCharging;
  phase_started_s_ = now_s;
  charge_pose_.reset();
  if (gantry_) charge_pose_ = gantry_->pose;
  const double h = status_.estimate_h_m > 0 ? status_.estimate_h_m : cfg_.default_distal_m;
  std::optional<double> eta;
  if (hooks_.efficiency_at) eta = hooks_.efficiency_at(h);
  model_efficiency_ = eta && *eta > 0 ? *eta : cfg_.assumed_efficiency;
  power_source_ = eta ? "model" : "assumed";
  spdlog::info("charging to {:.1f} J; without ReceiverSample P_out = {:.3f} ({} efficiency at h = {:.4f} m) * P_in",
               status_.target_energy_j, model_efficiency_, power_source_, h);
  changed();
}

void MissionMachine::after_charging(double now_s) {
  if (kind_ == CommandKind::kCharge) {
    finish(Phase::kDone, "charged", "", now_s);
    return;
  }
  if (!cfg_.bridge) {
    finish(Phase::kDone, "aligned+charged; collect skipped (no bridge)", "", now_s);
    return;
  }
  status_.phase = Phase::kCollecting;
  phase_started_s_ = now_s;
  changed();
}

void MissionMachine::on_gantry_state(const GantryObservation& g, double now_s) {
  const bool restarted = gantry_ && gantry_->incarnation_ns != 0 && g.incarnation_ns != 0 &&
                         g.incarnation_ns != gantry_->incarnation_ns;
  gantry_ = g;
  gantry_seen_s_ = now_s;
  if (restarted) {
    last_pose_.reset();  // the jump to where the new process says it is was no travel
    baseline_command_id_ = g.command_id;  // its last result is not this mission's doing
    if (running() && status_.phase == Phase::kCharging) on_actuator_restart(now_s);
  }
  if (resume_baseline_) {
    baseline_command_id_ = g.command_id;
    resume_baseline_ = false;
  }
  if (!(status_.gantry_pose.x_m == g.pose.x_m && status_.gantry_pose.y_m == g.pose.y_m)) {
    status_.gantry_pose = g.pose;
    if (running()) changed();
  }
  if (!running()) return;
  if (step_ == Step::kWaitPeers) return;  // check_peers judges the gantry before the run starts
  // Only a trusted position adds to the path: while the controller does not know where it is
  // (UNKNOWN, or HOMING: GRBL reports MPos 0 at power-up wherever the gantry stands, and nothing
  // during its homing cycle) or is still starting, its pose says nothing about travel, and a
  // jump from (0, 0) to the first real pose would count as path.
  const bool trusted = g.ready && g.phase != GantryPhase::kUnknown && g.phase != GantryPhase::kHoming;
  if (!trusted) {
    last_pose_.reset();
  } else {
    if (last_pose_) status_.path_m += std::hypot(g.pose.x_m - last_pose_->x_m, g.pose.y_m - last_pose_->y_m);
    last_pose_ = g.pose;
  }
  if (g.phase == GantryPhase::kFault) {
    fail("gantry fault" + (g.fault_code ? " (code " + std::to_string(g.fault_code) + ")" : std::string()) + ": " +
             g.fault_text,
         now_s);
    return;
  }
  if (g.command_id != baseline_command_id_ &&
      (g.result == CommandResult::kRefused || g.result == CommandResult::kFailed)) {
    fail(std::string(g.result == CommandResult::kRefused ? "move refused" : "move failed") + " by the actuator: " +
             g.fault_text,
         now_s);
    return;
  }
  if (status_.phase == Phase::kCharging && !charge_pose_ && step_ != Step::kRealign && trusted &&
      g.phase == GantryPhase::kSettled) {
    charge_pose_ = g.pose;  // charging resumed by a restarted ipt-mission: the gantry stands where it charges
  }
  if (step_ == Step::kRealign) {
    if (command_id_ == 0 && trusted && g.phase == GantryPhase::kSettled) {
      // Bring-up over: move back to where charging stands.
      command_id_ = next_id_++;
      command_tries_ = 0;
      command_acked_ = false;
      send_move(now_s);
    } else if (command_id_ != 0 && g.command_id == command_id_) {
      command_acked_ = true;
      if (g.phase == GantryPhase::kSettled && g.result == CommandResult::kCompleted) {
        spdlog::info("gantry back at the charging pose ({:.4f}, {:.4f}) m after the actuator restart: charging goes on",
                     move_target_.x_m, move_target_.y_m);
        step_ = Step::kNone;
        command_id_ = 0;
        last_tx_.reset();  // no energy for the time spent away
      }
    }
    return;
  }
  if (step_ == Step::kSweepMove && g.command_id == command_id_) {
    command_acked_ = true;
    if (g.phase == GantryPhase::kSettled && g.result == CommandResult::kCompleted) {
      step_ = Step::kSweepMeasure;
      request_id_ = next_id_++;
      request_tries_ = 0;
      send_request(now_s);
    }
  }
}

void MissionMachine::on_estimate(const EstimateObservation& e, double now_s) {
  estimator_seen_s_ = now_s;
  if (running() && step_ == Step::kWaitAligned && estimator_ack_ && e.mission_id != status_.mission_id &&
      e.run_state == RunState::kIdle) {
    // The estimator took this mission, and now reports idle: it restarted and forgot it (its
    // heartbeat alone is no sign that our run goes on). START again; it re-aligns from where the
    // gantry stands.
    spdlog::warn("estimator came back idle (restarted?) while aligning mission {}: re-sending START",
                 status_.mission_id);
    estimator_ack_ = false;
    start_alignment(now_s);
    return;
  }
  if (!running() || e.mission_id != status_.mission_id) return;
  estimator_ack_ = true;
  // After convergence the estimator keeps heartbeating its final counts; sweep readings are ours.
  if (step_ != Step::kWaitAligned) return;
  if (status_.moves != e.moves || status_.readings != e.readings || status_.estimate_spread_m != e.spread_m) changed();
  status_.moves = e.moves;
  status_.readings = e.readings;
  status_.estimate = e.estimate;
  status_.estimate_h_m = e.estimate_h_m;
  status_.estimate_spread_m = e.spread_m;
  if (e.run_state == RunState::kFailed) {
    fail("estimator: " + e.fault_text, now_s);
  } else if (e.run_state == RunState::kCancelled) {
    fail("estimator run cancelled by someone else", now_s);
  } else if (e.run_state == RunState::kConverged) {
    spdlog::info("aligned after {} moves, {} readings: ({:.4f}, {:.4f}) h {:.4f} m, spread {:.4f} m", e.moves,
                 e.readings, e.estimate.x_m, e.estimate.y_m, e.estimate_h_m, e.spread_m);
    if (status_.phase == Phase::kCharacterizing) {
      peak_ = e.estimate;
      plan_sweep();
      next_sweep_point(now_s);
    } else if (kind_ == CommandKind::kAlign) {
      finish(Phase::kDone, "aligned", "", now_s);
    } else {
      step_ = Step::kNone;
      start_charging(now_s);
    }
  }
}

void MissionMachine::on_transmitter(const TransmitterObservation& t, double now_s) {
  sensor_seen_s_ = now_s;
  const std::optional<TransmitterObservation> prev = last_tx_;
  last_tx_ = t;
  if (status_.phase != Phase::kCharging) return;
  if (step_ == Step::kRealign) {
    last_tx_.reset();  // the gantry is away from the charging pose: nothing counts
    return;
  }
  // The node's measured voltage whenever it is fresh for the node's own report period: a LoRa
  // node reports every few seconds, far beyond receiver_stale_s, and its reading, taken while
  // this charge runs (the gantry stands still, the inverter is on), holds until the next report.
  const double receiver_age_s = now_s - receiver_seen_s_;
  const bool receiver_fresh =
      receiver_seen_s_ >= 0 &&
      (receiver_age_s <= cfg_.receiver_stale_s ||
       (receiver_seen_s_ >= phase_started_s_ && receiver_period_s_ > 0 &&
        receiver_age_s <= std::min(1.5 * receiver_period_s_, cfg_.receiver_stale_max_s)));
  const double p_in = t.input_power_w > 0 ? t.input_power_w : t.input_voltage_v * t.input_current_a;
  const double p_out = !t.inverter_on ? 0.0
                       : receiver_fresh ? receiver_v_ * receiver_v_ / cfg_.load_ohm
                                        : model_efficiency_ * p_in;
  status_.received_power_w = p_out;
  status_.efficiency = p_in > 0 ? std::clamp(p_out / p_in, 0.0, 1.0) : 0.0;
  if (prev) {
    // Trapezoid over consecutive samples; a gap (lost samples) is not bridged by extrapolation.
    const double dt = static_cast<double>(t.source_time_ns - prev->source_time_ns) * 1e-9;
    if (dt > 0 && dt <= cfg_.max_sample_gap_s) status_.energy_delivered_j += p_out * dt;
  }
  changed();
  if (status_.energy_delivered_j >= status_.target_energy_j) {
    spdlog::info("target energy reached: {:.2f} J of {:.2f} J, efficiency {:.3f}", status_.energy_delivered_j,
                 status_.target_energy_j, status_.efficiency);
    after_charging(now_s);
  }
}

void MissionMachine::on_receiver(const std::string& node_id, double v, double now_s) {
  if (node_id != (running() ? status_.node_id : cfg_.node_id)) return;
  receiver_v_ = v;
  // The report period, from consecutive samples; a gap beyond receiver_stale_max_s (the node was
  // away, or the previous sample belongs to an earlier visit) says nothing about it.
  const double gap_s = receiver_seen_s_ >= 0 ? now_s - receiver_seen_s_ : 0.0;
  receiver_period_s_ = gap_s > 0 && gap_s <= cfg_.receiver_stale_max_s ? gap_s : 0.0;
  receiver_seen_s_ = now_s;
}

void MissionMachine::on_node_status(const std::string& node_id, std::uint32_t stored, double now_s) {
  if (!running() || node_id != status_.node_id) return;
  stored_records_ = stored;
  node_heard_s_ = status_heard_s_ = now_s;
  if (status_.phase == Phase::kCollecting && stored == 0) {
    finish(Phase::kDone, "aligned+charged+collected", "", now_s);
  }
}

void MissionMachine::on_node_data(const std::string& node_id, std::uint32_t chunk_id, std::uint32_t records,
                                  std::uint32_t last_record_id, double now_s) {
  // A powered node uploads as soon as the transmitter's field reaches it, which is often during
  // alignment or charging: every chunk of this mission's node counts, whatever the phase.
  if (!running() || node_id != status_.node_id) return;
  node_heard_s_ = now_s;
  out_.node_data_ack(node_id, chunk_id, last_record_id);  // re-acked on duplicates: acks are idempotent
  if (std::find(chunks_seen_.begin(), chunks_seen_.end(), chunk_id) != chunks_seen_.end()) return;
  chunks_seen_.push_back(chunk_id);
  data_heard_s_ = now_s;
  status_.records_collected += records;
  changed();
}

void MissionMachine::on_answer(const AnswerObservation& a, double now_s) {
  if (step_ != Step::kSweepMeasure || a.request_id != request_id_) return;
  if (!a.ok) {
    if (request_tries_ >= cfg_.measurement_tries) {
      fail("sensor: " + a.error_text, now_s);
    }
    return;  // retried on timeout
  }
  const auto& [pose, lateral] = sweep_plan_[sweep_index_];
  SweepPoint p;
  p.distal_m = cfg_.sweep_distal_m;
  p.lateral_m = std::fabs(lateral);
  p.input_current_a = a.value;
  p.rectified_voltage_v = cfg_.bridge && receiver_seen_s_ >= 0 ? receiver_v_ : 0.0;
  p.repeat = sweep_repeat_[sweep_index_];
  sweep_points_.push_back(p);
  status_.readings += 1;
  changed();
  ++sweep_index_;
  next_sweep_point(now_s);
}

void MissionMachine::plan_sweep() {
  sweep_plan_.clear();
  sweep_repeat_.clear();
  skipped_points_ = 0;
  const int n = static_cast<int>(std::floor(cfg_.sweep_half_length_m / cfg_.sweep_step_m + 1e-9));
  for (int rep = 0; rep < cfg_.sweep_repeats; ++rep) {
    for (int k = -n; k <= n; ++k) {
      // Alternate directions so consecutive repeats do not fly back across the workspace.
      const int j = rep % 2 == 0 ? k : -k;
      const double off = j * cfg_.sweep_step_m;
      Pose p = peak_;
      (cfg_.sweep_axis == "y" ? p.y_m : p.x_m) += off;
      const Pose lim = gantry_ ? gantry_->workspace_max : Pose{0.8, 0.8};
      if (p.x_m < 0 || p.y_m < 0 || p.x_m > lim.x_m || p.y_m > lim.y_m) {
        ++skipped_points_;
        continue;
      }
      sweep_plan_.emplace_back(p, off);
      sweep_repeat_.push_back(rep);
    }
  }
  sweep_index_ = 0;
  spdlog::info("characterisation: peak ({:.4f}, {:.4f}) m, {} sweep points along {} ({} off the workspace skipped)",
               peak_.x_m, peak_.y_m, sweep_plan_.size(), cfg_.sweep_axis, skipped_points_);
}

void MissionMachine::next_sweep_point(double now_s) {
  if (sweep_index_ >= sweep_plan_.size()) {
    complete_sweep(now_s);
    return;
  }
  step_ = Step::kSweepMove;
  command_id_ = next_id_++;
  command_tries_ = 0;
  command_acked_ = false;
  send_move(now_s);
}

void MissionMachine::send_move(double now_s) {
  ++command_tries_;
  command_deadline_s_ = now_s + cfg_.command_ack_timeout_s;
  if (step_ == Step::kSweepMove) move_target_ = sweep_plan_[sweep_index_].first;
  out_.gantry_move(command_id_, move_target_);
}

// The actuator came back as a new process while charging: whatever it was told is forgotten and
// the gantry may stand elsewhere. Charging pauses (no energy counted) until it is back.
void MissionMachine::on_actuator_restart(double now_s) {
  if (!charge_pose_) {
    fail("actuator restarted while charging, and the charging pose is unknown", now_s);
    return;
  }
  spdlog::warn("actuator restarted while charging mission {}: pausing the charge, moving the gantry back to ({:.4f}, {:.4f}) m",
               status_.mission_id, charge_pose_->x_m, charge_pose_->y_m);
  step_ = Step::kRealign;
  move_target_ = *charge_pose_;
  command_id_ = 0;  // sent once the restarted actuator is ready
  command_acked_ = false;
  realign_since_s_ = now_s;
  changed();
}

void MissionMachine::send_request(double now_s) {
  ++request_tries_;
  request_deadline_s_ = now_s + cfg_.sweep_window_s + cfg_.measurement_timeout_s;
  out_.measurement_request(request_id_, false, status_.node_id, sweep_plan_[sweep_index_].first, cfg_.sweep_window_s,
                           command_id_);
}

void MissionMachine::complete_sweep(double now_s) {
  if (!hooks_.fit_and_save) {
    fail("characterisation: no model fitting available in this build", now_s);
    return;
  }
  try {
    const std::string summary = hooks_.fit_and_save(sweep_points_, cfg_.characterize_output, cfg_.characterize_data);
    spdlog::info("characterisation: {}", summary);
    finish(Phase::kDone, "characterized " + std::to_string(sweep_points_.size()) + " points", "", now_s);
  } catch (const std::exception& e) {
    fail(std::string("characterisation fit: ") + e.what(), now_s);
  }
}

void MissionMachine::on_tick(double now_s) {
  if (running()) {
    status_.duration_s = now_s - started_s_;
    const bool need_gantry = step_ != Step::kWaitPeers && status_.phase != Phase::kCollecting;
    if (need_gantry && gantry_seen_s_ >= 0 && now_s - gantry_seen_s_ > cfg_.actuator_silent_s) {
      fail("actuator silent: no GantryState for " + fmt_s(now_s - gantry_seen_s_), now_s);
      return;
    }
    const bool need_sensor = status_.phase == Phase::kCharging || step_ == Step::kWaitAligned || step_ == Step::kSweepMeasure;
    // Before the first sample of this mission (or since this process resumed it) the sensor gets
    // the start-up allowance.
    const double begun_s = std::max(started_s_, resumed_s_);
    const bool sensor_fresh_start = sensor_seen_s_ < begun_s;
    const double sensor_ref = sensor_fresh_start ? begun_s : sensor_seen_s_;
    const double sensor_limit = sensor_fresh_start ? cfg_.startup_wait_s : cfg_.sensor_silent_s;
    if (need_sensor && now_s - sensor_ref > sensor_limit) {
      fail("sensor silent: no TransmitterSample for " + fmt_s(now_s - sensor_ref), now_s);
      return;
    }
    if (step_ == Step::kWaitPeers) check_peers(now_s);
    if (!running()) return;
    if (step_ == Step::kWaitAligned) {
      if (now_s - estimator_seen_s_ > cfg_.estimator_silent_s) {
        fail("estimator silent: no AlignmentEstimate for " + fmt_s(now_s - estimator_seen_s_), now_s);
        return;
      }
      // AlignmentControl is volatile: re-send START (a duplicate for the estimator) until it answers.
      if (!estimator_ack_ && now_s - control_sent_s_ > cfg_.control_retry_s) {
        spdlog::warn("estimator has not taken mission {} yet: re-sending START", status_.mission_id);
        start_alignment(now_s);
      }
      if (now_s - phase_started_s_ > cfg_.aligning_timeout_s) {
        fail("alignment not converged within " + fmt_s(cfg_.aligning_timeout_s), now_s);
        return;
      }
    }
    if (step_ == Step::kRealign && command_id_ == 0 && now_s - realign_since_s_ > cfg_.startup_wait_s) {
      fail("actuator restarted while charging and was not ready again within " + fmt_s(cfg_.startup_wait_s), now_s);
      return;
    }
    const bool moving = step_ == Step::kSweepMove || (step_ == Step::kRealign && command_id_ != 0);
    if (moving && now_s > command_deadline_s_) {
      const std::string what = step_ == Step::kRealign ? "move back to the charging pose" : "sweep move";
      if (command_acked_) {
        if (now_s > command_deadline_s_ + cfg_.move_timeout_s) {
          fail(what + " did not finish within " + fmt_s(cfg_.move_timeout_s), now_s);
          return;
        }
      } else if (command_tries_ >= cfg_.command_tries) {
        fail("actuator did not acknowledge " + what + " after " + std::to_string(command_tries_) + " tries", now_s);
        return;
      } else {
        send_move(now_s);
      }
    }
    if (step_ == Step::kSweepMeasure && now_s > request_deadline_s_) {
      if (request_tries_ >= cfg_.measurement_tries) {
        fail("sensor silent: no MeasurementAnswer after " + std::to_string(request_tries_) + " tries", now_s);
        return;
      }
      send_request(now_s);
    }
    if (status_.phase == Phase::kCharging && now_s - phase_started_s_ > cfg_.charging_timeout_s) {
      fail("target energy " + std::to_string(status_.target_energy_j) + " J not reached within " +
               fmt_s(cfg_.charging_timeout_s) + " (" + std::to_string(status_.energy_delivered_j) + " J)",
           now_s);
      return;
    }
    if (status_.phase == Phase::kCollecting) {
      // The link is quiet: DONE only on the node's word that its store is empty (a NodeStatus with
      // 0; on_node_status ends the phase as soon as one arrives). A count N > 0 from a NodeStatus
      // newer than the last chunk, or no NodeStatus since the data stopped (a frozen node or
      // bridge), keeps the phase waiting for the node until the collect timeout.
      if (!chunks_seen_.empty() && now_s - data_heard_s_ > cfg_.collect_idle_s) {
        if (stored_records_ && *stored_records_ == 0) {
          finish(Phase::kDone, "aligned+charged+collected", "", now_s);
          return;
        }
        if (!idle_noted_) {
          idle_noted_ = true;
          const bool fresh = status_heard_s_ > data_heard_s_;
          if (fresh) {
            spdlog::warn("collect: no new data from node {} for {} but it still reports {} stored readings; waiting "
                         "until the collect timeout ({} of {} elapsed)",
                         status_.node_id, fmt_s(now_s - data_heard_s_), *stored_records_,
                         fmt_s(now_s - phase_started_s_), fmt_s(cfg_.collect_timeout_s));
          } else {
            spdlog::warn("collect: no data and no NodeStatus from node {} for {}; waiting for its stored count until "
                         "the collect timeout ({} of {} elapsed)",
                         status_.node_id, fmt_s(now_s - data_heard_s_), fmt_s(now_s - phase_started_s_),
                         fmt_s(cfg_.collect_timeout_s));
          }
        }
      }
      if (now_s - phase_started_s_ > cfg_.collect_timeout_s) {
        fail_collect(now_s);
        return;
      }
    }
  }
  if (dirty_ || now_s - last_publish_s_ >= cfg_.status_period_s) publish(now_s);
}

void MissionMachine::fail_collect(double now_s) {
  const std::string within = " within " + fmt_s(cfg_.collect_timeout_s) + " (charge was delivered)";
  if (chunks_seen_.empty() && node_heard_s_ < 0) {
    fail("collect: nothing from node " + status_.node_id + " over the field link" + within, now_s);
    return;
  }
  if (chunks_seen_.empty()) {
    fail("collect: node " + status_.node_id + " reports " +
             (stored_records_ ? std::to_string(*stored_records_) : std::string("?")) + " stored readings (last heard " +
             fmt_s(now_s - node_heard_s_) + " ago) but sent none" + within,
         now_s);
    return;
  }
  // Some data came but the node never said its store is empty: not DONE, whatever the link did.
  const std::string arrived = std::to_string(status_.records_collected);
  const bool fresh = status_heard_s_ > data_heard_s_;
  std::string why;
  std::string result = "collect incomplete";
  if (stored_records_ && fresh) {
    why = "collect incomplete: " + std::to_string(*stored_records_) + " readings still on node " + status_.node_id +
          " after " + arrived + " arrived" + within + "; acknowledgements not reaching it?";
    result += ": " + std::to_string(*stored_records_) + " readings left on the node";
  } else if (stored_records_) {
    why = "collect incomplete: " + std::to_string(*stored_records_) + " readings still on node " + status_.node_id +
          " (its last NodeStatus, " + fmt_s(now_s - status_heard_s_) + " ago) after " + arrived + " arrived; no data" +
          " or status for " + fmt_s(now_s - node_heard_s_) + within + "; node or bridge silent?";
    result += ": " + std::to_string(*stored_records_) + " readings left on the node";
  } else {
    why = "collect incomplete: an unknown number of readings still on node " + status_.node_id + " after " + arrived +
          " arrived (no NodeStatus this mission; last data " + fmt_s(now_s - data_heard_s_) + " ago)" + within;
    result += ": node never reported its store";
  }
  finish(Phase::kFailed, result, why, now_s);
}

void MissionMachine::publish(double now_s) {
  dirty_ = false;
  last_publish_s_ = now_s;
  if (journal_) {
    // Journal before the status goes out: what others saw is never ahead of what a restart knows.
    const std::string key = std::to_string(status_.mission_id) + "/" + to_string(status_.phase) + "/" +
                            std::to_string(static_cast<long long>(std::floor(status_.energy_delivered_j))) + "/" +
                            std::to_string(status_.records_collected) + "/" + std::to_string(status_.moves) + "/" +
                            status_.result;
    if (key != journaled_) {
      journal_(snapshot());
      journaled_ = key;
    }
  }
  out_.status(status_);
}

Snapshot MissionMachine::snapshot() const {
  Snapshot s;
  s.status = status_;
  s.kind = kind_;
  s.distal_min_m = distal_min_m_;
  s.distal_max_m = distal_max_m_;
  s.chunks_seen = chunks_seen_;
  return s;
}

void MissionMachine::resume(const Snapshot& snap, double now_s) {
  const Phase was = snap.status.phase;
  status_ = snap.status;
  kind_ = snap.kind;
  distal_min_m_ = snap.distal_min_m;
  distal_max_m_ = snap.distal_max_m;
  seen_commands_.push_back(status_.command_id);  // a re-delivered command is not a new mission
  if (!running()) {
    spdlog::info("journal: last mission {} ended {} ({})", status_.mission_id, to_string(was), status_.result);
    changed();
    publish(now_s);
    return;
  }
  // Timers restart now; the duration goes on from the mission's wall-clock start (the restart's
  // downtime included), or from the journaled duration if the clock disagrees.
  const double since_start_s = static_cast<double>(wall_ns_() - status_.started_ns) * 1e-9;
  started_s_ = now_s - (since_start_s >= status_.duration_s && since_start_s < 86400.0 * 30 ? since_start_s
                                                                                            : status_.duration_s);
  phase_started_s_ = now_s;
  step_ = Step::kNone;
  estimator_ack_ = false;
  control_sent_s_ = -1.0;
  baseline_command_id_ = gantry_ ? gantry_->command_id : 0;
  resume_baseline_ = !gantry_;  // the first GantryState's last result is not this process's doing
  resumed_s_ = now_s;
  last_pose_.reset();
  last_tx_.reset();
  stored_records_.reset();
  chunks_seen_ = snap.chunks_seen;
  node_heard_s_ = status_heard_s_ = data_heard_s_ = -1.0;
  idle_noted_ = false;
  ++missions_started_;
  spdlog::warn("mission {} resumed in {} after a restart of ipt-mission ({:.1f} J of {:.1f} J, {} readings collected)",
               status_.mission_id, to_string(was), status_.energy_delivered_j, status_.target_energy_j,
               status_.records_collected);
  switch (was) {
    case Phase::kAligning:
      step_ = Step::kWaitPeers;
      check_peers(now_s);
      break;
    case Phase::kCharging:
      start_charging(now_s);
      break;
    case Phase::kCollecting:
      break;
    default:
      fail(std::string("mission process restarted in ") + to_string(was) + ": it cannot be resumed", now_s);
      return;
  }
  changed();
  publish(now_s);
}

}  // namespace ipt::mission
