#include "ipt/estimator/alignment_session.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ipt::estimator {

SignalUse parse_signal_use(const std::string& t) {
  if (t == "current") return SignalUse::kCurrent;
  if (t == "voltage") return SignalUse::kVoltage;
  if (t == "combined") return SignalUse::kCombined;
  throw std::invalid_argument("signal '" + t + "': expected current, voltage or combined");
}
const char* to_string(SignalUse v) {
  switch (v) {
    case SignalUse::kCurrent: return "current";
    case SignalUse::kVoltage: return "voltage";
    case SignalUse::kCombined: return "combined";
  }
  return "?";
}

namespace {
template <class T>
[[noreturn]] void reject(const std::string& field, T value, const std::string& expected) {
  std::ostringstream msg;
  msg << "session config: " << field << " = " << value << ", expected " << expected;
  throw std::invalid_argument(msg.str());
}
bool uses_current(SignalUse s) { return s != SignalUse::kVoltage; }
bool uses_voltage(SignalUse s) { return s != SignalUse::kCurrent; }
}  // namespace

void validate(const SessionConfig& c) {
  validate(c.filter);
  validate(c.planner);
  if (!(c.current_sigma_a > 0.0)) reject("current_sigma_a", c.current_sigma_a, "> 0 A");
  if (!(c.voltage_sigma_v > 0.0)) reject("voltage_sigma_v", c.voltage_sigma_v, "> 0 V");
  if (!(c.on_move_current_sigma_a > 0.0)) {
    reject("on_move_current_sigma_a", c.on_move_current_sigma_a, "> 0 A");
  }
  if (!(c.gantry_speed_m_s > 0.0)) reject("gantry_speed_m_s", c.gantry_speed_m_s, "> 0 m/s");
  if (!(c.on_move_rate_hz > 0.0)) reject("on_move_rate_hz", c.on_move_rate_hz, "> 0 Hz");
  if (c.max_moves < 1) reject("max_moves", c.max_moves, ">= 1");
  if (!(c.lateral_max_m > 0.0)) reject("lateral_max_m", c.lateral_max_m, "> 0 m");
}

AlignmentSession::AlignmentSession(std::shared_ptr<const model::SignalModel> model)
    : model_(std::move(model)) {
  if (!model_) throw std::invalid_argument("alignment session: no signal model");
}

void AlignmentSession::start(const SessionConfig& config, std::uint64_t seed) {
  validate(config);
  const SignalTableSpec spec = table_spec_for(config.filter, config.lateral_max_m);
  const bool same = tables_ && tables_->spec_used.distal_lo_m == spec.distal_lo_m &&
                    tables_->spec_used.distal_hi_m == spec.distal_hi_m &&
                    tables_->spec_used.distal_step_m == spec.distal_step_m &&
                    tables_->spec_used.lateral_max_m == spec.lateral_max_m &&
                    tables_->spec_used.lateral_cols == spec.lateral_cols;
  if (!same) tables_ = std::make_shared<const SignalTables>(*model_, spec);
  config_ = config;
  filter_ = std::make_unique<ParticleFilter>(config_.filter, tables_);
  planner_ = make_planner(config_.planner);
  rng_.seed(derive_seed(seed, 1));
  cloud_rng_.seed(derive_seed(seed, 2));
  filter_->initialize(rng_);
  have_settled_ = false;
  converged_ = false;
  gave_up_ = false;
  moves_ = 0;
  readings_ = 0;
  on_move_samples_ = 0;
}

bool AlignmentSession::add_reading(const Pose2& pose, const SignalValues& values, ReadingMode mode) {
  if (!filter_) throw std::logic_error("alignment session: add_reading before start");
  SignalValues used;
  if (values.input_current_a && uses_current(config_.signal)) {
    used.input_current_a = values.input_current_a;
    used.current_sigma_a = values.current_sigma_a > 0.0
                               ? values.current_sigma_a
                               : (mode == ReadingMode::kSettled ? config_.current_sigma_a
                                                                : config_.on_move_current_sigma_a);
  }
  if (mode == ReadingMode::kSettled && values.rectified_voltage_v && uses_voltage(config_.signal)) {
    used.rectified_voltage_v = values.rectified_voltage_v;
    used.voltage_sigma_v =
        values.voltage_sigma_v > 0.0 ? values.voltage_sigma_v : config_.voltage_sigma_v;
  }
  if (mode == ReadingMode::kOnMove && !config_.fuse_on_move) return false;
  if (!used.input_current_a && !used.rectified_voltage_v) {
    if (mode == ReadingMode::kSettled) {
      // A settled pose without a usable signal still moves the gantry's pose.
      current_ = pose;
    }
    return false;
  }
  filter_->observe(pose, used, mode, rng_);
  if (mode == ReadingMode::kSettled) {
    current_ = pose;
    have_settled_ = true;
    ++readings_;
  } else {
    ++on_move_samples_;
  }
  return true;
}

PlanDecision AlignmentSession::next_pose() {
  if (!filter_) throw std::logic_error("alignment session: next_pose before start");
  if (!have_settled_) throw std::logic_error("alignment session: next_pose before a settled reading");
  if (moves_ >= config_.max_moves) {
    gave_up_ = true;
    PlanDecision d;
    d.target = current_;
    d.reason = "max_moves";
    return d;
  }
  SensingPlan s;
  s.settled_current = uses_current(config_.signal);
  s.settled_current_sigma_a = config_.current_sigma_a;
  s.settled_voltage = uses_voltage(config_.signal);
  s.settled_voltage_sigma_v = config_.voltage_sigma_v;
  s.current_on_move = config_.fuse_on_move && uses_current(config_.signal);
  s.on_move_spacing_m = config_.gantry_speed_m_s / config_.on_move_rate_hz;
  s.on_move_current_sigma_a = config_.on_move_current_sigma_a;
  const Estimate est = filter_->estimate();
  PlanDecision d = planner_->plan(*filter_, est, current_, s, rng_);
  if (d.kind == PlanDecision::Kind::kAligned) {
    converged_ = true;
  } else {
    d.target = config_.filter.workspace.clamp(d.target);
    ++moves_;
  }
  return d;
}

Estimate AlignmentSession::estimate() const {
  if (!filter_) return {};
  return filter_->estimate();
}

std::vector<CloudPoint> AlignmentSession::downsample_cloud(std::size_t n) {
  if (!filter_) return {};
  return filter_->downsample(n, cloud_rng_);
}

}  // namespace ipt::estimator
