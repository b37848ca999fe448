// `ipt-bench update`: the filter's compute cost, single core. For each particle count, the time of
// one weight update (one reading through the lookup table into every log-weight), of one
// normalisation (log-sum-exp and ESS), and of one resampling with copy, in ns per particle.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ipt/model/signal_model.hpp"

namespace ipt::estimator::bench {

struct UpdateFigure {
  std::string what;       // e.g. "update gaussian 2D"
  std::size_t particles;
  double ns_per_particle;
  double us_per_call;
};

// min_seconds: how long each figure is measured for (the best of several repeats is kept).
std::vector<UpdateFigure> run_update(const model::SignalModel& model,
                                     const std::vector<std::size_t>& sizes, std::uint64_t seed,
                                     double min_seconds);

std::string format_update(const std::vector<UpdateFigure>& figures, std::uint64_t seed,
                          const std::string& model_name);

}  // namespace ipt::estimator::bench
