// Estimator in the loop: one simulated alignment, in simulated time, against a World the
// estimator cannot see (the plant in the benchmark, an analytic stand-in in some tests).
//
// A trial: the gantry starts at `start`; a settled reading is taken there; then, until the
// session declares alignment or gives up, the gantry travels in a straight line at speed_m_s to
// the planner's target (on-move current samples at sample_rate_hz, stamped with the pose at which
// they were taken, `pose_latency_s` late if set), settles, and takes a settled reading (the mean of
// `settled_samples` sensor samples). Time is travel plus dwell_s per settled reading.
#pragma once

#include <cstdint>
#include <vector>

#include "ipt/estimator/alignment_session.hpp"
#include "ipt/estimator/random.hpp"
#include "ipt/estimator/types.hpp"

namespace ipt::estimator::sim {

struct Signals {
  double input_current_a{0.0};
  double rectified_voltage_v{0.0};
};

// Ground truth for one hidden receiver.
class World {
 public:
  virtual ~World() = default;
  virtual Signals truth(const Pose2& gantry) const = 0;  // noiseless
  // Achieved end-to-end efficiency at a gantry pose, and the best reachable at the receiver's h.
  virtual double efficiency(const Pose2& gantry) const = 0;
  virtual double peak_efficiency() const = 0;
};

struct SimParams {
  double speed_m_s{0.03};          // the paper's programmed gantry speed
  double dwell_s{0.5};             // settle + average per settled reading
  double sample_rate_hz{10.0};     // on-move transmitter-current samples
  double current_noise_a{0.005};   // std of one sensor sample
  double voltage_noise_v{0.5};
  int settled_samples{10};         // a settled reading averages this many samples
  double pose_latency_s{0.0};      // on-move pose stamp lags the sample by this much
  // A bent move stops at its via point: each leg is a straight driver move (deceleration, the
  // actuator seeing Idle, acceleration). Samples keep coming, at the via pose.
  double via_stop_s{0.5};
  double voltage_loss_probability{0.0};  // settled V_Rout lost on the radio link
};

struct TrialSetup {
  Pose2 start;
  Pose2 receiver;
  double receiver_distal_m{0.1975};
  std::uint64_t seed{0};  // session seed; the sensor noise uses the `noise` generator
};

struct TrialResult {
  bool aligned{false};           // the session declared alignment
  bool gave_up{false};           // hit max_moves
  bool initially_coupled{false}; // start within 0.30 m of the receiver
  int moves{0};
  int bent_moves{0};             // moves through a via point (one command, two legs)
  int readings{0};
  int on_move_samples{0};
  double error_m{0.0};           // lateral distance final pose - receiver
  double efficiency{0.0};
  double efficiency_ratio{0.0};
  double path_m{0.0};
  double straight_m{0.0};        // |start - receiver|
  double time_s{0.0};
  double h_error_m{0.0};         // |estimated h - true h| (mode)
  Pose2 final_pose;
  Estimate final_estimate;
};

constexpr double kCouplingRangeM = 0.30;  // the paper's "uncoupled": > 30 cm lateral

// One planner decision, for tracing a trial.
struct TraceStep {
  Pose2 pose;           // where the gantry was
  Estimate estimate;    // the posterior before deciding
  PlanDecision decision;
};

// `trace`, when not null, receives every decision.
TrialResult run_trial(AlignmentSession& session, const SessionConfig& config, const World& world,
                      const TrialSetup& setup, const SimParams& sim, Rng& noise,
                      std::vector<TraceStep>* trace = nullptr);

}  // namespace ipt::estimator::sim
