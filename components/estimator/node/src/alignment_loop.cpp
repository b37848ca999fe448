#include "ipt/estimator_node/alignment_loop.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ipt::estimator::node {

const char* to_string(LoopState s) {
  switch (s) {
    case LoopState::kIdle: return "idle";
    case LoopState::kWaitSettled: return "wait_settled";
    case LoopState::kMeasuring: return "measuring";
    case LoopState::kMoving: return "moving";
    case LoopState::kConverged: return "converged";
    case LoopState::kFailed: return "failed";
    case LoopState::kCancelled: return "cancelled";
  }
  return "?";
}


AlignmentLoop::AlignmentLoop(std::shared_ptr<const model::SignalModel> model, SessionConfig session,
                             ProtocolConfig protocol, Outbox& outbox, std::uint64_t first_id)
    : session_(std::move(model)),
      base_config_(std::move(session)),
      protocol_(protocol),
      out_(outbox),
      next_id_(first_id) {}

bool AlignmentLoop::running() const {
  return state_ == LoopState::kWaitSettled || state_ == LoopState::kMeasuring ||
         state_ == LoopState::kMoving;
}

void AlignmentLoop::fail(const std::string& why, double now_s) {
  spdlog::error("alignment {} FAILED: {}", mission_id_, why);
  fault_text_ = why.substr(0, 127);
  state_ = LoopState::kFailed;
  pending_.clear();
  publish(now_s);
}

void AlignmentLoop::on_start(const StartRequest& start, double now_s) {
  if (running() && start.mission_id == mission_id_) return;  // duplicate START
  if (running()) spdlog::warn("START for mission {} replaces the run of mission {}", start.mission_id, mission_id_);
  mission_id_ = start.mission_id;
  node_id_ = start.node_id;
  fault_text_.clear();
  iteration_ = 0;
  pending_.clear();
  on_move_buffer_.clear();
  last_reason_.clear();
  run_started_s_ = now_s;
  // No command of an earlier run is outstanding in this one (a HOME left unacknowledged by an
  // actuator that died must neither be re-sent nor block the deferred HOME of this run).
  command_id_ = 0;
  command_acked_ = false;
  command_tries_ = 0;
  command_kind_ = GantryCommandKind::kMoveTo;

  SessionConfig cfg = base_config_;
  if (start.distal_min_m > 0.0 || start.distal_max_m > 0.0) {
    if (start.distal_max_m < start.distal_min_m || start.distal_min_m <= 0.0) {
      state_ = LoopState::kIdle;
      fail("invalid distal prior [" + std::to_string(start.distal_min_m) + ", " +
               std::to_string(start.distal_max_m) + "] m: expected 0 < min <= max",
           now_s);
      return;
    }
    if (start.distal_min_m == start.distal_max_m &&
        (cfg.filter.distal_mode == DistalMode::kFixed || !(protocol_.known_distal_uncertainty_m > 0.0))) {
      cfg.filter.distal_mode = DistalMode::kFixed;
      cfg.filter.distal_m = start.distal_min_m;
    } else if (start.distal_min_m == start.distal_max_m) {
      // A known h is known to a few cm (the benchmarked prior): h +- u, inside the model's range.
      double lo = 0.0, hi = 0.0;
      session_.model().valid_distal_range(lo, hi);
      const double u = protocol_.known_distal_uncertainty_m;
      cfg.filter.distal_m = std::clamp(start.distal_min_m, lo, hi);
      cfg.filter.distal_lo_m = std::max(lo, start.distal_min_m - u);
      cfg.filter.distal_hi_m = std::min(hi, start.distal_min_m + u);
      if (!(cfg.filter.distal_hi_m > cfg.filter.distal_lo_m)) {
        cfg.filter.distal_mode = DistalMode::kFixed;
      }
    } else {
      if (cfg.filter.distal_mode == DistalMode::kFixed) cfg.filter.distal_mode = DistalMode::kPlanes;
      cfg.filter.distal_lo_m = start.distal_min_m;
      cfg.filter.distal_hi_m = start.distal_max_m;
    }
  }
  try {
    session_.start(cfg, start.seed);
  } catch (const std::exception& e) {
    state_ = LoopState::kIdle;
    fail(std::string("cannot start the filter: ") + e.what(), now_s);
    return;
  }
  spdlog::info("alignment {} started (node {}, seed {}, h prior [{}, {}] m, planner {})", mission_id_,
               node_id_, start.seed, start.distal_min_m, start.distal_max_m, session_.planner_name());
  state_ = LoopState::kWaitSettled;
  settle_deadline_s_ = now_s + protocol_.settle_timeout_s;
  // A gantry already settled (transient-local state) is measured at once. A stale state (the
  // actuator went silent, perhaps restarted) is not trusted: the run waits for a fresh one.
  const bool fresh = gantry_ && now_s - gantry_seen_s_ <= protocol_.gantry_silent_s;
  if (fresh && gantry_->phase == GantryPhase::kSettled) {
    begin_measurement(gantry_->pose, gantry_->command_id, now_s);
  } else if (fresh && gantry_->ready && gantry_->phase == GantryPhase::kUnknown && protocol_.home_if_unknown) {
    command(GantryCommandKind::kHome, Pose2{}, now_s);
    state_ = LoopState::kWaitSettled;  // homing ends in SETTLED; handled by on_gantry_state
  }
  publish(now_s);
}

