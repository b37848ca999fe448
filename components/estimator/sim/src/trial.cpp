#include "ipt/estimator/sim/trial.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace ipt::estimator::sim {

namespace {

double clip0(double v) { return v > 0.0 ? v : 0.0; }  // unipolar ADC, like the plant's sensors

SignalValues settled_reading(const World& world, const Pose2& p, const SimParams& sim, Rng& noise) {
  const Signals s = world.truth(p);
  const double k = 1.0 / std::sqrt(static_cast<double>(std::max(1, sim.settled_samples)));
  SignalValues v;
  // Fixed draw order (current, voltage, loss) so that the noise stream does not depend on the
  // signal the variant uses.
  const double nc = standard_normal(noise);
  const double nv = standard_normal(noise);
  const double loss = uniform01(noise);
  v.input_current_a = clip0(s.input_current_a + sim.current_noise_a * k * nc);
  if (loss >= sim.voltage_loss_probability) {
    v.rectified_voltage_v = clip0(s.rectified_voltage_v + sim.voltage_noise_v * k * nv);
  }
  return v;
}

}  // namespace

TrialResult run_trial(AlignmentSession& session, const SessionConfig& config, const World& world,
                      const TrialSetup& setup, const SimParams& sim, Rng& noise,
                      std::vector<TraceStep>* trace) {
  TrialResult r;
  session.start(config, setup.seed);
  Pose2 pose = setup.start;
  r.straight_m = distance_m(setup.start, setup.receiver);
  r.initially_coupled = r.straight_m < kCouplingRangeM;
  session.add_reading(pose, settled_reading(world, pose, sim, noise), ReadingMode::kSettled);
  r.time_s += sim.dwell_s;
  const double sample_dt = 1.0 / sim.sample_rate_hz;
  for (;;) {
    const Estimate before = trace ? session.estimate() : Estimate{};
    const PlanDecision d = session.next_pose();
    if (trace) trace->push_back({pose, before, d});
    if (d.kind == PlanDecision::Kind::kAligned) {
      r.aligned = true;
      break;
    }
    if (session.gave_up()) {
      r.gave_up = true;
      break;
    }
    // One command: straight to the target, or through its via point first.
    Pose2 legs[2] = {d.has_via ? d.via : d.target, d.target};
    const int leg_count = d.has_via ? 2 : 1;
    r.bent_moves += d.has_via ? 1 : 0;
    double since_sample_s = 0.0;  // time since the last on-move sample, carried across the bend
    // The transmitter stream over `duration_s` of this command: where(t) gives the true pose and
    // the pose the sample is stamped with, t seconds into the stretch.
    auto stream = [&](double duration_s, auto where) {
      if (!config.fuse_on_move) return;
      double last_t = -1.0;
      for (double t = sample_dt - since_sample_s; t < duration_s; t += sample_dt) {
        const auto [at, stamped] = where(t);
        SignalValues v;
        v.input_current_a =
            clip0(world.truth(at).input_current_a + sim.current_noise_a * standard_normal(noise));
        session.add_reading(stamped, v, ReadingMode::kOnMove);
        last_t = t;
      }
      since_sample_s = last_t >= 0.0 ? duration_s - last_t : since_sample_s + duration_s;
    };
    for (int l = 0; l < leg_count; ++l) {
      const Pose2 from = pose, to = legs[l];
      const double length = distance_m(from, to);
      const double travel_s = length / sim.speed_m_s;
      if (length > 0.0) {
        const double ux = (to.x_m - from.x_m) / length, uy = (to.y_m - from.y_m) / length;
        stream(travel_s, [&](double t) {
          const double s = sim.speed_m_s * t;
          // The stamp lags by the pose latency (along this leg only: a sample just after the
          // bend is stamped at most at the bend).
          const double stamp_s = std::max(0.0, s - sim.speed_m_s * sim.pose_latency_s);
          return std::pair<Pose2, Pose2>{{from.x_m + ux * s, from.y_m + uy * s},
                                         {from.x_m + ux * stamp_s, from.y_m + uy * stamp_s}};
        });
      }
      r.path_m += length;
      r.time_s += travel_s;
      pose = to;
      if (l + 1 < leg_count) {
        // The stop at the via point: the gantry stands there, the stream goes on.
        stream(sim.via_stop_s, [&](double) { return std::pair<Pose2, Pose2>{pose, pose}; });
        r.time_s += sim.via_stop_s;
      }
    }
    r.time_s += sim.dwell_s;
    session.add_reading(pose, settled_reading(world, pose, sim, noise), ReadingMode::kSettled);
  }
  r.moves = session.moves();
  r.readings = session.readings();
  r.on_move_samples = session.on_move_samples();
  r.final_pose = pose;
  r.error_m = distance_m(pose, setup.receiver);
  r.efficiency = world.efficiency(pose);
  const double peak = world.peak_efficiency();
  r.efficiency_ratio = peak > 0.0 ? r.efficiency / peak : 0.0;
  r.final_estimate = session.estimate();
  r.h_error_m = std::abs(r.final_estimate.mode_h_m - setup.receiver_distal_m);
  return r;
}

}  // namespace ipt::estimator::sim
