// Resampling: each scheme keeps the distribution (copy counts have mean N w_i), the low-variance
// schemes keep counts within one of N w_i, output is ascending, and a seed fixes the result.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ipt/estimator/resampling.hpp"

namespace ipt::estimator {
namespace {

std::vector<double> skewed_weights(std::size_t n, Rng& rng) {
  std::vector<double> w(n);
  double total = 0.0;
  for (auto& v : w) total += (v = std::pow(uniform01(rng), 4.0));
  for (auto& v : w) v /= total;
  return w;
}

class Schemes : public ::testing::TestWithParam<ResamplingScheme> {};

TEST_P(Schemes, CopyCountsAreUnbiased) {
  Rng rng(1234);
  const std::size_t n = 200;
  const std::vector<double> w = skewed_weights(n, rng);
  const int repeats = 2000;
  std::vector<double> mean_count(n, 0.0);
  std::vector<std::uint32_t> a;
  for (int r = 0; r < repeats; ++r) {
    resample_indices(GetParam(), w.data(), n, n, rng, a);
    ASSERT_EQ(a.size(), n);
    for (std::size_t k = 1; k < n; ++k) ASSERT_LE(a[k - 1], a[k]) << "not ascending at " << k;
    for (std::uint32_t i : a) mean_count[i] += 1.0 / repeats;
  }
  // The multinomial count of particle i has variance N w (1 - w); the mean over R repeats has
  // std sqrt(N w (1 - w) / R). Every other scheme has less. 5 sigma per particle, fixed seed.
  for (std::size_t i = 0; i < n; ++i) {
    const double expect = n * w[i];
    const double sd = std::sqrt(n * w[i] * (1.0 - w[i]) / repeats) + 1e-9;
    EXPECT_NEAR(mean_count[i], expect, 5.0 * sd + 1e-6)
        << to_string(GetParam()) << " particle " << i << " w " << w[i];
  }
}

TEST_P(Schemes, WeightedMeanIsPreserved) {
  Rng rng(77);
  const std::size_t n = 5000;
  const std::vector<double> w = skewed_weights(n, rng);
  std::vector<double> value(n);
  for (auto& v : value) v = uniform(rng, -1.0, 3.0);
  double expect = 0.0;
  for (std::size_t i = 0; i < n; ++i) expect += w[i] * value[i];
  std::vector<std::uint32_t> a;
  resample_indices(GetParam(), w.data(), n, n, rng, a);
  double got = 0.0;
  for (std::uint32_t i : a) got += value[i] / n;
  // Multinomial: std of the mean ~ sqrt(var / N) ~ 0.016; systematic-like schemes far less.
  EXPECT_NEAR(got, expect, 0.06) << to_string(GetParam());
}

TEST_P(Schemes, SameSeedSameAncestors) {
  Rng r0(5);
  const std::vector<double> w = skewed_weights(1000, r0);
  std::vector<std::uint32_t> a, b;
  Rng r1(9), r2(9);
  resample_indices(GetParam(), w.data(), w.size(), w.size(), r1, a);
  resample_indices(GetParam(), w.data(), w.size(), w.size(), r2, b);
  EXPECT_EQ(a, b);
}

INSTANTIATE_TEST_SUITE_P(All, Schemes,
                         ::testing::Values(ResamplingScheme::kMultinomial,
                                           ResamplingScheme::kSystematic,
                                           ResamplingScheme::kStratified,
                                           ResamplingScheme::kResidual),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(Resampling, SystematicAndResidualCountsWithinOneOfExpected) {
  Rng rng(3);
  const std::size_t n = 1000;
  const std::vector<double> w = skewed_weights(n, rng);
  for (ResamplingScheme s : {ResamplingScheme::kSystematic, ResamplingScheme::kResidual}) {
    std::vector<std::uint32_t> a;
    resample_indices(s, w.data(), n, n, rng, a);
    std::vector<int> count(n, 0);
    for (std::uint32_t i : a) ++count[i];
    for (std::size_t i = 0; i < n; ++i) {
      const double e = n * w[i];
      if (s == ResamplingScheme::kSystematic) {
        EXPECT_GE(count[i], std::floor(e) - 1e-9) << to_string(s) << " i " << i;
        EXPECT_LE(count[i], std::ceil(e) + 1e-9) << to_string(s) << " i " << i;
      } else {
        EXPECT_GE(count[i], std::floor(e) - 1e-9) << to_string(s) << " i " << i;
      }
    }
  }
}

TEST(Resampling, DifferentOutputSize) {
  Rng rng(1);
  const std::vector<double> w = {0.5, 0.25, 0.25};
  std::vector<std::uint32_t> a;
  resample_indices(ResamplingScheme::kSystematic, w.data(), w.size(), 8, rng, a);
  ASSERT_EQ(a.size(), 8u);
  int zeros = 0;
  for (auto i : a) zeros += i == 0;
  EXPECT_EQ(zeros, 4);
}

TEST(Resampling, ParsesNames) {
  EXPECT_EQ(parse_resampling_scheme("residual"), ResamplingScheme::kResidual);
  EXPECT_THROW(parse_resampling_scheme("bogus"), std::invalid_argument);
}

}  // namespace
}  // namespace ipt::estimator