void AlignmentLoop::on_cancel(std::uint64_t mission_id, double now_s) {
  if (mission_id != mission_id_ || !running()) return;
  spdlog::info("alignment {} cancelled", mission_id_);
  state_ = LoopState::kCancelled;
  pending_.clear();
  publish(now_s);
}

void AlignmentLoop::on_gantry_state(const GantryObservation& s, double now_s) {
  const bool restarted = gantry_ && gantry_->incarnation_ns != 0 && s.incarnation_ns != 0 &&
                         s.incarnation_ns != gantry_->incarnation_ns;
  gantry_ = s;
  gantry_seen_s_ = now_s;
  if (restarted) history_.clear();  // poses of the old process say nothing about where it stands now
  history_.push_back({s.source_time_ns, s.pose});
  while (history_.size() > 512) history_.pop_front();
  if (!running()) return;
  if (restarted && (state_ == LoopState::kMoving || state_ == LoopState::kMeasuring || state_ == LoopState::kWaitSettled)) {
    // The restarted actuator forgot our command, and the gantry may stand elsewhere (a GRBL board
    // reboots and homes when its port is opened; the twin starts at its start pose): a reading
    // under way is at a pose nobody knows. Drop both and measure wherever it next settles (homing
    // it first if it lost its position); the planner goes on from there.
    spdlog::warn("actuator restarted while {} in alignment {}: its command is void; measuring again where it settles",
                 state_ == LoopState::kMoving ? "moving" : state_ == LoopState::kMeasuring ? "measuring" : "settling",
                 mission_id_);
    pending_.clear();
    on_move_buffer_.clear();
    command_id_ = 0;
    command_acked_ = false;
    state_ = LoopState::kWaitSettled;
    settle_deadline_s_ = now_s + protocol_.settle_timeout_s;
  }

  if (s.phase == GantryPhase::kFault) {
    fail("gantry fault" + (s.fault_code != 0 ? " (code " + std::to_string(s.fault_code) + ")" : std::string()) +
             ": " + s.fault_text,
         now_s);
    return;
  }
  switch (state_) {
    case LoopState::kWaitSettled:
      if (command_id_ != 0 && s.command_id == command_id_) command_acked_ = true;
      if (s.phase == GantryPhase::kSettled) {
        begin_measurement(s.pose, s.command_id, now_s);
      } else if (s.phase == GantryPhase::kUnknown && s.ready && protocol_.home_if_unknown && command_id_ == 0) {
        // A controller still starting would refuse HOME: wait for its bring-up (settle_timeout_s).
        command(GantryCommandKind::kHome, Pose2{}, now_s);
      }
      break;
    case LoopState::kMoving: {
      if (s.command_id != command_id_) break;  // an older command's state, or another issuer's
      if (!command_acked_) {
        command_acked_ = true;
        command_deadline_s_ = now_s + protocol_.move_timeout_s;
      }
      fuse_on_move_samples();  // a newer pose may now bracket buffered stream samples
      const std::string what = command_kind_ == GantryCommandKind::kHome ? "home" : "move";
      if (s.result == CommandResult::kRefused) {
        fail(what + " to (" + std::to_string(command_target_.x_m) + ", " + std::to_string(command_target_.y_m) +
                 ") refused: " + s.fault_text,
             now_s);
      } else if (s.result == CommandResult::kFailed) {
        fail(what + " failed: " + s.fault_text, now_s);
      } else if (s.result == CommandResult::kCancelled) {
        fail(what + " cancelled by the actuator", now_s);
      } else if (s.result == CommandResult::kCompleted && s.phase == GantryPhase::kSettled) {
        fuse_on_move_samples();
        on_move_buffer_.clear();
        begin_measurement(s.pose, s.command_id, now_s);
      }
      break;
    }
    default:
      break;
  }
}

