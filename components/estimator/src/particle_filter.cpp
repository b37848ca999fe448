#include "ipt/estimator/particle_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "fast_math.hpp"

// x86-64: an AVX2 clone is chosen at load time where the CPU has it (same IEEE operations per
// element, so the same bits as the baseline clone: no FMA contraction in ISO C++ mode).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define IPT_HOT_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define IPT_HOT_CLONES
#endif

namespace ipt::estimator {

using model::SignalKind;

// ---------------------------------------------------------------------------------------------
// Names

DistalMode parse_distal_mode(const std::string& t) {
  if (t == "fixed") return DistalMode::kFixed;
  if (t == "planes") return DistalMode::kPlanes;
  if (t == "continuous") return DistalMode::kContinuous;
  throw std::invalid_argument("distal mode '" + t + "': expected fixed, planes or continuous");
}
LikelihoodKind parse_likelihood_kind(const std::string& t) {
  if (t == "gaussian") return LikelihoodKind::kGaussian;
  if (t == "student_t") return LikelihoodKind::kStudentT;
  throw std::invalid_argument("likelihood '" + t + "': expected gaussian or student_t");
}
ResamplingPolicy parse_resampling_policy(const std::string& t) {
  if (t == "never") return ResamplingPolicy::kNever;
  if (t == "once_above_threshold") return ResamplingPolicy::kOnceAboveThreshold;
  if (t == "ess") return ResamplingPolicy::kEss;
  throw std::invalid_argument("resampling policy '" + t +
                              "': expected never, once_above_threshold or ess");
}
MoveStep parse_move_step(const std::string& t) {
  if (t == "none") return MoveStep::kNone;
  if (t == "jitter") return MoveStep::kJitter;
  if (t == "metropolis") return MoveStep::kMetropolis;
  throw std::invalid_argument("move step '" + t + "': expected none, jitter or metropolis");
}
InitLayout parse_init_layout(const std::string& t) {
  if (t == "uniform") return InitLayout::kUniform;
  if (t == "low_discrepancy") return InitLayout::kLowDiscrepancy;
  throw std::invalid_argument("init layout '" + t + "': expected uniform or low_discrepancy");
}
const char* to_string(DistalMode v) {
  switch (v) {
    case DistalMode::kFixed: return "fixed";
    case DistalMode::kPlanes: return "planes";
    case DistalMode::kContinuous: return "continuous";
  }
  return "?";
}
const char* to_string(LikelihoodKind v) {
  return v == LikelihoodKind::kGaussian ? "gaussian" : "student_t";
}
const char* to_string(ResamplingPolicy v) {
  switch (v) {
    case ResamplingPolicy::kNever: return "never";
    case ResamplingPolicy::kOnceAboveThreshold: return "once_above_threshold";
    case ResamplingPolicy::kEss: return "ess";
  }
  return "?";
}
const char* to_string(MoveStep v) {
  switch (v) {
    case MoveStep::kNone: return "none";
    case MoveStep::kJitter: return "jitter";
    case MoveStep::kMetropolis: return "metropolis";
  }
  return "?";
}
const char* to_string(InitLayout v) {
  return v == InitLayout::kUniform ? "uniform" : "low_discrepancy";
}

// ---------------------------------------------------------------------------------------------
// Types

double distance_m(const Pose2& a, const Pose2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

Pose2 Workspace::clamp(const Pose2& p) const {
  return {std::clamp(p.x_m, 0.0, size_x_m), std::clamp(p.y_m, 0.0, size_y_m)};
}
double Workspace::diagonal_m() const { return std::hypot(size_x_m, size_y_m); }

// ---------------------------------------------------------------------------------------------
// Config

namespace {

template <class T>
[[noreturn]] void reject(const std::string& field, T value, const std::string& expected) {
  std::ostringstream msg;
  msg << "filter config: " << field << " = " << value << ", expected " << expected;
  throw std::invalid_argument(msg.str());
}

}  // namespace

void validate(const FilterConfig& c) {
  if (!(c.workspace.size_x_m > 0.0)) reject("workspace x", c.workspace.size_x_m, "> 0 m");
  if (!(c.workspace.size_y_m > 0.0)) reject("workspace y", c.workspace.size_y_m, "> 0 m");
  if (c.particles < 1 || c.particles > 50'000'000) reject("particles", c.particles, "1..5e7");
  if (c.distal_mode == DistalMode::kFixed) {
    if (!(c.distal_m > 0.0)) reject("distal_m", c.distal_m, "> 0 m");
  } else {
    if (!(c.distal_lo_m > 0.0 && c.distal_hi_m > c.distal_lo_m)) {
      reject("distal range hi", c.distal_hi_m, "> distal lo > 0 m");
    }
    if (c.distal_mode == DistalMode::kPlanes && (c.distal_planes < 2 || c.distal_planes > 256)) {
      reject("distal_planes", c.distal_planes, "2..256");
    }
  }
  if (!(c.student_nu >= 1.0)) reject("student_nu", c.student_nu, ">= 1");
  if (!(c.temper > 0.0 && c.temper <= 1.0)) reject("temper", c.temper, "in (0, 1]");
  if (!(c.gain_prior_sigma >= 0.0 && c.gain_prior_sigma <= 1.0)) {
    reject("gain_prior_sigma", c.gain_prior_sigma, "in [0, 1]");
  }
  if (c.gain_prior_sigma > 0.0 && c.likelihood != LikelihoodKind::kGaussian) {
    reject("likelihood", to_string(c.likelihood),
           "gaussian when gain_prior_sigma > 0 (the gain is marginalised in closed form)");
  }
  if (!(c.ess_threshold > 0.0 && c.ess_threshold <= 1.0)) {
    reject("ess_threshold", c.ess_threshold, "in (0, 1]");
  }
  if (!(c.ess_threshold_on_move >= 0.0 && c.ess_threshold_on_move <= 1.0)) {
    reject("ess_threshold_on_move", c.ess_threshold_on_move, "in [0, 1]");
  }
  if (!(c.threshold_fraction > 0.0 && c.threshold_fraction < 1.0)) {
    reject("threshold_fraction", c.threshold_fraction, "in (0, 1)");
  }
  if (c.move_sweeps < 1 || c.move_sweeps > 64) reject("move_sweeps", c.move_sweeps, "1..64");
  if (!(c.jitter_factor > 0.0)) reject("jitter_factor", c.jitter_factor, "> 0");
  if (!(c.min_move_scale_m > 0.0)) reject("min_move_scale_m", c.min_move_scale_m, "> 0 m");
  if (!(c.mode_radius_m > 0.0)) reject("mode_radius_m", c.mode_radius_m, "> 0 m");
  if (!(c.replay_bin_m >= 0.0 && c.replay_bin_m <= 0.05)) {
    reject("replay_bin_m", c.replay_bin_m, "in [0, 0.05] m");
  }
}

SignalTableSpec table_spec_for(const FilterConfig& c, double lateral_max_m) {
  SignalTableSpec spec;
  spec.lateral_max_m = lateral_max_m;
  switch (c.distal_mode) {
    case DistalMode::kFixed:
      spec.distal_lo_m = spec.distal_hi_m = c.distal_m;
      break;
    case DistalMode::kPlanes:
      // Rows exactly on the planes: a plane's particles interpolate nothing in h.
      spec.distal_lo_m = c.distal_lo_m;
      spec.distal_hi_m = c.distal_hi_m;
      spec.distal_step_m = (c.distal_hi_m - c.distal_lo_m) / (c.distal_planes - 1);
      break;
    case DistalMode::kContinuous:
      spec.distal_lo_m = c.distal_lo_m;
      spec.distal_hi_m = c.distal_hi_m;
      spec.distal_step_m = 0.0025;
      break;
  }
  return spec;
}

// ---------------------------------------------------------------------------------------------
// Kernels

namespace {

enum Lik { kGauss, kStudent, kGain };

struct KernelParams {
  const float* table;
  std::int32_t stride;
  float inv_step;
  float u_max;
  float gx, gy, z;
  float w;              // temper / sigma^2
  float half_w;
  float w_over_nu;
  float student_scale;  // temper * (nu + 1) / 2
};

// Expected signal of particles [0, n) at the gantry pose, into e. The table lookups are gathers,
// so this pass stays scalar on baseline x86-64; the likelihood pass after it vectorises.

template <bool kFixed>
IPT_HOT_CLONES void lookup_pass(const KernelParams& k, std::size_t n, const float* __restrict x,
                 const float* __restrict y, const std::int32_t* __restrict row,
                 const float* __restrict frac, float* __restrict e) {
  const float* __restrict table = k.table;
  for (std::size_t i = 0; i < n; ++i) {
    const float dx = x[i] - k.gx;
    const float dy = y[i] - k.gy;
    float u = (dx * dx + dy * dy) * k.inv_step;
    u = u < k.u_max ? u : k.u_max;
    const auto j = static_cast<std::int32_t>(u);
    const float t = u - static_cast<float>(j);
    const float* c = table + (kFixed ? 0 : row[i]) + j;
    float v = c[0] + t * (c[1] - c[0]);
    if (!kFixed) {
      const float hi = c[k.stride] + t * (c[k.stride + 1] - c[k.stride]);
      v += frac[i] * (hi - v);
    }
    e[i] = v;
  }
}

// One reading into loglik (and the gain statistics) of particles [0, n), given their expected
// signals. No branches, no calls: vectorised by the compiler.
template <int kLik>
IPT_HOT_CLONES void likelihood_pass(const KernelParams& k, std::size_t n, const float* __restrict e,
                     float* __restrict loglik, float* __restrict q, float* __restrict p,
                     float* __restrict a, float* __restrict l) {
  for (std::size_t i = 0; i < n; ++i) {
    const float d = k.z - e[i];
    if constexpr (kLik == kGauss) {
      loglik[i] -= k.half_w * d * d;
    } else if constexpr (kLik == kStudent) {
      loglik[i] -= k.student_scale * detail::fast_log(1.0f + d * d * k.w_over_nu);
    } else {
      // Unknown gain g ~ N(1, tau^2): z = g e + noise. With residual d = z - e the marginal is
      // -0.5 (Q - P^2 / A) - 0.5 log A, Q = sum w d^2, P = sum w e d, A = 1/tau^2 + sum w e^2.
      // Residual form keeps float precision (Q and P stay small for good particles).
      const float qn = q[i] + k.w * d * d;
      const float pn = p[i] + k.w * e[i] * d;
      const float an = a[i] + k.w * e[i] * e[i];
      const float ln = -0.5f * (qn - pn * pn / an) - 0.5f * detail::fast_log(an);
      loglik[i] += ln - l[i];
      q[i] = qn;
      p[i] = pn;
      a[i] = an;
      l[i] = ln;
    }
  }
}

// Blocks keep the scratch in L1 between the two passes.
constexpr std::size_t kBlock = 512;

template <bool kFixed, int kLik>
void kernel(const KernelParams& k, std::size_t n, const float* x, const float* y,
            const std::int32_t* row, const float* frac, float* loglik, float* q, float* p,
            float* a, float* l) {
  alignas(64) float e[kBlock];
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t m = n - b < kBlock ? n - b : kBlock;
    lookup_pass<kFixed>(k, m, x + b, y + b, row + b, frac + b, e);
    if constexpr (kLik == kGain) {
      likelihood_pass<kLik>(k, m, e, loglik + b, q + b, p + b, a + b, l + b);
    } else {
      likelihood_pass<kLik>(k, m, e, loglik + b, nullptr, nullptr, nullptr, nullptr);
    }
  }
}

using KernelFn = void (*)(const KernelParams&, std::size_t, const float*, const float*,
                          const std::int32_t*, const float*, float*, float*, float*, float*,
                          float*);

KernelFn pick_kernel(bool fixed, int lik) {
  if (fixed) {
    if (lik == kGauss) return kernel<true, kGauss>;
    if (lik == kStudent) return kernel<true, kStudent>;
    return kernel<true, kGain>;
  }
  if (lik == kGauss) return kernel<false, kGauss>;
  if (lik == kStudent) return kernel<false, kStudent>;
  return kernel<false, kGain>;
}

// Randomly shifted Kronecker (R_d) sequence in [0,1)^d: low discrepancy for any N.
struct Kronecker {
  double alpha[3]{};
  double shift[3]{};
  int dims{2};
  Kronecker(int d, Rng& rng) : dims(d) {
    // phi_d is the unique positive root of x^(d+1) = x + 1.
    const double phi = d == 2 ? 1.32471795724474602596 : 1.22074408460575947536;
    double inv = 1.0;
    for (int k = 0; k < d; ++k) {
      inv /= phi;
      alpha[k] = inv;
      shift[k] = uniform01(rng);
    }
  }
  double at(std::size_t i, int k) const {
    const double v = shift[k] + alpha[k] * static_cast<double>(i + 1);
    return v - std::floor(v);
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Filter

ParticleFilter::ParticleFilter(const FilterConfig& config, std::shared_ptr<const SignalTables> tables)
    : config_(config), tables_(std::move(tables)) {
  validate(config_);
  if (!tables_) throw std::invalid_argument("particle filter: no signal tables");
  const SignalTable& t = tables_->current;
  const double lo = config_.distal_mode == DistalMode::kFixed ? config_.distal_m : config_.distal_lo_m;
  const double hi = config_.distal_mode == DistalMode::kFixed ? config_.distal_m : config_.distal_hi_m;
  if (lo < t.distal_lo_m() - 1e-9 || hi > t.distal_hi_m() + 1e-9 ||
      (config_.distal_mode == DistalMode::kFixed) != t.fixed_distal()) {
    std::ostringstream msg;
    msg << "particle filter: signal tables cover h in [" << t.distal_lo_m() << ", "
        << t.distal_hi_m() << "] m but the filter needs [" << lo << ", " << hi << "] m ("
        << to_string(config_.distal_mode) << ")";
    throw std::invalid_argument(msg.str());
  }
}

void ParticleFilter::init_channels(std::vector<Channel>& channels, std::size_t n) const {
  channels.clear();
  if (config_.gain_prior_sigma <= 0.0) return;
  const float a0 = static_cast<float>(1.0 / (config_.gain_prior_sigma * config_.gain_prior_sigma));
  const float l0 = -0.5f * std::log(a0);
  channels.resize(2);
  for (Channel& c : channels) {
    c.q.assign(n, 0.0f);
    c.p.assign(n, 0.0f);
    c.a.assign(n, a0);
    c.l.assign(n, l0);
  }
}

ParticleFilter::Channel* ParticleFilter::channel_of(SignalKind kind, std::vector<Channel>& channels) {
  if (channels.empty()) return nullptr;
  return &channels[kind == SignalKind::kInputCurrent ? 0 : 1];
}

void ParticleFilter::set_distal_index(std::size_t i) {
  const DistalIndex d = tables_->current.locate(h_[i]);
  row_[i] = d.row_offset;
  frac_[i] = d.frac;
}

void ParticleFilter::initialize(Rng& rng) {
  const std::size_t n = static_cast<std::size_t>(config_.particles);
  const Workspace& ws = config_.workspace;
  x_.resize(n);
  y_.resize(n);
  h_.resize(n);
  row_.resize(n);
  frac_.resize(n);
  loglik_.assign(n, 0.0f);
  off_.assign(n, 0.0f);
  w_.assign(n, 1.0 / static_cast<double>(n));
  ess_ = static_cast<double>(n);
  history_.clear();
  fused_ = 0;
  bin_open_ = false;
  resampled_once_ = false;
  resample_count_ = 0;
  planes_.clear();
  init_channels(channels_, n);

  const bool lowdisc = config_.init == InitLayout::kLowDiscrepancy;
  switch (config_.distal_mode) {
    case DistalMode::kFixed: {
      Kronecker seq(2, rng);
      for (std::size_t i = 0; i < n; ++i) {
        x_[i] = static_cast<float>(ws.size_x_m * (lowdisc ? seq.at(i, 0) : uniform01(rng)));
        y_[i] = static_cast<float>(ws.size_y_m * (lowdisc ? seq.at(i, 1) : uniform01(rng)));
        h_[i] = static_cast<float>(config_.distal_m);
      }
      break;
    }
    case DistalMode::kPlanes: {
      const int planes = config_.distal_planes;
      for (int k = 0; k < planes; ++k) {
        planes_.push_back(config_.distal_lo_m +
                          (config_.distal_hi_m - config_.distal_lo_m) * k / (planes - 1));
      }
      // Plane k holds particles k, k + P, k + 2P, ...: an even split.
      std::vector<Kronecker> seqs;
      for (int k = 0; k < planes; ++k) seqs.emplace_back(2, rng);
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t k = i % planes;
        const std::size_t m = i / planes;
        x_[i] = static_cast<float>(ws.size_x_m * (lowdisc ? seqs[k].at(m, 0) : uniform01(rng)));
        y_[i] = static_cast<float>(ws.size_y_m * (lowdisc ? seqs[k].at(m, 1) : uniform01(rng)));
        h_[i] = static_cast<float>(planes_[k]);
      }
      break;
    }
    case DistalMode::kContinuous: {
      Kronecker seq(3, rng);
      const double span = config_.distal_hi_m - config_.distal_lo_m;
      for (std::size_t i = 0; i < n; ++i) {
        x_[i] = static_cast<float>(ws.size_x_m * (lowdisc ? seq.at(i, 0) : uniform01(rng)));
        y_[i] = static_cast<float>(ws.size_y_m * (lowdisc ? seq.at(i, 1) : uniform01(rng)));
        h_[i] = static_cast<float>(config_.distal_lo_m + span * (lowdisc ? seq.at(i, 2) : uniform01(rng)));
      }
      break;
    }
  }
  for (std::size_t i = 0; i < n; ++i) set_distal_index(i);
}

void ParticleFilter::accumulate(const HistoryEntry& e, std::size_t begin, std::size_t end,
                                float* x, float* y, const std::int32_t* row, const float* frac,
                                float* loglik, Channel* channels) {
  const SignalTable& t = tables_->of(e.kind);
  KernelParams k{};
  k.table = t.data();
  k.stride = t.stride();
  k.inv_step = t.inv_step_r2();
  k.u_max = t.u_max();
  k.gx = e.gx;
  k.gy = e.gy;
  k.z = e.z;
  k.w = e.w;
  k.half_w = 0.5f * e.w;
  k.w_over_nu = e.w / static_cast<float>(config_.student_nu);
  k.student_scale =
      static_cast<float>(config_.temper * 0.5 * (config_.student_nu + 1.0));
  int lik = kGauss;
  if (config_.gain_prior_sigma > 0.0) {
    lik = kGain;
  } else if (config_.likelihood == LikelihoodKind::kStudentT) {
    lik = kStudent;
    // The Student-t's tempering is its scale; its width comes from sigma alone.
    k.w_over_nu = e.w / static_cast<float>(config_.temper * config_.student_nu);
  }
  const std::size_t n = end - begin;
  float* q = nullptr;
  float* p = nullptr;
  float* a = nullptr;
  float* l = nullptr;
  if (lik == kGain) {
    Channel& c = channels[e.kind == SignalKind::kInputCurrent ? 0 : 1];
    q = c.q.data() + begin;
    p = c.p.data() + begin;
    a = c.a.data() + begin;
    l = c.l.data() + begin;
  }
  pick_kernel(t.fixed_distal(), lik)(k, n, x + begin, y + begin, row + begin, frac + begin,
                                     loglik + begin, q, p, a, l);
}

void ParticleFilter::update(const Pose2& pose, SignalKind kind, double value, double sigma,
                            ReadingMode mode) {
  if (!(sigma > 0.0) || !std::isfinite(value)) {
    std::ostringstream msg;
    msg << "particle filter update: "
        << (kind == SignalKind::kInputCurrent ? "current" : "voltage") << " value " << value
        << " sigma " << sigma << " (expected finite value, sigma > 0)";
    throw std::invalid_argument(msg.str());
  }
  const HistoryEntry e{static_cast<float>(pose.x_m), static_cast<float>(pose.y_m),
                       static_cast<float>(value), static_cast<float>(config_.temper / (sigma * sigma)),
                       kind};
  accumulate(e, 0, size(), x_.data(), y_.data(), row_.data(), frac_.data(), loglik_.data(),
             channels_.data());
  ++fused_;
  record(e, mode);
}

void ParticleFilter::record(const HistoryEntry& e, ReadingMode mode) {
  const bool binnable = mode == ReadingMode::kOnMove && config_.replay_bin_m > 0.0;
  if (bin_open_) {
    const float dx = e.gx - bin_x0_, dy = e.gy - bin_y0_;
    const bool fits = binnable && history_.back().kind == e.kind &&
                      dx * dx + dy * dy <= config_.replay_bin_m * config_.replay_bin_m;
    if (fits) {
      bin_w_ += e.w;
      bin_wx_ += static_cast<double>(e.w) * e.gx;
      bin_wy_ += static_cast<double>(e.w) * e.gy;
      bin_wz_ += static_cast<double>(e.w) * e.z;
      HistoryEntry& b = history_.back();
      b.gx = static_cast<float>(bin_wx_ / bin_w_);
      b.gy = static_cast<float>(bin_wy_ / bin_w_);
      b.z = static_cast<float>(bin_wz_ / bin_w_);
      b.w = static_cast<float>(bin_w_);
      return;
    }
    bin_open_ = false;
  }
  history_.push_back(e);
  if (binnable) {
    bin_open_ = true;
    bin_x0_ = e.gx;
    bin_y0_ = e.gy;
    bin_w_ = e.w;
    bin_wx_ = static_cast<double>(e.w) * e.gx;
    bin_wy_ = static_cast<double>(e.w) * e.gy;
    bin_wz_ = static_cast<double>(e.w) * e.z;
  }
}

namespace {

// lw = loglik + offset; returns max(lw). Eight lanes with a branch-free select (a plain float max
// reduction stays scalar without -ffinite-math-only).
IPT_HOT_CLONES float log_weights_and_max(const float* __restrict ll, const float* __restrict off,
                                         float* __restrict lw, std::size_t n) {
  float lane[8];
  for (float& v : lane) v = -std::numeric_limits<float>::max();
  std::size_t j = 0;
  for (; j + 8 <= n; j += 8) {
    for (int k = 0; k < 8; ++k) {
      const float v = ll[j + k] + off[j + k];
      lw[j + k] = v;
      lane[k] = detail::select(v > lane[k], v, lane[k]);
    }
  }
  for (; j < n; ++j) {
    lw[j] = ll[j] + off[j];
    lane[0] = std::max(lane[0], lw[j]);
  }
  float m = lane[0];
  for (int k = 1; k < 8; ++k) m = std::max(m, lane[k]);
  return m;
}

// lw = exp(lw - m) in place; returns the sum in fixed-order partial sums (the same on every run).
IPT_HOT_CLONES double exp_and_sum(float* __restrict lw, float m, std::size_t n) {
  double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    for (int k = 0; k < 8; ++k) {
      const float e = detail::fast_exp(lw[i + k] - m);
      lw[i + k] = e;
      s[k] += e;
    }
  }
  double tail = 0.0;
  for (; i < n; ++i) {
    lw[i] = detail::fast_exp(lw[i] - m);
    tail += lw[i];
  }
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7])) + tail;
}

