// `ipt-bench align`: many seeded estimator-in-the-loop trials per variant on the plant simulator.
//
// The truth is the plant (physics::Plant, every non-ideality on); the filters use an empirical
// model (eq. 15) fitted to sweeps generated from that plant, optionally distorted by the scenario's
// model mismatch, so a filter never sees the model that produces its readings.
//
// Variants (names for --variants):
//   paper, as in Table 4 (mls planner, settled readings only, Gaussian likelihood eq. 14):
//     sis2d_i  sis2d_v  sis2d_c  sir2d_i  sir2d_v  sis3d_i  sis3d_v
//     (_i current, _v voltage, _c both multiplied; 3D = 5 discrete h planes)
//     sir2d_i_kernel  sir2d_v_kernel: the SIR whose one multinomial resampling draws each copy
//     around its parent (a Gaussian kernel of half the prior's particle spacing), the "dense
//     field" of Section 2.2.2; plain sir2d_* keep exact copies
//   ours: ESS-triggered systematic resampling with Metropolis rejuvenation, marginalised gain,
//     continuous h, low-discrepancy prior, the entropy planner, current sampled on the move:
//     ours (the scenario's signal), ours_i, ours_v, ours_c
//     (ours_i, ours_c and ours on current also plan bent moves through a via point)
//   ablations: ours_i_mls (our filter, the paper's planner), ours_i_settled (no on-move samples),
//     ours_i_expected (the expected_moves planner), ours_i_straight (straight moves only)
// Trial k of a run with seed S draws its geometry from derive_seed(S, k), so every variant sees
// the same receivers and starts, and a result does not depend on the variant list.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ipt/estimator/bench/scenario.hpp"
#include "ipt/estimator/sim/trial.hpp"
#include "ipt/model/signal_model.hpp"

namespace ipt::estimator::bench {

// The filters' model: a fitted model times (1 + gain_error), read at h + distal_error.
class MismatchedModel final : public model::SignalModel {
 public:
  MismatchedModel(std::shared_ptr<const model::SignalModel> base, double gain_error,
                  double distal_error_m);
  double expected(model::SignalKind kind, double lateral_m, double distal_m) const override;
  void valid_distal_range(double& lo_m, double& hi_m) const override;
  std::string name() const override;

 private:
  std::shared_ptr<const model::SignalModel> base_;
  double gain_;
  double distal_error_m_;
};

// What the variants need to know about the fitted model.
struct ModelInfo {
  std::shared_ptr<const model::SignalModel> model;  // what the filters use
  double current_rmse_a{0.0};  // mean fit residual over the planes
  double voltage_rmse_v{0.0};
};

// Generates sweeps on the plant, fits eq. 15, applies the scenario's mismatch. Deterministic for
// a seed.
ModelInfo build_filter_model(const Scenario& scenario, std::uint64_t seed);

const std::vector<std::string>& known_variants();
// Throws std::invalid_argument for an unknown name.
SessionConfig make_variant(const std::string& name, const Scenario& scenario, const ModelInfo& info);

struct VariantStats {
  std::string name;
  int trials{0};
  int initially_uncoupled{0};
  int initially_coupled{0};
  double moves_mean{0.0};
  double moves_p95{0.0};
  double moves_mean_coupled{0.0};
  double moves_std_coupled{0.0};
  double readings_mean{0.0};
  double error_mean_m{0.0};
  double error_median_m{0.0};
  double error_p99_m{0.0};
  double efficiency_mean{0.0};
  double efficiency_std{0.0};
  double efficiency_ratio_mean{0.0};
  double path_ratio_mean{0.0};
  double bent_moves_mean{0.0};  // moves through a via point per trial
  double time_s_mean{0.0};
  double h_error_mean_m{0.0};
  double h_error_median_m{0.0};
  int failures{0};
  double wall_s_per_trial{0.0};
};

struct AlignOptions {
  int trials{200};
  std::uint64_t seed{1};
  std::vector<std::string> variants{"sis2d_i", "ours_i"};
  // Called now and then with (variant, trials done, trials total); may be empty.
  std::function<void(const std::string&, int, int)> progress;
  int trace_trial{-1};  // >= 0: print this trial's decisions of every variant to stderr
  // Not empty (with trace_trial): an SVG picture of that trial, every variant's path on the
  // workspace (settled readings, via points, the hidden receiver).
  std::string trace_svg;
  // Not empty: one CSV row per trial and variant (start distance, moves, path, decisions) for
  // finding where moves and path go.
  std::string per_trial_csv;
  // Overrides of the planners' travel prices (our variants except ours_i_mls; the paper's use MLS),
  // for measuring the moves / path trade-off. A variant run with one is labelled with it.
  std::optional<double> path_cost_per_m;
  std::optional<double> remaining_path_weight;
  // Override of our variants' PlannerConfig::stop_mode_m (0 = the stop rule without the mode).
  std::optional<double> stop_mode_m;
};

// A failure: not declared aligned within max_moves (30), or ending more than 3 cm off.
constexpr double kFailureErrorM = 0.03;

std::vector<VariantStats> run_align(const Scenario& scenario, const AlignOptions& options);

// One trial of one variant (what run_align repeats); exposed for the in-the-loop tests.
sim::TrialResult run_one(const Scenario& scenario, const ModelInfo& info,
                         const SessionConfig& config, AlignmentSession& session,
                         std::uint64_t seed, int trial, std::vector<sim::TraceStep>* trace = nullptr);

std::string format_table(const Scenario& scenario, std::uint64_t seed,
                         const std::vector<VariantStats>& stats);
std::string format_json(const Scenario& scenario, std::uint64_t seed,
                        const std::vector<VariantStats>& stats);

}  // namespace ipt::estimator::bench