void AlignmentLoop::begin_measurement(const Pose2& pose, std::uint64_t gantry_command_id, double now_s) {
  state_ = LoopState::kMeasuring;
  measure_pose_ = pose;
  measure_command_id_ = gantry_command_id;
  pending_.clear();
  if (protocol_.request_current) pending_.push_back(Pending{next_id_++, false, 0, 0.0, {}});
  if (protocol_.request_voltage) pending_.push_back(Pending{next_id_++, true, 0, 0.0, {}});
  for (auto& p : pending_) send_request(p, now_s);
}

void AlignmentLoop::send_request(Pending& p, double now_s) {
  ++p.tries;
  p.deadline_s = now_s + protocol_.measurement_window_s + protocol_.measurement_timeout_s;
  if (p.tries > 1) spdlog::warn("measurement request {} unanswered: retry {}/{}", p.id, p.tries, protocol_.measurement_tries);
  out_.measurement_request(p.id, p.voltage, node_id_, measure_pose_, protocol_.measurement_window_s,
                           measure_command_id_);
}

void AlignmentLoop::on_answer(const AnswerObservation& a, double now_s) {
  if (state_ != LoopState::kMeasuring) return;  // late or duplicate answer: harmless
  for (auto& p : pending_) {
    if (p.id != a.request_id || p.value) continue;
    if (a.status == AnswerStatus::kOk) {
      p.value = a.value;
    } else if (a.status == AnswerStatus::kRejected) {
      fail("measurement rejected: " + a.error_text, now_s);
      return;
    } else if (p.tries >= protocol_.measurement_tries) {
      fail("sensor has no data after " + std::to_string(p.tries) + " tries: " + a.error_text, now_s);
      return;
    } else {
      // No fresh data yet: ask again after the normal timeout rather than hammering the sensor.
      spdlog::warn("measurement {} unavailable: {}", p.id, a.error_text);
    }
  }
  for (const auto& p : pending_) {
    if (!p.value) return;
  }
  fuse_measurement(now_s);
}

void AlignmentLoop::fuse_measurement(double now_s) {
  SignalValues v;
  for (const auto& p : pending_) {
    if (p.voltage) v.rectified_voltage_v = *p.value;
    else v.input_current_a = *p.value;
  }
  pending_.clear();
  session_.add_reading(measure_pose_, v, ReadingMode::kSettled);
  ++iteration_;
  PlanDecision d;
  try {
    d = session_.next_pose();
  } catch (const std::exception& e) {
    fail(std::string("planner: ") + e.what(), now_s);
    return;
  }
  last_reason_ = d.reason;
  next_pose_ = d.kind == PlanDecision::Kind::kMove ? d.target : measure_pose_;
  publish_cloud();
  if (d.kind == PlanDecision::Kind::kAligned || session_.converged()) {
    if (const std::string why = inconsistent_alignment(v); !why.empty()) {
      fail(why, now_s);
      return;
    }
    state_ = LoopState::kConverged;
    const Estimate e = session_.estimate();
    spdlog::info("alignment {} converged after {} moves, {} readings (+{} on the move): best ({:.4f}, {:.4f}) h {:.4f} spread {:.4f} m",
                 mission_id_, session_.moves(), session_.readings(), session_.on_move_samples(), e.best.x_m, e.best.y_m,
                 e.best_h_m, e.spread_m);
    publish(now_s);
    return;
  }
  if (session_.gave_up()) {
    fail("no convergence within " + std::to_string(base_config_.max_moves) + " moves", now_s);
    return;
  }
  if (d.has_via) {
    spdlog::info("alignment {} move {}: to ({:.4f}, {:.4f}) m through ({:.4f}, {:.4f}) m ({})", mission_id_,
                 session_.moves(), d.target.x_m, d.target.y_m, d.via.x_m, d.via.y_m, d.reason);
  } else {
    spdlog::info("alignment {} move {}: to ({:.4f}, {:.4f}) m ({})", mission_id_, session_.moves(), d.target.x_m,
                 d.target.y_m, d.reason);
  }
  command(GantryCommandKind::kMoveTo, d.target, now_s, d.has_via ? std::vector<Pose2>{d.via} : std::vector<Pose2>{});
  publish(now_s);
}