// w = lw * inv (double); returns sum w^2.
IPT_HOT_CLONES double scale_and_square_sum(const float* __restrict lw, double inv,
                                           double* __restrict w, std::size_t n) {
  double s2[4] = {0.0, 0.0, 0.0, 0.0};
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    for (int k = 0; k < 4; ++k) {
      w[i + k] = lw[i + k] * inv;
      s2[k] += w[i + k] * w[i + k];
    }
  }
  for (; i < n; ++i) {
    w[i] = lw[i] * inv;
    s2[0] += w[i] * w[i];
  }
  return (s2[0] + s2[1]) + (s2[2] + s2[3]);
}

}  // namespace

void ParticleFilter::normalize() {
  const std::size_t n = size();
  if (n == 0) return;
  scratch_.resize(n);
  float* lw = scratch_.data();
  const float m = log_weights_and_max(loglik_.data(), off_.data(), lw, n);
  const double total = exp_and_sum(lw, m, n);
  ess_ = 1.0 / scale_and_square_sum(lw, 1.0 / total, w_.data(), n);
}

void ParticleFilter::resample(ResamplingScheme scheme, Rng& rng) {
  const std::size_t n = size();
  resample_indices(scheme, w_.data(), n, n, rng, ancestors_);
  const std::uint32_t* a = ancestors_.data();
  auto gather = [&](auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    std::vector<T> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = v[a[i]];
    v.swap(out);
  };
  gather(x_);
  gather(y_);
  gather(h_);
  gather(row_);
  gather(frac_);
  gather(loglik_);
  for (Channel& c : channels_) {
    gather(c.q);
    gather(c.p);
    gather(c.a);
    gather(c.l);
  }
  for (std::size_t i = 0; i < n; ++i) off_[i] = -loglik_[i];
  std::fill(w_.begin(), w_.end(), 1.0 / static_cast<double>(n));
  ess_ = static_cast<double>(n);
  ++resample_count_;
}

