// Filter mathematics: the lookup table, log-space weights and their normalisation, ESS, the
// likelihood variants against closed forms computed in double, and the 3D plane choice.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <set>
#include <vector>

#include "analytic_model.hpp"
#include "ipt/estimator/particle_filter.hpp"
#include "ipt/estimator/signal_table.hpp"

namespace ipt::estimator {
namespace {

using model::SignalKind;
using testing::AnalyticModel;

std::shared_ptr<const SignalTables> tables_for(const FilterConfig& c, double gain = 1.0) {
  AnalyticModel m(gain);
  return std::make_shared<const SignalTables>(m, table_spec_for(c, 0.6));
}

TEST(SignalTable, MatchesModelWithinInterpolationError) {
  AnalyticModel m;
  SignalTableSpec spec;
  spec.distal_lo_m = 0.16;
  spec.distal_hi_m = 0.30;
  SignalTable t(m, SignalKind::kInputCurrent, spec);
  Rng rng(7);
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double r = uniform(rng, 0.0, 0.6);
    const double h = uniform(rng, 0.16, 0.30);
    worst = std::max(worst, std::abs(t.lookup(r, h) - m.expected(SignalKind::kInputCurrent, r, h)));
  }
  // Sensor noise is ~mA; the table must be far below it.
  EXPECT_LT(worst, 2e-4) << "worst table error " << worst << " A";
  // Beyond the table the value is the last column.
  EXPECT_NEAR(t.lookup(1.0, 0.2), m.expected(SignalKind::kInputCurrent, 0.6, 0.2), 1e-6);
}

TEST(SignalTable, RejectsRangeOutsideModel) {
  AnalyticModel m;
  SignalTableSpec spec;
  spec.distal_lo_m = 0.05;
  spec.distal_hi_m = 0.30;
  EXPECT_THROW(SignalTable(m, SignalKind::kInputCurrent, spec), std::invalid_argument);
}

FilterConfig small_config(int n) {
  FilterConfig c;
  c.particles = n;
  c.distal_m = 0.2;
  return c;
}

// Normalised weights from the filter equal exp(sum of Gaussian log-likelihoods) computed in
// double for the same particles, even when the raw log-likelihoods are in the thousands.
TEST(ParticleFilter, GaussianWeightsMatchDirectComputation) {
  FilterConfig c = small_config(500);
  ParticleFilter f(c, tables_for(c));
  Rng rng(11);
  f.initialize(rng);
  AnalyticModel m;
  const std::vector<Pose2> poses = {{0.3, 0.3}, {0.45, 0.35}, {0.5, 0.5}};
  const Pose2 truth{0.42, 0.40};
  const double sigma = 0.03;  // wide enough that many particles keep weight
  std::vector<double> z;
  for (const Pose2& p : poses) {
    z.push_back(m.expected(SignalKind::kInputCurrent, distance_m(p, truth), 0.2));
    f.update(p, SignalKind::kInputCurrent, z.back(), sigma);
  }
  f.normalize();
  std::vector<double> ll(f.size());
  double mx = -1e300;
  for (std::size_t i = 0; i < f.size(); ++i) {
    double s = 0.0;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const double r = std::hypot(f.x(i) - poses[k].x_m, f.y(i) - poses[k].y_m);
      const double d = z[k] - m.expected(SignalKind::kInputCurrent, r, 0.2);
      s += -0.5 * d * d / (sigma * sigma);
    }
    ll[i] = s;
    mx = std::max(mx, s);
  }
  double total = 0.0;
  for (double& v : ll) total += (v = std::exp(v - mx));
  double sum = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    sum += f.weights()[i];
    worst = std::max(worst, std::abs(f.weights()[i] - ll[i] / total));
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_LT(worst, 2e-3) << "largest weight difference " << worst;
  EXPECT_GT(f.effective_sample_size(), 1.0);
  EXPECT_LT(f.effective_sample_size(), 500.0);
}