std::string alignment_inconsistency(const model::SignalModel& model, model::SignalKind kind, double measured,
                                    double r_m, double distal_m, double min_fraction) {
  if (!(min_fraction > 0.0)) return {};
  const double floor = model.expected(kind, 1.0, distal_m);
  const double expected = model.expected(kind, r_m, distal_m);
  if (!(expected - floor > 1e-9)) return {};
  const double share = (measured - floor) / (expected - floor);
  if (share >= min_fraction) return {};
  const bool current = kind == model::SignalKind::kInputCurrent;
  char buf[256];
  const char* unit = current ? "A" : "V";
  std::snprintf(buf, sizeof buf, "%s %.3g %s rose %.0f%% of the model's %.3g->%.3g %s (h %.3f m)",
                current ? "I_in" : "V_Rout", measured, unit, 100.0 * share, floor, expected, unit, distal_m);
  return buf;
}

std::string AlignmentLoop::inconsistent_alignment(const SignalValues& v) const {
  const Estimate e = session_.estimate();
  const bool mode = e.mode_mass > 0.0;
  const Pose2 at = mode ? e.mode : e.best;
  const double h = mode ? e.mode_h_m : e.best_h_m;
  const double r = std::hypot(measure_pose_.x_m - at.x_m, measure_pose_.y_m - at.y_m);
  std::string why;
  if (v.input_current_a) {
    why = alignment_inconsistency(session_.model(), model::SignalKind::kInputCurrent, *v.input_current_a, r, h,
                                  protocol_.converge_min_fraction);
  }
  if (why.empty() && v.rectified_voltage_v) {
    why = alignment_inconsistency(session_.model(), model::SignalKind::kRectifiedVoltage, *v.rectified_voltage_v,
                                  r, h, protocol_.converge_min_fraction);
  }
  if (why.empty()) return why;
  char where[96];
  std::snprintf(where, sizeof where, "inconsistent alignment at (%.3f, %.3f) m: ", measure_pose_.x_m, measure_pose_.y_m);
  return where + why;
}

void AlignmentLoop::command(GantryCommandKind kind, const Pose2& target, double now_s, std::vector<Pose2> via) {
  command_id_ = next_id_++;
  command_kind_ = kind;
  command_target_ = target;
  command_via_ = std::move(via);
  command_tries_ = 0;
  command_acked_ = false;
  move_started_ns_ = 0;
  state_ = kind == GantryCommandKind::kHome ? LoopState::kWaitSettled : LoopState::kMoving;
  if (kind == GantryCommandKind::kHome) settle_deadline_s_ = now_s + protocol_.settle_timeout_s;
  send_command(now_s);
}

void AlignmentLoop::send_command(double now_s) {
  ++command_tries_;
  command_deadline_s_ = now_s + protocol_.command_ack_timeout_s;
  if (command_tries_ > 1) {
    spdlog::warn("gantry command {} not acknowledged: retry {}/{}", command_id_, command_tries_, protocol_.command_tries);
  }
  out_.gantry_command(command_id_, command_kind_, command_target_, command_via_, protocol_.speed_m_s);
}

void AlignmentLoop::on_transmitter_sample(double input_current_a, std::int64_t source_time_ns, double) {
  if (state_ != LoopState::kMoving || !command_acked_ || !base_config_.fuse_on_move) return;
  on_move_buffer_.emplace_back(source_time_ns, input_current_a);
  fuse_on_move_samples();
}

std::optional<Pose2> AlignmentLoop::pose_at(std::int64_t t_ns) const {
  // history_ is in arrival order, which is source order for one actuator writer.
  for (std::size_t i = history_.size(); i-- > 1;) {
    const auto& b = history_[i];
    const auto& a = history_[i - 1];
    if (a.t_ns <= t_ns && t_ns <= b.t_ns) {
      const double span_s = static_cast<double>(b.t_ns - a.t_ns) * 1e-9;
      if (span_s > protocol_.on_move_max_gap_s) return std::nullopt;
      const double f = b.t_ns == a.t_ns ? 0.0 : static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
      return Pose2{a.pose.x_m + f * (b.pose.x_m - a.pose.x_m), a.pose.y_m + f * (b.pose.y_m - a.pose.y_m)};
    }
    if (b.t_ns < t_ns) break;
  }
  return std::nullopt;
}