bool ParticleFilter::clamp_h(float& h) const {
  if (config_.distal_mode != DistalMode::kContinuous) return true;
  return h >= config_.distal_lo_m && h <= config_.distal_hi_m;
}

void ParticleFilter::rejuvenate(Rng& rng) {
  switch (config_.move) {
    case MoveStep::kNone: return;
    case MoveStep::kJitter: jitter(rng); return;
    case MoveStep::kMetropolis: metropolis(rng); return;
  }
}

namespace {

struct Spread {
  double global_xy{0.0};
  double global_h{0.0};
  double mode_xy{0.0};
  double mode_h{0.0};
};

// Unweighted (just after resampling every weight is equal) spreads: global and around the
// highest-likelihood particle.
Spread spreads(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& h,
               const std::vector<float>& loglik, double radius) {
  Spread s;
  const std::size_t n = x.size();
  if (n == 0) return s;
  double mx = 0, my = 0, mh = 0;
  std::size_t best = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
    mh += h[i];
    if (loglik[i] > loglik[best]) best = i;
  }
  mx /= n;
  my /= n;
  mh /= n;
  double vx = 0, vy = 0, vh = 0;
  for (std::size_t i = 0; i < n; ++i) {
    vx += (x[i] - mx) * (x[i] - mx);
    vy += (y[i] - my) * (y[i] - my);
    vh += (h[i] - mh) * (h[i] - mh);
  }
  s.global_xy = std::sqrt((vx + vy) / (2.0 * n));
  s.global_h = std::sqrt(vh / n);
  double cx = x[best], cy = y[best];
  const double r2 = radius * radius;
  double sx = 0, sy = 0, sh = 0;
  std::size_t cnt = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - cx, dy = y[i] - cy;
    if (dx * dx + dy * dy < r2) {
      sx += x[i];
      sy += y[i];
      sh += h[i];
      ++cnt;
    }
  }
  if (cnt > 1) {
    cx = sx / cnt;
    cy = sy / cnt;
    const double ch = sh / cnt;
    double v = 0, w = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = x[i] - cx, dy = y[i] - cy;
      if (dx * dx + dy * dy < r2) {
        v += dx * dx + dy * dy;
        w += (h[i] - ch) * (h[i] - ch);
      }
    }
    s.mode_xy = std::sqrt(v / (2.0 * cnt));
    s.mode_h = std::sqrt(w / cnt);
  }
  return s;
}

}  // namespace

