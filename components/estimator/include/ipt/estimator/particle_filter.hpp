// Particle filter over the hidden receiver's position (x, y) and distal separation h.
//
// The receiver does not move, so there is no motion model: a particle changes only when it is
// resampled or moved by a rejuvenation step. Each particle carries the log-likelihood of every
// reading fused so far (`loglik`); its log-weight is loglik + offset, where the offset is reset at
// resampling so that weights restart uniform. Keeping the full-history log-likelihood per particle
// is what lets the Metropolis rejuvenation step target the exact posterior.
//
// The paper's filters (Section 2.2) are configurations of this one class:
//   SIS        resampling = kNever, Gaussian likelihood (eq. 14), weights by eq. 11;
//   SIR        resampling = kOnceAboveThreshold, scheme multinomial, threshold 2 % of full scale;
//   2D / 3D    distal_mode kFixed / kPlanes (Section 2.2.3);
//   I, V, C    which signals the caller passes to observe(); C multiplies both likelihoods.
// Better mechanics: kEss resampling (systematic, stratified, residual), Metropolis or jitter
// rejuvenation, Student-t or tempered likelihood, an unknown model gain marginalised in closed
// form, continuous h.
//
// Storage is structure-of-arrays floats; the weight update is one pass over the particles through
// the SignalTable with no allocation. Not thread-safe; one filter per alignment.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ipt/estimator/random.hpp"
#include "ipt/estimator/resampling.hpp"
#include "ipt/estimator/signal_table.hpp"
#include "ipt/estimator/types.hpp"

namespace ipt::estimator {

enum class DistalMode {
  kFixed,       // every particle at distal_m (the paper's 2D filters)
  kPlanes,      // particles split evenly over distal_planes planes in [distal_lo, distal_hi]
  kContinuous,  // h uniform in [distal_lo, distal_hi], moved by rejuvenation like x and y
};
enum class LikelihoodKind {
  kGaussian,  // eq. 14
  kStudentT,  // heavy tails: a reading the model cannot explain costs log, not square
};
enum class ResamplingPolicy {
  kNever,               // SIS
  kOnceAboveThreshold,  // the paper's SIR: once, when a signal first exceeds the threshold Z
  kEss,                 // whenever the effective sample size falls below ess_threshold * N
};
enum class MoveStep {
  kNone,        // duplicates stay duplicates (the paper)
  kJitter,      // Gaussian kernel around each copy, bandwidth from the local spread
  kMetropolis,  // random-walk Metropolis on the full-history posterior (resample-move)
};
enum class InitLayout {
  kUniform,     // independent uniform draws over the workspace
  kLowDiscrepancy,  // randomly shifted R2/R3 sequence: even cover, no holes, any N
};

DistalMode parse_distal_mode(const std::string& text);
LikelihoodKind parse_likelihood_kind(const std::string& text);
ResamplingPolicy parse_resampling_policy(const std::string& text);
MoveStep parse_move_step(const std::string& text);
InitLayout parse_init_layout(const std::string& text);
const char* to_string(DistalMode v);
const char* to_string(LikelihoodKind v);
const char* to_string(ResamplingPolicy v);
const char* to_string(MoveStep v);
const char* to_string(InitLayout v);

struct FilterConfig {
  Workspace workspace;
  int particles{1875};
  InitLayout init{InitLayout::kUniform};

  DistalMode distal_mode{DistalMode::kFixed};
  double distal_m{0.1975};     // kFixed
  double distal_lo_m{0.16};    // kPlanes, kContinuous
  double distal_hi_m{0.30};
  int distal_planes{8};        // kPlanes

  LikelihoodKind likelihood{LikelihoodKind::kGaussian};
  double student_nu{4.0};      // degrees of freedom of the Student-t
  double temper{1.0};          // exponent applied to every likelihood, (0, 1]
  // Prior std of an unknown multiplicative gain between model and plant, per signal; 0 trusts the
  // model's gain. Marginalised exactly (Gaussian likelihood only).
  double gain_prior_sigma{0.0};

  ResamplingPolicy resampling{ResamplingPolicy::kNever};
  ResamplingScheme scheme{ResamplingScheme::kSystematic};
  double ess_threshold{0.5};          // kEss, after settled readings
  double ess_threshold_on_move{0.1};  // kEss, after on-move samples (rejuvenation costs history)
  double threshold_fraction{0.02};    // kOnceAboveThreshold: Z = floor + f * (peak - floor)

