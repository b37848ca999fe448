// One alignment run, step by step: the API the ipt-estimator DDS node and the benchmark drive.
//
//   AlignmentSession session(model);              // once; keeps the lookup tables between runs
//   session.start(config, seed);                  // new run: prior drawn, counters reset
//   session.add_reading(pose, values, kSettled);  // the first settled reading, before any move
//   for (;;) {
//     PlanDecision d = session.next_pose();       // after each settled reading
//     if (d.kind != PlanDecision::Kind::kMove) break;   // kAligned: done (see converged())
//     // command the gantry to d.target; while it travels, optionally:
//     session.add_reading(stamped_pose, {current}, ReadingMode::kOnMove);
//     // when it has settled at d.target:
//     session.add_reading(d.target, values, ReadingMode::kSettled);
//   }
//   session.estimate();                           // best / mean / mode x, y, h and spread
//
// Meanings:
// - A settled reading is an average taken at a pose where the gantry has stopped; it counts as a
//   reading and its pose becomes the gantry's current pose for planning.
// - An on-move reading is one transmitter-current sample taken while travelling, stamped with the
//   pose at the instant it was sampled (never with the target). It is fused only when
//   `fuse_on_move` is set; a voltage in an on-move reading is ignored (V_Rout comes over the
//   radio link and cannot be stamped with a travelling pose).
// - next_pose() counts one move each time it returns kMove. After max_moves moves it keeps
//   returning kMove to the same target with reason "max_moves", and gave_up() is true.
// - Readings of a signal the config does not use are ignored (returns false).
// Not thread-safe: call from one thread (the node's executor).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ipt/estimator/particle_filter.hpp"
#include "ipt/estimator/planner.hpp"
#include "ipt/estimator/random.hpp"
#include "ipt/estimator/types.hpp"
#include "ipt/model/signal_model.hpp"

namespace ipt::estimator {

enum class SignalUse { kCurrent, kVoltage, kCombined };
SignalUse parse_signal_use(const std::string& text);  // current | voltage | combined
const char* to_string(SignalUse v);

struct SessionConfig {
  FilterConfig filter;
  PlannerConfig planner;
  SignalUse signal{SignalUse::kCurrent};
  // Noise the filter assumes when a reading does not carry its own sigma (std, settled readings
  // are averages; on-move samples are single samples).
  double current_sigma_a{0.003};
  double voltage_sigma_v{0.3};
  double on_move_current_sigma_a{0.005};
  bool fuse_on_move{false};
  double gantry_speed_m_s{0.03};   // for planning what a move will observe
  double on_move_rate_hz{10.0};
  int max_moves{30};
  double lateral_max_m{0.6};       // lookup table range; beyond it the signal is its floor
};

// Throws std::invalid_argument naming field, value and expectation.
void validate(const SessionConfig& config);

class AlignmentSession {
 public:
  explicit AlignmentSession(std::shared_ptr<const model::SignalModel> model);

  // Starts a new run. Rebuilds the lookup tables only when the distal range or table range
  // changed. Throws std::invalid_argument for an invalid config.
  void start(const SessionConfig& config, std::uint64_t seed);

  // Fuses one reading; returns false when nothing in it was used (see the header comment).
  bool add_reading(const Pose2& pose, const SignalValues& values, ReadingMode mode);

  // The planner's decision after the latest settled reading. Throws std::logic_error before
  // start() or before the first settled reading.
  PlanDecision next_pose();

  bool started() const { return filter_ != nullptr; }
  bool converged() const { return converged_; }
  bool gave_up() const { return gave_up_; }
  int moves() const { return moves_; }
  int readings() const { return readings_; }         // settled readings, the first included
  int on_move_samples() const { return on_move_samples_; }
  Estimate estimate() const;
  // n points drawn from the posterior for pictures; uses its own generator stream, so calling it
  // never changes the run.
  std::vector<CloudPoint> downsample_cloud(std::size_t n);

  const ParticleFilter& filter() const { return *filter_; }
  const SessionConfig& config() const { return config_; }
  const model::SignalModel& model() const { return *model_; }
  const char* planner_name() const { return planner_ ? planner_->name() : ""; }

 private:
  std::shared_ptr<const model::SignalModel> model_;
  std::shared_ptr<const SignalTables> tables_;
  SessionConfig config_;
  std::unique_ptr<ParticleFilter> filter_;
  std::unique_ptr<Planner> planner_;
  Rng rng_;
  Rng cloud_rng_;
  Pose2 current_;
  bool have_settled_{false};
  bool converged_{false};
  bool gave_up_{false};
  int moves_{0};
  int readings_{0};
  int on_move_samples_{0};
};

}  // namespace ipt::estimator
