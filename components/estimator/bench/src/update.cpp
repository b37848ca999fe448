#include "ipt/estimator/bench/update.hpp"

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <memory>
#include <sstream>

#include "ipt/estimator/particle_filter.hpp"

namespace ipt::estimator::bench {

namespace {

using Clock = std::chrono::steady_clock;

// Runs `fn` repeatedly for at least min_seconds in 5 batches; returns the best batch's seconds
// per call (the least disturbed by the other jobs on a shared machine).
template <class Fn>
double time_per_call(Fn&& fn, double min_seconds) {
  fn();  // warm caches and the branch predictor
  double best = 1e300;
  for (int batch = 0; batch < 5; ++batch) {
    int calls = 0;
    const auto t0 = Clock::now();
    double elapsed = 0.0;
    do {
      fn();
      ++calls;
      elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    } while (elapsed < min_seconds / 5.0);
    best = std::min(best, elapsed / calls);
  }
  return best;
}

struct Case {
  const char* what;
  DistalMode mode;
  double gain_sigma;
  LikelihoodKind likelihood;
};

}  // namespace

std::vector<UpdateFigure> run_update(const model::SignalModel& model,
                                     const std::vector<std::size_t>& sizes, std::uint64_t seed,
                                     double min_seconds) {
  const Case cases[] = {
      {"update gaussian, 2D (paper SIS)", DistalMode::kFixed, 0.0, LikelihoodKind::kGaussian},
      {"update student-t, 2D", DistalMode::kFixed, 0.0, LikelihoodKind::kStudentT},
      {"update gain-marginal, continuous h (ours)", DistalMode::kContinuous, 0.1,
       LikelihoodKind::kGaussian},
  };
  double lo = 0.0, hi = 0.0;
  model.valid_distal_range(lo, hi);
  std::vector<UpdateFigure> out;
  for (std::size_t n : sizes) {
    for (const Case& c : cases) {
      FilterConfig fc;
      fc.particles = static_cast<int>(n);
      fc.distal_mode = c.mode;
      fc.distal_m = std::clamp(0.1975, lo, hi);
      fc.distal_lo_m = std::max(lo, 0.16);
      fc.distal_hi_m = std::min(hi, 0.30);
      fc.gain_prior_sigma = c.gain_sigma;
      fc.likelihood = c.likelihood;
      auto tables = std::make_shared<const SignalTables>(model, table_spec_for(fc, 0.6));
      ParticleFilter f(fc, tables);
      Rng rng(derive_seed(seed, n));
      f.initialize(rng);
      int k = 0;
      const double update_s = time_per_call(
          [&] {
            // Poses walk so that consecutive updates touch different table entries.
            const Pose2 p{0.2 + 0.4 * ((k * 37) % 101) / 101.0, 0.2 + 0.4 * ((k * 53) % 103) / 103.0};
            f.update(p, model::SignalKind::kInputCurrent, 0.2, 0.003);
            ++k;
          },
          min_seconds);
      out.push_back({c.what, n, update_s * 1e9 / n, update_s * 1e6});
      if (c.mode == DistalMode::kFixed && c.likelihood == LikelihoodKind::kGaussian) {
        const double norm_s = time_per_call([&] { f.normalize(); }, min_seconds);
        out.push_back({"normalise (log-sum-exp, ESS)", n, norm_s * 1e9 / n, norm_s * 1e6});
        for (ResamplingScheme s : {ResamplingScheme::kSystematic, ResamplingScheme::kMultinomial,
                                   ResamplingScheme::kResidual}) {
          // Resampling flattens the weights; restore a skewed posterior each time.
          const double rs = time_per_call(
              [&] {
                f.resample(s, rng);
                f.update({0.4, 0.4}, model::SignalKind::kInputCurrent, 0.25, 0.05);
                f.normalize();
              },
              min_seconds);
          const double extra = update_s + norm_s;
          const double net = std::max(0.0, rs - extra);
          out.push_back({std::string("resample + copy, ") + to_string(s), n, net * 1e9 / n, net * 1e6});
        }
      }
    }
  }
  return out;
}

std::string format_update(const std::vector<UpdateFigure>& figures, std::uint64_t seed,
                          const std::string& model_name) {
  std::ostringstream o;
  o << "ipt-bench update  seed " << seed << "  model " << model_name
    << "  single core, best of 5 batches\n";
  o << std::left << std::setw(44) << "operation" << std::right << std::setw(11) << "particles"
    << std::setw(12) << "ns/particle" << std::setw(14) << "us/call" << "\n";
  o << std::fixed;
  for (const UpdateFigure& f : figures) {
    o << std::left << std::setw(44) << f.what << std::right << std::setw(11) << f.particles
      << std::setprecision(2) << std::setw(12) << f.ns_per_particle << std::setprecision(1)
      << std::setw(14) << f.us_per_call << "\n";
  }
  return o.str();
}

}  // namespace ipt::estimator::bench