TEST(ParticleFilter, EssIsNForUniformAndOneForDegenerate) {
  FilterConfig c = small_config(1000);
  ParticleFilter f(c, tables_for(c));
  Rng rng(3);
  f.initialize(rng);
  f.normalize();
  EXPECT_NEAR(f.effective_sample_size(), 1000.0, 1e-6);
  // A reading with a tiny sigma leaves essentially one particle.
  f.update({0.4, 0.4}, SignalKind::kInputCurrent, 0.55, 1e-6);
  f.normalize();
  EXPECT_LT(f.effective_sample_size(), 1.5) << "ess " << f.effective_sample_size();
  double sum = 0.0;
  for (double w : f.weights()) {
    ASSERT_TRUE(std::isfinite(w));
    sum += w;
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
}

// Student-t and gain-marginal log-likelihood increments against their closed forms.
TEST(ParticleFilter, LikelihoodVariantsMatchClosedForms) {
  AnalyticModel m;
  const Pose2 g1{0.30, 0.30}, g2{0.36, 0.28};
  const double z1 = 0.50, z2 = 0.42, sigma = 0.003;
  for (int variant = 0; variant < 2; ++variant) {
    FilterConfig c = small_config(200);
    if (variant == 0) {
      c.likelihood = LikelihoodKind::kStudentT;
      c.student_nu = 3.0;
    } else {
      c.gain_prior_sigma = 0.1;
    }
    ParticleFilter f(c, tables_for(c));
    Rng rng(5);
    f.initialize(rng);
    f.update(g1, SignalKind::kInputCurrent, z1, sigma);
    f.update(g2, SignalKind::kInputCurrent, z2, sigma);
    for (std::size_t i = 0; i < f.size(); i += 37) {
      const double e1 = m.expected(SignalKind::kInputCurrent,
                                   std::hypot(f.x(i) - g1.x_m, f.y(i) - g1.y_m), 0.2);
      const double e2 = m.expected(SignalKind::kInputCurrent,
                                   std::hypot(f.x(i) - g2.x_m, f.y(i) - g2.y_m), 0.2);
      double expect = 0.0;
      const double w = 1.0 / (sigma * sigma);
      if (variant == 0) {
        const double nu = 3.0;
        expect = -0.5 * (nu + 1) * (std::log1p((z1 - e1) * (z1 - e1) * w / nu) +
                                    std::log1p((z2 - e2) * (z2 - e2) * w / nu));
      } else {
        // log of N(z | g e, sigma^2) integrated over g ~ N(1, tau^2), dropping the terms that
        // are the same for every particle.
        const double tau2 = 0.01;
        const double a = 1.0 / tau2 + w * (e1 * e1 + e2 * e2);
        const double b = 1.0 / tau2 + w * (e1 * z1 + e2 * z2);
        const double cc = 1.0 / tau2 + w * (z1 * z1 + z2 * z2);
        expect = -0.5 * (cc - b * b / a) - 0.5 * std::log(a * tau2);
      }
      const double got = f.log_weight(i);
      EXPECT_NEAR(got, expect, 1e-3 * std::max(1.0, std::abs(expect)))
          << "variant " << variant << " particle " << i;
    }
  }
}

// A gain the model does not know is absorbed by the marginalised likelihood: the mode stays on
// the truth. Readings on a ring around the receiver and one at its centre.
TEST(ParticleFilter, MarginalisedGainKeepsTruthMostLikely) {
  AnalyticModel plant(0.9);  // the plant is 10 % weaker than the model
  const Pose2 truth{0.40, 0.40};
  std::vector<Pose2> poses;
  for (int k = 0; k < 5; ++k) {
    const double a = 2.0 * M_PI * k / 5.0 + 0.3;
    poses.push_back({0.40 + 0.12 * std::cos(a), 0.40 + 0.12 * std::sin(a)});
  }
  poses.push_back({0.41, 0.40});
  auto mode_error = [&](double gain_sigma) {
    FilterConfig c = small_config(20000);
    c.gain_prior_sigma = gain_sigma;
    ParticleFilter f(c, tables_for(c));
    Rng rng(1);
    f.initialize(rng);
    for (const Pose2& p : poses) {
      f.update(p, SignalKind::kInputCurrent,
               plant.expected(SignalKind::kInputCurrent, distance_m(p, truth), 0.2), 0.002);
    }
    f.normalize();
    return distance_m(f.estimate().best, truth);
  };
  const double with_gain = mode_error(0.15);
  const double without = mode_error(0.0);
  EXPECT_LT(with_gain, 0.006) << "marginalised: best particle " << with_gain << " m off";
  EXPECT_GT(without, with_gain) << "gain-blind " << without << " m, marginalised " << with_gain;
}

// Section 2.2.3: with particles on discrete planes, the posterior mass moves to the true plane.
TEST(ParticleFilter, PlaneChoiceConvergesToTruePlane) {
  AnalyticModel m;
  FilterConfig c;
  c.particles = 4000;
  c.distal_mode = DistalMode::kPlanes;
  c.distal_lo_m = 0.16;
  c.distal_hi_m = 0.30;
  c.distal_planes = 8;  // 0.16, 0.18, ..., 0.30
  ParticleFilter f(c, tables_for(c));
  Rng rng(21);
  f.initialize(rng);
  const Pose2 truth{0.35, 0.45};
  const double true_h = 0.22;  // plane index 3
  Rng noise(99);
  for (int k = 0; k < 30; ++k) {
    const Pose2 p{uniform(rng, 0.15, 0.6), uniform(rng, 0.2, 0.7)};
    const double z = m.expected(SignalKind::kInputCurrent, distance_m(p, truth), true_h) +
                     0.002 * standard_normal(noise);
    f.update(p, SignalKind::kInputCurrent, z, 0.002);
  }
  f.normalize();
  const Estimate e = f.estimate();
  ASSERT_EQ(e.plane_mass.size(), 8u);
  std::size_t best = 0;
  for (std::size_t k = 0; k < 8; ++k) {
    if (e.plane_mass[k] > e.plane_mass[best]) best = k;
  }
  EXPECT_EQ(best, 3u) << "plane mass at true plane " << e.plane_mass[3];
  EXPECT_GT(e.plane_mass[3], 0.9);
  EXPECT_NEAR(e.best_h_m, true_h, 1e-6);
}

// Resample-move on continuous h: the cloud contracts onto the true (x, y, h).
TEST(ParticleFilter, MetropolisRejuvenationConcentratesOnTruth) {
  AnalyticModel m;
  FilterConfig c;
  c.particles = 2000;
  c.distal_mode = DistalMode::kContinuous;
  c.distal_lo_m = 0.16;
  c.distal_hi_m = 0.30;
  c.resampling = ResamplingPolicy::kEss;
  c.move = MoveStep::kMetropolis;
  ParticleFilter f(c, tables_for(c));
  Rng rng(8);
  f.initialize(rng);
  const Pose2 truth{0.52, 0.31};
  const double true_h = 0.247;
  Rng noise(4);
  for (int k = 0; k < 25; ++k) {
    const Pose2 p{uniform(rng, 0.3, 0.7), uniform(rng, 0.1, 0.5)};
    SignalValues v;
    v.input_current_a = m.expected(SignalKind::kInputCurrent, distance_m(p, truth), true_h) +
                        0.002 * standard_normal(noise);
    v.current_sigma_a = 0.002;
    f.observe(p, v, ReadingMode::kSettled, rng);
  }
  const Estimate e = f.estimate();
  EXPECT_GT(f.resample_count(), 0u);
  EXPECT_LT(distance_m(e.mode, truth), 0.004) << e.mode.x_m << ", " << e.mode.y_m;
  EXPECT_NEAR(e.mode_h_m, true_h, 0.006);
  EXPECT_GT(e.mode_mass, 0.9);
}

// The paper's SIR resamples once, when the signal first passes Z. With a sharp likelihood the
// weights are nearly degenerate then, so exact copies leave a handful of distinct positions (the
// run can only end on one of them); a kernel around each copy leaves a field of distinct
// positions, spread about the kernel's width around the parents.
TEST(ParticleFilter, OnceAboveThresholdKernelKeepsAFieldWhereCopiesCollapse) {
  AnalyticModel m;
  auto distinct_after = [&](bool kernel, double& spread_m) {
    FilterConfig c;
    c.particles = 1875;
    c.resampling = ResamplingPolicy::kOnceAboveThreshold;
    c.scheme = ResamplingScheme::kMultinomial;
    c.threshold_fraction = 0.02;
    if (kernel) {
      c.move = MoveStep::kJitter;
      c.jitter_factor = 1e-9;
      c.min_move_scale_m = 0.0092;
    }
    ParticleFilter f(c, tables_for(c));
    Rng rng(5);
    f.initialize(rng);
    const Pose2 truth{0.41, 0.37}, at{0.45, 0.40};  // 5 cm off: coupled, above Z
    SignalValues v;
    v.input_current_a = m.expected(SignalKind::kInputCurrent, distance_m(at, truth), 0.1975);
    v.current_sigma_a = 0.0005;
    EXPECT_TRUE(f.observe(at, v, ReadingMode::kSettled, rng));  // resampled now
    EXPECT_FALSE(f.observe(at, v, ReadingMode::kSettled, rng)) << "resampled a second time";
    std::set<std::pair<float, float>> pos;
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      pos.insert({f.x(i), f.y(i)});
      mx += f.x(i);
      my += f.y(i);
    }
    mx /= f.size();
    my /= f.size();
    double var = 0;
    for (std::size_t i = 0; i < f.size(); ++i) var += std::pow(f.x(i) - mx, 2) + std::pow(f.y(i) - my, 2);
    spread_m = std::sqrt(var / (2.0 * f.size()));
    return pos.size();
  };
  double copies_spread = 0, kernel_spread = 0;
  const std::size_t copies = distinct_after(false, copies_spread);
  const std::size_t field = distinct_after(true, kernel_spread);
  std::printf("after the one resampling: %zu distinct positions with copies (spread %.1f mm), %zu with the kernel (%.1f mm)\n",
              copies, copies_spread * 1e3, field, kernel_spread * 1e3);
  EXPECT_LT(copies, 100u) << "exact copies";
  EXPECT_GT(field, 1500u) << "kernel";
  EXPECT_GT(kernel_spread, copies_spread);
}

