// Resampling schemes, each O(N) and each producing ancestor indices in ascending order (so the
// copy that follows walks memory forwards).
//
//   multinomial  N independent draws (the paper's choice); sorted uniforms are generated directly
//                from exponential spacings, so no sort and no binary search are needed.
//   systematic   one uniform, N evenly spaced pointers: lowest variance of the copy counts.
//   stratified   one uniform per stratum [k/N, (k+1)/N).
//   residual     floor(N w_i) deterministic copies, the remainder drawn systematically.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ipt/estimator/random.hpp"

namespace ipt::estimator {

enum class ResamplingScheme { kMultinomial, kSystematic, kStratified, kResidual };

// "multinomial" | "systematic" | "stratified" | "residual"; throws std::invalid_argument.
ResamplingScheme parse_resampling_scheme(const std::string& text);
const char* to_string(ResamplingScheme scheme);

// `weights` holds n_in normalised weights (sum 1 within rounding). Writes n_out ancestor indices,
// ascending, to `ancestors` (resized). Consumes draws from `rng` only.
void resample_indices(ResamplingScheme scheme, const double* weights, std::size_t n_in,
                      std::size_t n_out, Rng& rng, std::vector<std::uint32_t>& ancestors);

}  // namespace ipt::estimator
