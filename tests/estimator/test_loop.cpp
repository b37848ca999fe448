// Estimator in the loop against the plant simulator (physics::Plant), with fixed seeds: the
// filters use an empirical model fitted to simulated sweeps, never the plant itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "ipt/estimator/bench/align.hpp"
#include "ipt/estimator/bench/scenario.hpp"

namespace ipt::estimator::bench {
namespace {

Scenario scenario(const std::string& yaml) {
  static const config::Schema schema = scenario_schema();
  return scenario_from_config(config::Config::load_string(schema, yaml), "test");
}

struct Fixture {
  Scenario sc;
  ModelInfo info;
  explicit Fixture(const std::string& yaml) : sc(scenario(yaml)), info(build_filter_model(sc, 1)) {}
};

Fixture& nominal() {
  static Fixture f("distal_m: 0.1975\n");
  return f;
}

TEST(InTheLoop, PaperSisAlignsWithinAFewCentimetres) {
  Fixture& f = nominal();
  const SessionConfig c = make_variant("sis2d_i", f.sc, f.info);
  AlignmentSession s(f.info.model);
  int aligned = 0;
  for (int k = 0; k < 10; ++k) {
    const sim::TrialResult r = run_one(f.sc, f.info, c, s, 7, k);
    aligned += r.aligned;
    EXPECT_LT(r.error_m, 0.05) << "trial " << k;
    EXPECT_LE(r.moves, 30);
    EXPECT_EQ(r.readings, r.moves + 1) << "one settled reading per move plus the first";
  }
  EXPECT_GE(aligned, 9);
}

// The paper's SIR resamples once. With exact copies few positions survive and runs end on them,
// centimetres off; with a kernel around each copy the same trials end closer.
TEST(InTheLoop, KernelSirEndsCloserThanCopiesSir) {
  Fixture& f = nominal();
  auto mean_error = [&](const std::string& v) {
    const SessionConfig c = make_variant(v, f.sc, f.info);
    AlignmentSession s(f.info.model);
    double sum = 0;
    const int n = 60;
    for (int k = 0; k < n; ++k) sum += run_one(f.sc, f.info, c, s, 3, k).error_m;
    return sum / n;
  };
  const double copies = mean_error("sir2d_i"), kernel = mean_error("sir2d_i_kernel");
  std::printf("SIR mean error over 60 trials: copies %.1f mm, kernel %.1f mm\n", copies * 1e3, kernel * 1e3);
  EXPECT_LT(kernel, copies);
  EXPECT_LT(kernel, 0.015);
}

TEST(InTheLoop, OursAlignsToMillimetres) {
  Fixture& f = nominal();
  const SessionConfig c = make_variant("ours_i", f.sc, f.info);
  AlignmentSession s(f.info.model);
  std::vector<double> errors;
  for (int k = 0; k < 8; ++k) {
    const sim::TrialResult r = run_one(f.sc, f.info, c, s, 7, k);
    EXPECT_TRUE(r.aligned) << "trial " << k;
    // Within the stop radius (9 mm): the stopping rule accepts a landing a few millimetres off
    // when the belief says it is that close; most runs end on a refinement to the mode.
    EXPECT_LT(r.error_m, c.planner.stop_radius_m) << "trial " << k << " moves " << r.moves;
    EXPECT_LE(r.moves, 6) << "trial " << k;
    EXPECT_GT(r.efficiency_ratio, 0.995) << "trial " << k;
    EXPECT_GT(r.on_move_samples, 0);
    errors.push_back(r.error_m);
  }
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(0.5 * (errors[3] + errors[4]), 0.003) << "median error";
}

// 3D with h unknown in 16-30 cm: our continuous-h filter finds h to millimetres, the paper's
// plane filter picks a plane near it.
TEST(InTheLoop, UnknownDistalIsEstimated) {
  static Fixture f("distal_range_m: [0.16, 0.30]\n");
  AlignmentSession s(f.info.model);
  const SessionConfig ours = make_variant("ours_i", f.sc, f.info);
  for (int k = 0; k < 5; ++k) {
    const sim::TrialResult r = run_one(f.sc, f.info, ours, s, 3, k);
    EXPECT_TRUE(r.aligned) << "trial " << k;
    EXPECT_LT(r.h_error_m, 0.01) << "trial " << k;
    EXPECT_LT(r.error_m, 0.01) << "trial " << k;
  }
  const SessionConfig planes = make_variant("sis3d_i", f.sc, f.info);
  ASSERT_EQ(planes.filter.distal_mode, DistalMode::kPlanes);
  for (int k = 0; k < 5; ++k) {
    const sim::TrialResult r = run_one(f.sc, f.info, planes, s, 3, k);
    // Planes are 3.5 cm apart over 16-30 cm: the chosen one is at most about one plane off.
    EXPECT_LT(r.h_error_m, 0.04) << "trial " << k;
  }
}

// A model 10 % too strong still aligns (the gain is marginalised).
TEST(InTheLoop, ToleratesModelGainError) {
  static Fixture f("distal_m: 0.1975\nmodel: {gain_error: 0.10}\n");
  const SessionConfig c = make_variant("ours_i", f.sc, f.info);
  AlignmentSession s(f.info.model);
  for (int k = 0; k < 5; ++k) {
    const sim::TrialResult r = run_one(f.sc, f.info, c, s, 5, k);
    EXPECT_TRUE(r.aligned) << "trial " << k;
    EXPECT_LT(r.error_m, 0.01) << "trial " << k;
  }
}

// Same seed, same run, bit for bit; another seed, another run.
TEST(InTheLoop, ReproducibleBitForBit) {
  Fixture& f = nominal();
  const SessionConfig c = make_variant("ours_i", f.sc, f.info);
  auto run = [&](std::uint64_t seed) {
    AlignmentSession s(f.info.model);
    std::vector<sim::TraceStep> trace;
    const sim::TrialResult r = run_one(f.sc, f.info, c, s, seed, 2, &trace);
    std::vector<double> v = {r.error_m, r.path_m, r.time_s, static_cast<double>(r.moves),
                             r.final_estimate.mode.x_m, r.final_estimate.mode.y_m,
                             r.final_estimate.mode_h_m};
    for (const auto& t : trace) {
      v.push_back(t.decision.target.x_m);
      v.push_back(t.decision.target.y_m);
    }
    return v;
  };
  const auto a = run(11), b = run(11), c2 = run(12);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
  EXPECT_NE(a, c2);
}

TEST(Scenario, RejectsInvalidValuesNamingTheKey) {
  try {
    scenario("distal_range_m: [0.3, 0.2]\n");
    FAIL() << "accepted a reversed range";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("distal_range_m"), std::string::npos) << e.what();
  }
  EXPECT_THROW(scenario("particles: 3\n"), config::ConfigError);
  EXPECT_THROW(scenario("no_such_key: 1\n"), config::ConfigError);
  EXPECT_THROW(scenario("distal_m: 0.40\n"), config::ConfigError);  // outside the swept planes
}

TEST(Variants, KnownNamesBuildAndUnknownAreRejected) {
  Fixture& f = nominal();
  for (const std::string& v : known_variants()) {
    EXPECT_NO_THROW(validate(make_variant(v, f.sc, f.info))) << v;
  }
  EXPECT_THROW(make_variant("sis4d_i", f.sc, f.info), std::invalid_argument);
  EXPECT_THROW(make_variant("ours_x", f.sc, f.info), std::invalid_argument);
}

// --trace-svg draws the traced trial: one path per variant, via points for the bent one.
TEST(Variants, TraceSvgDrawsEveryVariantsPath) {
  Fixture& f = nominal();
  AlignOptions o;
  o.trials = 2;
  o.variants = {"ours_i", "ours_i_straight"};
  o.trace_trial = 1;
  o.trace_svg = ::testing::TempDir() + "trace_test.svg";
  std::remove(o.trace_svg.c_str());
  run_align(f.sc, o);
  std::ifstream in(o.trace_svg);
  ASSERT_TRUE(in.good()) << "no " << o.trace_svg;
  const std::string svg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  std::size_t lines = 0;
  for (std::size_t p = svg.find("<polyline"); p != std::string::npos; p = svg.find("<polyline", p + 1)) ++lines;
  EXPECT_EQ(lines, 2u);
  EXPECT_NE(svg.find("rotate(45"), std::string::npos) << "no via point drawn";
  EXPECT_NE(svg.find("ours_i_straight"), std::string::npos);
  o.trace_trial = -1;  // a picture of which trial?
  EXPECT_THROW(run_align(f.sc, o), std::invalid_argument);
}

TEST(Variants, PlannerTravelPriceOverridesApplyToOursOnlyAndLabelIt) {
  Fixture& f = nominal();
  AlignOptions o;
  o.trials = 8;
  o.variants = {"sis2d_i", "ours_i"};
  const auto base = run_align(f.sc, o);
  o.path_cost_per_m = 12.0;
  o.remaining_path_weight = 1.0;
  const auto priced = run_align(f.sc, o);
  ASSERT_EQ(priced.size(), 2u);
  EXPECT_EQ(priced[0].name, "sis2d_i");  // MLS has no travel price: untouched, same trials
  EXPECT_DOUBLE_EQ(priced[0].path_ratio_mean, base[0].path_ratio_mean);
  EXPECT_EQ(priced[1].name, "ours_i[pc=12,rw=1]");
  // Same seeds and geometry: a four times dearer metre changes where ours goes.
  EXPECT_NE(priced[1].path_ratio_mean, base[1].path_ratio_mean);
  o.path_cost_per_m = -1.0;  // out of the planner's range: rejected, not run
  EXPECT_THROW(run_align(f.sc, o), std::invalid_argument);
}

}  // namespace
}  // namespace ipt::estimator::bench
