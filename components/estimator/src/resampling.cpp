#include "ipt/estimator/resampling.hpp"

#include <cmath>
#include <stdexcept>

namespace ipt::estimator {

ResamplingScheme parse_resampling_scheme(const std::string& text) {
  if (text == "multinomial") return ResamplingScheme::kMultinomial;
  if (text == "systematic") return ResamplingScheme::kSystematic;
  if (text == "stratified") return ResamplingScheme::kStratified;
  if (text == "residual") return ResamplingScheme::kResidual;
  throw std::invalid_argument("resampling scheme '" + text +
                              "': expected multinomial, systematic, stratified or residual");
}

const char* to_string(ResamplingScheme scheme) {
  switch (scheme) {
    case ResamplingScheme::kMultinomial: return "multinomial";
    case ResamplingScheme::kSystematic: return "systematic";
    case ResamplingScheme::kStratified: return "stratified";
    case ResamplingScheme::kResidual: return "residual";
  }
  return "?";
}

namespace {

// Walks the cumulative weights once against ascending pointers u_k in [0, 1).
// `next_pointer(k)` returns u_k; pointers must be non-decreasing.
template <class Pointer>
void select_by_pointers(const double* w, std::size_t n_in, std::size_t n_out, Pointer next_pointer,
                        std::vector<std::uint32_t>& out) {
  out.resize(n_out);
  double cumulative = w[0];
  std::size_t i = 0;
  for (std::size_t k = 0; k < n_out; ++k) {
    const double u = next_pointer(k);
    while (u >= cumulative && i + 1 < n_in) {
      ++i;
      cumulative += w[i];
    }
    out[k] = static_cast<std::uint32_t>(i);
  }
}

void systematic(const double* w, std::size_t n_in, std::size_t n_out, Rng& rng,
                std::vector<std::uint32_t>& out) {
  const double step = 1.0 / static_cast<double>(n_out);
  const double u0 = uniform01(rng) * step;
  select_by_pointers(w, n_in, n_out, [&](std::size_t k) { return u0 + step * k; }, out);
}

}  // namespace

void resample_indices(ResamplingScheme scheme, const double* weights, std::size_t n_in,
                      std::size_t n_out, Rng& rng, std::vector<std::uint32_t>& ancestors) {
  if (n_in == 0 || n_out == 0) {
    ancestors.clear();
    return;
  }
  switch (scheme) {
    case ResamplingScheme::kSystematic:
      systematic(weights, n_in, n_out, rng, ancestors);
      return;
    case ResamplingScheme::kStratified: {
      const double step = 1.0 / static_cast<double>(n_out);
      select_by_pointers(
          weights, n_in, n_out, [&](std::size_t k) { return (k + uniform01(rng)) * step; },
          ancestors);
      return;
    }
    case ResamplingScheme::kMultinomial: {
      // Sorted uniforms: U_(k) = S_k / S_{n+1} with S_k the partial sums of n+1 unit exponentials.
      // The total is needed before the first pointer, so the spacings are stored (O(N), no sort).
      std::vector<double> spacing(n_out + 1);
      double total = 0.0;
      for (std::size_t k = 0; k <= n_out; ++k) {
        spacing[k] = -std::log(1.0 - uniform01(rng));
        total += spacing[k];
      }
      double running = 0.0;
      const double inv_total = 1.0 / total;
      select_by_pointers(
          weights, n_in, n_out,
          [&](std::size_t k) {
            running += spacing[k];
            return running * inv_total;
          },
          ancestors);
      return;
    }
    case ResamplingScheme::kResidual: {
      const double n = static_cast<double>(n_out);
      std::vector<std::uint32_t> copies(n_in);
      std::vector<double> residual(n_in);
      std::size_t assigned = 0;
      double residual_total = 0.0;
      for (std::size_t i = 0; i < n_in; ++i) {
        const double expected = n * weights[i];
        const double whole = std::floor(expected);
        copies[i] = static_cast<std::uint32_t>(whole);
        assigned += copies[i];
        residual[i] = expected - whole;
        residual_total += residual[i];
      }
      if (assigned > n_out) assigned = n_out;  // rounding guard: weights summed slightly above 1
      const std::size_t remaining = n_out - assigned;
      if (remaining > 0 && residual_total > 0.0) {
        for (double& r : residual) r /= residual_total;
        std::vector<std::uint32_t> extra;
        systematic(residual.data(), n_in, remaining, rng, extra);
        for (std::uint32_t i : extra) ++copies[i];
      }
      ancestors.clear();
      ancestors.reserve(n_out);
      for (std::size_t i = 0; i < n_in && ancestors.size() < n_out; ++i) {
        for (std::uint32_t c = 0; c < copies[i] && ancestors.size() < n_out; ++c) {
          ancestors.push_back(static_cast<std::uint32_t>(i));
        }
      }
      while (ancestors.size() < n_out) ancestors.push_back(static_cast<std::uint32_t>(n_in - 1));
      return;
    }
  }
}

}  // namespace ipt::estimator