void ParticleFilter::jitter(Rng& rng) {
  const Spread s = spreads(x_, y_, h_, loglik_, config_.mode_radius_m);
  const double b = std::max(config_.jitter_factor * s.mode_xy, config_.min_move_scale_m);
  const double bh = std::max(config_.jitter_factor * s.mode_h, 0.5 * config_.min_move_scale_m);
  const Workspace& ws = config_.workspace;
  NormalPairs normal(rng);
  for (std::size_t i = 0; i < size(); ++i) {
    const double nx = normal(), ny = normal();
    x_[i] = static_cast<float>(std::clamp(x_[i] + b * nx, 0.0, ws.size_x_m));
    y_[i] = static_cast<float>(std::clamp(y_[i] + b * ny, 0.0, ws.size_y_m));
    if (config_.distal_mode == DistalMode::kContinuous) {
      const double nh = normal();
      h_[i] = static_cast<float>(
          std::clamp(h_[i] + bh * nh, config_.distal_lo_m, config_.distal_hi_m));
      set_distal_index(i);
    }
  }
}

void ParticleFilter::metropolis(Rng& rng) {
  const std::size_t n = size();
  if (history_.empty() || n == 0) return;
  const Spread s = spreads(x_, y_, h_, loglik_, config_.mode_radius_m);
  const double floor_xy = config_.min_move_scale_m;
  const double hi = std::max(0.5 * s.global_xy, floor_xy);
  const double lo = std::min(hi, std::max(0.5 * s.mode_xy, floor_xy));
  const double hi_h = std::max(0.5 * s.global_h, 0.5 * floor_xy);
  const double lo_h = std::min(hi_h, std::max(0.5 * s.mode_h, 0.5 * floor_xy));
  const bool move_h = config_.distal_mode == DistalMode::kContinuous;
  const Workspace& ws = config_.workspace;

  px_.resize(n);
  py_.resize(n);
  ph_.resize(n);
  prow_.resize(n);
  pfrac_.resize(n);
  plog_.resize(n);
  std::vector<unsigned char> valid(n);
  NormalPairs normal(rng);
  const int sweeps = config_.move_sweeps;
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    // Coarse to fine: the first sweeps hop within a wide posterior, the last ones polish a
    // narrow mode (a multimodal cloud has both scales at once).
    const double f = sweeps > 1 ? static_cast<double>(sweep) / (sweeps - 1) : 1.0;
    const double scale = hi * std::pow(lo / hi, f);
    const double scale_h = hi_h * std::pow(lo_h / hi_h, f);
    for (std::size_t i = 0; i < n; ++i) {
      const double nx = normal(), ny = normal();
      const double nh = move_h ? normal() : 0.0;
      px_[i] = static_cast<float>(x_[i] + scale * nx);
      py_[i] = static_cast<float>(y_[i] + scale * ny);
      ph_[i] = static_cast<float>(h_[i] + scale_h * nh);
      valid[i] = ws.contains(px_[i], py_[i]) && clamp_h(ph_[i]);
      if (!valid[i]) ph_[i] = h_[i];
      const DistalIndex d = tables_->current.locate(ph_[i]);
      prow_[i] = d.row_offset;
      pfrac_[i] = d.frac;
    }
    std::fill(plog_.begin(), plog_.end(), 0.0f);
    init_channels(pchannels_, n);
    for (const HistoryEntry& e : history_) {
      accumulate(e, 0, n, px_.data(), py_.data(), prow_.data(), pfrac_.data(), plog_.data(),
                 pchannels_.data());
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double u = uniform01(rng);
      if (!valid[i]) continue;
      if (std::log(1.0 - u) < static_cast<double>(plog_[i]) - loglik_[i]) {
        x_[i] = px_[i];
        y_[i] = py_[i];
        h_[i] = ph_[i];
        row_[i] = prow_[i];
        frac_[i] = pfrac_[i];
        // Keep the weight (uniform after resampling): the offset follows the new likelihood.
        off_[i] -= plog_[i] - loglik_[i];
        loglik_[i] = plog_[i];
        for (std::size_t c = 0; c < channels_.size(); ++c) {
          channels_[c].q[i] = pchannels_[c].q[i];
          channels_[c].p[i] = pchannels_[c].p[i];
          channels_[c].a[i] = pchannels_[c].a[i];
          channels_[c].l[i] = pchannels_[c].l[i];
        }
      }
    }
  }
}