  MoveStep move{MoveStep::kNone};
  int move_sweeps{4};              // Metropolis sweeps per resampling, scales from coarse to fine
  double jitter_factor{0.5};       // kJitter bandwidth relative to the mode spread
  double min_move_scale_m{0.0005};
  double mode_radius_m{0.02};      // radius of the mode used by estimate()
  // Rejuvenation replays the history for every proposal; consecutive on-move samples closer than
  // this along the path are replayed as one (their weighted mean), which is exact for a signal
  // linear over the bin and cuts the replay cost several-fold. 0 replays every sample.
  double replay_bin_m{0.01};
};

// Throws std::invalid_argument naming the field, value and expectation.
void validate(const FilterConfig& config);

// The table spec a config needs (distal range of the particles).
SignalTableSpec table_spec_for(const FilterConfig& config, double lateral_max_m);

class ParticleFilter {
 public:
  ParticleFilter(const FilterConfig& config, std::shared_ptr<const SignalTables> tables);

  // Draws the prior: uniform over the workspace and the distal range. Clears history.
  void initialize(Rng& rng);

  // Fuses one reading (each present signal; sigmas must be > 0), normalises, and applies the
  // resampling policy (and rejuvenation) when it fires. Returns true when it resampled.
  bool observe(const Pose2& pose, const SignalValues& values, ReadingMode mode, Rng& rng);

  // The raw steps, public for tests and the compute benchmark.
  void update(const Pose2& pose, model::SignalKind kind, double value, double sigma,
              ReadingMode mode = ReadingMode::kSettled);
  void normalize();
  void resample(ResamplingScheme scheme, Rng& rng);
  void rejuvenate(Rng& rng);

  std::size_t size() const { return x_.size(); }
  float x(std::size_t i) const { return x_[i]; }
  float y(std::size_t i) const { return y_[i]; }
  float h(std::size_t i) const { return h_[i]; }
  // Normalised weights (valid after normalize(); observe() normalises).
  const std::vector<double>& weights() const { return w_; }
  double log_weight(std::size_t i) const { return static_cast<double>(loglik_[i]) + off_[i]; }
  double effective_sample_size() const { return ess_; }
  std::size_t resample_count() const { return resample_count_; }
  std::size_t readings_fused() const { return fused_; }
  std::size_t replay_length() const { return history_.size(); }

  Estimate estimate() const;
  // Posterior mass within radius_m (lateral) of p.
  double mass_within(const Pose2& p, double radius_m) const;
  // n points drawn systematically from the posterior, duplicates merged (weights sum to 1).
  std::vector<CloudPoint> downsample(std::size_t n, Rng& rng) const;

  // Expected signal of particle i at gantry pose p (table lookup).
  float expected(std::size_t i, const Pose2& p, model::SignalKind kind) const;
  const SignalTables& tables() const { return *tables_; }
  const FilterConfig& config() const { return config_; }
  double threshold(model::SignalKind kind) const;

 private:
  struct Channel {  // gain-marginalisation statistics for one signal
    std::vector<float> q, p, a, l;
  };
  struct HistoryEntry {
    float gx, gy, z, w;
    model::SignalKind kind;
  };
  struct Arrays;  // view used by the kernels

  void set_distal_index(std::size_t i);
  void record(const HistoryEntry& e, ReadingMode mode);
  void accumulate(const HistoryEntry& e, std::size_t begin, std::size_t end, float* x, float* y,
                  const std::int32_t* row, const float* frac, float* loglik, Channel* channels);
  Channel* channel_of(model::SignalKind kind, std::vector<Channel>& channels);
  void init_channels(std::vector<Channel>& channels, std::size_t n) const;
  void metropolis(Rng& rng);
  void jitter(Rng& rng);
  bool clamp_h(float& h) const;

  FilterConfig config_;
  std::shared_ptr<const SignalTables> tables_;
  std::vector<float> x_, y_, h_, frac_, loglik_;
  std::vector<std::int32_t> row_;
  std::vector<float> off_;
  std::vector<double> w_;
  std::vector<Channel> channels_;  // [current, voltage] when gain is marginalised, else empty
  std::vector<HistoryEntry> history_;  // what rejuvenation replays (on-move samples binned)
  std::size_t fused_{0};               // readings fused (every sample counted)
  bool bin_open_{false};
  float bin_x0_{0.0f}, bin_y0_{0.0f};
  double bin_w_{0.0}, bin_wx_{0.0}, bin_wy_{0.0}, bin_wz_{0.0};
  std::vector<float> scratch_;
  std::vector<std::uint32_t> ancestors_;
  double ess_{0.0};
  bool resampled_once_{false};
  std::size_t resample_count_{0};
  std::vector<double> planes_;
  // Proposal buffers for Metropolis (kept to avoid reallocating).
  std::vector<float> px_, py_, ph_, pfrac_, plog_;
  std::vector<std::int32_t> prow_;
  std::vector<Channel> pchannels_;
};

}  // namespace ipt::estimator