void AlignmentLoop::fuse_on_move_samples() {
  if (history_.empty()) return;
  const std::int64_t newest = history_.back().t_ns;
  while (!on_move_buffer_.empty() && on_move_buffer_.front().first <= newest) {
    const auto [t, value] = on_move_buffer_.front();
    on_move_buffer_.pop_front();
    if (auto p = pose_at(t)) {
      SignalValues v;
      v.input_current_a = value;
      session_.add_reading(*p, v, ReadingMode::kOnMove);
    }
  }
  while (on_move_buffer_.size() > 256) on_move_buffer_.pop_front();
}

void AlignmentLoop::on_tick(double now_s) {
  if (running()) {
    // A new run gives the actuator the whole allowance from its start: a state seen before the
    // run (perhaps from an actuator that has since restarted) does not count against it.
    const double silent_since = std::max(gantry_seen_s_, run_started_s_);
    if (now_s - silent_since > protocol_.gantry_silent_s) {
      fail("actuator silent: no GantryState for " + std::to_string(static_cast<int>(now_s - silent_since)) + " s", now_s);
      return;
    }
  }
  switch (state_) {
    case LoopState::kWaitSettled:
      if (command_id_ != 0 && !command_acked_ && command_kind_ == GantryCommandKind::kHome &&
          now_s > command_deadline_s_) {
        if (command_tries_ >= protocol_.command_tries) {
          fail("actuator did not acknowledge HOME after " + std::to_string(command_tries_) + " tries", now_s);
          return;
        }
        send_command(now_s);
      }
      if (now_s > settle_deadline_s_) {
        fail(std::string("gantry not SETTLED within ") + std::to_string(static_cast<int>(protocol_.settle_timeout_s)) +
                 " s (phase " + (gantry_ ? gantry::to_string(gantry_->phase) : "never seen") + ")",
             now_s);
        return;
      }
      break;
    case LoopState::kMeasuring:
      for (auto& p : pending_) {
        if (p.value || now_s <= p.deadline_s) continue;
        if (p.tries >= protocol_.measurement_tries) {
          fail(std::string("sensor silent: no MeasurementAnswer (") + (p.voltage ? "voltage" : "current") +
                   ") after " + std::to_string(p.tries) + " tries",
               now_s);
          return;
        }
        send_request(p, now_s);
      }
      break;
    case LoopState::kMoving:
      if (now_s > command_deadline_s_) {
        if (command_acked_) {
          fail("move to (" + std::to_string(command_target_.x_m) + ", " + std::to_string(command_target_.y_m) +
                   ") did not finish within " + std::to_string(static_cast<int>(protocol_.move_timeout_s)) + " s",
               now_s);
          return;
        }
        if (command_tries_ >= protocol_.command_tries) {
          fail("actuator did not acknowledge move " + std::to_string(command_id_) + " after " +
                   std::to_string(command_tries_) + " tries",
               now_s);
          return;
        }
        send_command(now_s);
      }
      break;
    default:
      break;
  }
  if (now_s - last_publish_s_ >= protocol_.heartbeat_s) publish(now_s);
}

void AlignmentLoop::publish(double now_s) {
  last_publish_s_ = now_s;
  EstimateReport r;
  r.mission_id = mission_id_;
  r.iteration = iteration_;
  r.state = state_;
  r.fault_text = fault_text_;
  r.planner = session_.started() ? session_.planner_name() : base_config_.planner.kind;
  if (session_.started() && session_.readings() > 0) {
    r.moves = static_cast<std::uint32_t>(session_.moves());
    r.readings = static_cast<std::uint32_t>(session_.readings());
    r.estimate = session_.estimate();
    r.converged = state_ == LoopState::kConverged;
    r.next_pose = next_pose_;
  }
  out_.estimate(r);
}

void AlignmentLoop::publish_cloud() {
  if (protocol_.cloud_points <= 0) return;
  CloudReport c;
  c.mission_id = mission_id_;
  c.iteration = iteration_;
  c.gantry_pose = measure_pose_;
  c.points = session_.downsample_cloud(static_cast<std::size_t>(protocol_.cloud_points));
  out_.cloud(c);
}

}  // namespace ipt::estimator::node