double ParticleFilter::threshold(SignalKind kind) const {
  const SignalTable& t = tables_->of(kind);
  return t.floor() + config_.threshold_fraction * (t.peak() - t.floor());
}

bool ParticleFilter::observe(const Pose2& pose, const SignalValues& values, ReadingMode mode,
                             Rng& rng) {
  bool above = false;
  if (values.input_current_a) {
    update(pose, SignalKind::kInputCurrent, *values.input_current_a, values.current_sigma_a, mode);
    above = above || *values.input_current_a > threshold(SignalKind::kInputCurrent);
  }
  if (values.rectified_voltage_v) {
    update(pose, SignalKind::kRectifiedVoltage, *values.rectified_voltage_v, values.voltage_sigma_v,
           mode);
    above = above || *values.rectified_voltage_v > threshold(SignalKind::kRectifiedVoltage);
  }
  normalize();
  bool fire = false;
  switch (config_.resampling) {
    case ResamplingPolicy::kNever: break;
    case ResamplingPolicy::kOnceAboveThreshold:
      fire = !resampled_once_ && above;
      break;
    case ResamplingPolicy::kEss: {
      const double f = mode == ReadingMode::kSettled ? config_.ess_threshold
                                                     : config_.ess_threshold_on_move;
      fire = ess_ < f * static_cast<double>(size());
      break;
    }
  }
  if (!fire) return false;
  resample(config_.scheme, rng);
  resampled_once_ = true;
  rejuvenate(rng);
  normalize();
  return true;
}