TEST(ParticleFilter, SameSeedSameBits) {
  AnalyticModel m;
  FilterConfig c;
  c.particles = 1875;
  c.resampling = ResamplingPolicy::kEss;
  c.move = MoveStep::kMetropolis;
  auto tables = tables_for(c);
  auto run = [&](std::uint64_t seed) {
    ParticleFilter f(c, tables);
    Rng rng(seed);
    f.initialize(rng);
    for (int k = 0; k < 8; ++k) {
      const Pose2 p{0.1 + 0.08 * k, 0.2 + 0.05 * k};
      SignalValues v;
      v.input_current_a = m.expected(SignalKind::kInputCurrent, distance_m(p, {0.5, 0.5}), 0.2);
      v.current_sigma_a = 0.003;
      f.observe(p, v, ReadingMode::kSettled, rng);
    }
    std::vector<float> out;
    for (std::size_t i = 0; i < f.size(); ++i) {
      out.push_back(f.x(i));
      out.push_back(f.y(i));
      out.push_back(static_cast<float>(f.weights()[i]));
    }
    return out;
  };
  const auto a = run(42), b = run(42), c2 = run(43);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float)));
  EXPECT_NE(0, std::memcmp(a.data(), c2.data(), a.size() * sizeof(float)));
}

TEST(FilterConfig, RejectsInvalidValuesNamingTheField) {
  FilterConfig c;
  c.temper = 1.5;
  try {
    validate(c);
    FAIL() << "accepted temper 1.5";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("temper"), std::string::npos) << e.what();
  }
  c = FilterConfig{};
  c.gain_prior_sigma = 0.1;
  c.likelihood = LikelihoodKind::kStudentT;
  EXPECT_THROW(validate(c), std::invalid_argument);
}

}  // namespace
}  // namespace ipt::estimator