float ParticleFilter::expected(std::size_t i, const Pose2& p, SignalKind kind) const {
  const float dx = x_[i] - static_cast<float>(p.x_m);
  const float dy = y_[i] - static_cast<float>(p.y_m);
  return tables_->of(kind).lookup(dx * dx + dy * dy, DistalIndex{row_[i], frac_[i]});
}

double ParticleFilter::mass_within(const Pose2& p, double radius_m) const {
  const double r2 = radius_m * radius_m;
  double m = 0.0;
  for (std::size_t i = 0; i < size(); ++i) {
    const double dx = x_[i] - p.x_m, dy = y_[i] - p.y_m;
    if (dx * dx + dy * dy <= r2) m += w_[i];
  }
  return m;
}

Estimate ParticleFilter::estimate() const {
  Estimate e;
  const std::size_t n = size();
  if (n == 0) return e;
  std::size_t best = 0;
  double mx = 0, my = 0, mh = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (w_[i] > w_[best]) best = i;
    mx += w_[i] * x_[i];
    my += w_[i] * y_[i];
    mh += w_[i] * h_[i];
  }
  double vx = 0, vy = 0, vh = 0;
  for (std::size_t i = 0; i < n; ++i) {
    vx += w_[i] * (x_[i] - mx) * (x_[i] - mx);
    vy += w_[i] * (y_[i] - my) * (y_[i] - my);
    vh += w_[i] * (h_[i] - mh) * (h_[i] - mh);
  }
  e.best = {x_[best], y_[best]};
  e.best_h_m = h_[best];
  e.mean = {mx, my};
  e.mean_h_m = mh;
  e.spread_m = std::sqrt(std::max(0.0, (vx + vy) / 2.0));
  e.spread_h_m = std::sqrt(std::max(0.0, vh));
  e.effective_sample_size = ess_;

  // Mean shift from the best particle: the estimate of the dominant mode.
  const double r2 = config_.mode_radius_m * config_.mode_radius_m;
  double cx = x_[best], cy = y_[best], ch = h_[best], mass = w_[best];
  for (int it = 0; it < 4; ++it) {
    double sw = 0, sx = 0, sy = 0, sh = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = x_[i] - cx, dy = y_[i] - cy;
      if (dx * dx + dy * dy <= r2) {
        sw += w_[i];
        sx += w_[i] * x_[i];
        sy += w_[i] * y_[i];
        sh += w_[i] * h_[i];
      }
    }
    if (sw <= 0.0) break;
    cx = sx / sw;
    cy = sy / sw;
    ch = sh / sw;
    mass = sw;
  }
  double v = 0, sw = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x_[i] - cx, dy = y_[i] - cy;
    if (dx * dx + dy * dy <= r2) {
      v += w_[i] * (dx * dx + dy * dy);
      sw += w_[i];
    }
  }
  e.mode = {cx, cy};
  e.mode_h_m = ch;
  e.mode_mass = mass;
  e.mode_spread_m = sw > 0.0 ? std::sqrt(v / (2.0 * sw)) : 0.0;

  if (!planes_.empty()) {
    e.plane_distal_m = planes_;
    e.plane_mass.assign(planes_.size(), 0.0);
    const double step = (planes_.back() - planes_.front()) / (planes_.size() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(
          std::clamp(std::lround((h_[i] - planes_.front()) / step), 0L,
                     static_cast<long>(planes_.size() - 1)));
      e.plane_mass[k] += w_[i];
    }
  }
  return e;
}

std::vector<CloudPoint> ParticleFilter::downsample(std::size_t n, Rng& rng) const {
  std::vector<CloudPoint> out;
  if (size() == 0 || n == 0) return out;
  std::vector<std::uint32_t> idx;
  resample_indices(ResamplingScheme::kSystematic, w_.data(), size(), n, rng, idx);
  const float unit = 1.0f / static_cast<float>(n);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    if (k > 0 && idx[k] == idx[k - 1]) {
      out.back().weight += unit;
    } else {
      out.push_back({x_[idx[k]], y_[idx[k]], h_[idx[k]], unit});
    }
  }
  return out;
}

}  // namespace ipt::estimator
