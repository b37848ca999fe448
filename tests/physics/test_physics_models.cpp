// Eq. 15 fit, the empirical and numerical SignalModels, the factory, the sweep CSV.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <unistd.h>

#include "ipt/model/empirical_model.hpp"
#include "ipt/model/model_factory.hpp"
#include "ipt/model/model_report.hpp"
#include "ipt/model/model_tool.hpp"
#include "ipt/model/numerical_model.hpp"
#include "ipt/physics/fourier_fit.hpp"
#include "ipt/physics/sweep.hpp"

using namespace ipt;
using model::SignalKind;

namespace {

std::filesystem::path temp_dir() {
  return std::filesystem::temp_directory_path() / ("ipt_physics_test_" + std::to_string(::getpid()));
}

std::string temp_path(const std::string& name) {
  std::filesystem::create_directories(temp_dir());
  return (temp_dir() / name).string();
}

// Removes this process's scratch directory when the test program ends.
class TempDirCleanup : public testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(temp_dir(), ec);
  }
};
const testing::Environment* const kCleanup = testing::AddGlobalTestEnvironment(new TempDirCleanup);

const model::NumericalSignalModel& numerical() {
  static const model::NumericalSignalModel m;
  return m;
}

// Sweeps of the default plant: three planes, 2 mm steps, 3 repeats (fast, same physics).
const std::vector<physics::SweepSample>& plant_sweeps(std::uint64_t seed) {
  static std::map<std::uint64_t, std::vector<physics::SweepSample>> cache;
  auto it = cache.find(seed);
  if (it == cache.end()) {
    const physics::Plant plant(physics::default_plant_params());
    physics::SweepPlan plan;
    plan.distal_m = {0.16, 0.22, 0.30};
    plan.lateral_step_m = 0.002;
    plan.repeats = 3;
    std::mt19937_64 rng(seed);
    it = cache.emplace(seed, physics::generate_sweeps(plant, plan, rng)).first;
  }
  return it->second;
}

}  // namespace

TEST(FourierFit, RecoversKnownParametersIncludingFrequency) {
  const physics::FourierTerms truth{20.0, 15.0, 0.3, 4.0, -1.1, 9.0};
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<double> r, z;
  for (int i = 0; i <= 300; ++i) {
    r.push_back(i * 0.001);
    z.push_back(truth(i * 0.001) + noise(rng));
  }
  const physics::FourierFitResult fit = physics::fit_fourier(r, z);
  EXPECT_NEAR(fit.terms.w_rad_m, 9.0, 0.05) << "w";
  EXPECT_NEAR(fit.rmse, 0.05, 0.01);
  for (std::size_t i = 0; i < r.size(); i += 10) EXPECT_NEAR(fit.terms(r[i]), truth(r[i]), 0.05) << "r=" << r[i];
}

TEST(FourierFit, RejectsTooFewPoints) {
  EXPECT_THROW(physics::fit_fourier({0, 0.1, 0.2}, {1, 2, 3}), std::invalid_argument);
}

TEST(NumericalModel, TableMatchesDirectEvaluation) {
  const auto& m = numerical();
  for (double h : {0.16, 0.1975, 0.2233, 0.30}) {
    for (double r : {0.0, 0.0313, 0.12, 0.2501, 0.5}) {
      EXPECT_NEAR(m.expected(SignalKind::kRectifiedVoltage, r, h), m.expected_direct(SignalKind::kRectifiedVoltage, r, h), 0.05)
          << "r=" << r << " h=" << h;
      EXPECT_NEAR(m.expected(SignalKind::kInputCurrent, r, h), m.expected_direct(SignalKind::kInputCurrent, r, h), 1e-3)
          << "r=" << r << " h=" << h;
    }
  }
  double lo = 0, hi = 0;
  m.valid_distal_range(lo, hi);
  EXPECT_NEAR(lo, 0.10, 1e-12);
  EXPECT_NEAR(hi, 0.40, 1e-12);
  // Beyond the grid: clamped, finite, near the far-field floor.
  EXPECT_NEAR(m.expected(SignalKind::kRectifiedVoltage, 5.0, 0.2), m.expected(SignalKind::kRectifiedVoltage, 1.2, 0.2), 1e-12);
}

TEST(EmpiricalModel, FitBeatsNumericalTenfoldOnPlantSweeps) {
  // The "done when" on a reduced plan: fit on one seed, judge against another.
  const model::EmpiricalSignalModel emp = model::fit_empirical_model(plant_sweeps(11));
  const auto planes = physics::average_sweeps(plant_sweeps(12));
  const auto rows = model::compute_rmse(planes, numerical(), emp);
  ASSERT_EQ(rows.size(), 3u);
  for (const model::PlaneRmse& r : rows) {
    EXPECT_LT(10.0 * r.empirical_voltage_v, r.numerical_voltage_v) << "h=" << r.distal_m << " emp " << r.empirical_voltage_v << " num " << r.numerical_voltage_v;
    EXPECT_LT(10.0 * r.empirical_current_a, r.numerical_current_a) << "h=" << r.distal_m << " emp " << r.empirical_current_a << " num " << r.numerical_current_a;
    EXPECT_LT(r.empirical_voltage_v, 0.5) << "h=" << r.distal_m;
    EXPECT_LT(r.empirical_current_a, 0.006) << "h=" << r.distal_m;
  }
  EXPECT_GT(rows[0].numerical_voltage_v, rows[2].numerical_voltage_v);
  EXPECT_GT(rows[0].numerical_current_a, rows[2].numerical_current_a);
}

TEST(EmpiricalModel, BehaviourOutsideTheFit) {
  const model::EmpiricalSignalModel emp = model::fit_empirical_model(plant_sweeps(11));
  for (SignalKind k : {SignalKind::kInputCurrent, SignalKind::kRectifiedVoltage}) {
    const double edge = emp.expected(k, 0.30, 0.22);
    for (double r : {0.31, 0.5, 1.1, 3.0}) EXPECT_EQ(emp.expected(k, r, 0.22), edge) << "r=" << r;
    EXPECT_GE(edge, 0.0);
    // Outside the planes: the nearest plane.
    EXPECT_EQ(emp.expected(k, 0.1, 0.10), emp.expected(k, 0.1, 0.16));
    EXPECT_EQ(emp.expected(k, 0.1, 0.45), emp.expected(k, 0.1, 0.30));
    // On a plane: that plane's curve; between planes: continuous and between the neighbours here
    // (the signals fall monotonically with h).
    const double a = emp.expected(k, 0.05, 0.16), b = emp.expected(k, 0.05, 0.22), mid = emp.expected(k, 0.05, 0.19);
    EXPECT_NEAR(emp.expected(k, 0.05, 0.22 - 1e-9), b, 1e-6 * b);
    EXPECT_NEAR(emp.expected(k, 0.05, 0.22 + 1e-9), b, 1e-6 * b);
    EXPECT_LT(mid, a);
    EXPECT_GT(mid, b);
    // Tabulated vs direct eq. 15.
    for (double r = 0.0; r <= 0.3; r += 0.0173) {
      EXPECT_NEAR(emp.expected(k, r, 0.205), emp.fourier_value(k, r, 0.205), 1e-4 * std::max(1.0, emp.fourier_value(k, 0, 0.205)));
    }
  }
  double lo = 0, hi = 0;
  emp.valid_distal_range(lo, hi);
  EXPECT_NEAR(lo, 0.16, 1e-9);
  EXPECT_NEAR(hi, 0.30, 1e-9);
  EXPECT_EQ(emp.name(), "empirical(3 planes)");
}

// With sweeps past the fit range, the model tapers from its 0.30 m value to the far-field floor
// it measured there (V_Rout 0 behind the diodes, I_in the idle draw), continuous at the edge, and
// follows the plant's tail; the floor survives a YAML round trip.
TEST(EmpiricalModel, FarFieldTaperFollowsThePlantTail) {
  const physics::Plant plant(physics::default_plant_params());
  std::vector<physics::SweepSample> samples = plant_sweeps(11);
  physics::SweepPlan far;
  far.distal_m = {0.16, 0.22, 0.30};
  far.lateral_max_m = 0.6;
  far.lateral_step_m = 0.005;
  far.repeats = 3;
  std::mt19937_64 rng(13);
  for (const auto& s : physics::generate_sweeps(plant, far, rng)) {
    if (s.lateral_m > 0.30 + 1e-9) samples.push_back(s);
  }
  const model::EmpiricalSignalModel held = model::fit_empirical_model(plant_sweeps(11));
  const model::EmpiricalSignalModel emp = model::fit_empirical_model(samples);
  EXPECT_FALSE(held.far_field().has_value());
  ASSERT_TRUE(emp.far_field().has_value());
  const physics::PlantTruth idle = plant.truth({0.0, 0.0, 0.0}, {1.0, 0.0, -0.22});
  EXPECT_NEAR(emp.far_field()->current_a, idle.input_current_a, 0.001) << emp.far_field()->current_a;
  // Mean of clipped noisy samples at 0 V: a little above 0.
  EXPECT_LT(emp.far_field()->voltage_v, 0.2) << emp.far_field()->voltage_v;
  for (SignalKind k : {SignalKind::kInputCurrent, SignalKind::kRectifiedVoltage}) {
    for (double h : {0.16, 0.2, 0.22, 0.3}) {
      // Inside the fit range: unchanged.
      EXPECT_EQ(emp.expected(k, 0.25, h), held.expected(k, 0.25, h));
      const double edge = emp.expected(k, 0.30, h);
      EXPECT_NEAR(emp.expected(k, 0.3001, h), edge, 0.01 * std::max(edge, 0.01)) << "h=" << h;
      const double floor = k == SignalKind::kInputCurrent ? emp.far_field()->current_a : emp.far_field()->voltage_v;
      for (double r : {0.45, 0.6, 1.1, 3.0}) EXPECT_NEAR(emp.expected(k, r, h), floor, 1e-12) << "r=" << r;
      EXPECT_EQ(emp.fourier_value(k, 0.7, h), emp.expected(k, 0.7, h));
    }
  }
  // The tail against the plant: the held model is off by the 0.30 m coupling, the taper is not.
  double held_err = 0, taper_err = 0;
  for (double r = 0.31; r <= 0.45; r += 0.01) {
    const double truth = plant.truth({0.0, 0.0, 0.0}, {r, 0.0, -0.22}).rectified_voltage_v;
    held_err += std::abs(held.expected(SignalKind::kRectifiedVoltage, r, 0.22) - truth);
    taper_err += std::abs(emp.expected(SignalKind::kRectifiedVoltage, r, 0.22) - truth);
  }
  EXPECT_LT(taper_err, 0.3 * held_err) << "taper " << taper_err << " held " << held_err;
  const std::string path = temp_path("far.yaml");
  emp.save_yaml(path);
  const model::EmpiricalSignalModel back = model::EmpiricalSignalModel::load_yaml(path);
  ASSERT_TRUE(back.far_field().has_value());
  EXPECT_NEAR(back.far_field()->current_a, emp.far_field()->current_a, 1e-9);
  for (double r : {0.31, 0.33, 0.36, 0.5}) {
    EXPECT_NEAR(back.expected(SignalKind::kRectifiedVoltage, r, 0.2), emp.expected(SignalKind::kRectifiedVoltage, r, 0.2), 1e-6);
    EXPECT_NEAR(back.expected(SignalKind::kInputCurrent, r, 0.2), emp.expected(SignalKind::kInputCurrent, r, 0.2), 1e-8);
  }
}

TEST(EmpiricalModel, YamlRoundTrip) {
  const model::EmpiricalSignalModel emp = model::fit_empirical_model(plant_sweeps(11), 0.30, "unit test");
  const std::string path = temp_path("emp.yaml");
  emp.save_yaml(path);
  const model::EmpiricalSignalModel back = model::EmpiricalSignalModel::load_yaml(path);
  ASSERT_EQ(back.planes().size(), emp.planes().size());
  EXPECT_EQ(back.source(), "unit test");
  for (double r : {0.0, 0.1, 0.29, 0.8}) {
    for (double h : {0.16, 0.2, 0.3}) {
      EXPECT_NEAR(back.expected(SignalKind::kRectifiedVoltage, r, h), emp.expected(SignalKind::kRectifiedVoltage, r, h), 1e-7);
      EXPECT_NEAR(back.expected(SignalKind::kInputCurrent, r, h), emp.expected(SignalKind::kInputCurrent, r, h), 1e-9);
    }
  }
}

TEST(EmpiricalModel, BadYamlNamesTheKey) {
  const std::string path = temp_path("bad.yaml");
  std::ofstream(path) << "format: ipt-empirical-model/1\nfit_lateral_max_m: 0.3\nplanes:\n"
                         "  - distal_m: 0.2\n    current: {a0: 1, a1: 1, b1: 0, a2: 0, b2: 0, w_rad_m: 9}\n"
                         "    voltage: {a0: 1, a1: x, b1: 0, a2: 0, b2: 0, w_rad_m: 9}\n";
  try {
    model::EmpiricalSignalModel::load_yaml(path);
    FAIL() << "bad file accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("planes[0].voltage.a1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(ModelFactory, SpecStrings) {
  EXPECT_EQ(model::parse_signal_model_spec("numerical").kind, model::SignalModelSpec::Kind::kNumerical);
  const auto e = model::parse_signal_model_spec("empirical:/x/y.yaml");
  EXPECT_EQ(e.kind, model::SignalModelSpec::Kind::kEmpirical);
  EXPECT_EQ(e.empirical_path, "/x/y.yaml");
  EXPECT_EQ(model::to_string(e), "empirical:/x/y.yaml");
  EXPECT_EQ(model::parse_signal_model_spec("empirical:default").empirical_path, model::default_empirical_model_path());
  for (const char* bad : {"", "numeric", "empirical:", "Empirical:x.yaml"}) {
    try {
      model::parse_signal_model_spec(bad);
      FAIL() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find(std::string("'") + bad + "'"), std::string::npos) << ex.what();
    }
  }
}

TEST(ModelFactory, BuildsBothKindsBehindTheInterface) {
  const model::EmpiricalSignalModel emp = model::fit_empirical_model(plant_sweeps(11));
  const std::string path = temp_path("factory.yaml");
  emp.save_yaml(path);
  const std::unique_ptr<model::SignalModel> m = model::make_signal_model("empirical:" + path);
  EXPECT_EQ(m->name(), "empirical(3 planes)");
  EXPECT_NEAR(m->expected(SignalKind::kRectifiedVoltage, 0.1, 0.2), emp.expected(SignalKind::kRectifiedVoltage, 0.1, 0.2), 1e-7);
  EXPECT_THROW(model::make_signal_model("empirical:/nonexistent/model.yaml"), std::runtime_error);
}

TEST(ModelFactory, CommittedDefaultModelLoads) {
  const std::unique_ptr<model::SignalModel> m = model::make_signal_model("empirical:default");
  double lo = 0, hi = 0;
  m->valid_distal_range(lo, hi);
  EXPECT_NEAR(lo, 0.16, 1e-9);
  EXPECT_NEAR(hi, 0.30, 1e-9);
  // Peak voltage at 19.75 cm in the plant's ballpark, far field near zero.
  EXPECT_GT(m->expected(SignalKind::kRectifiedVoltage, 0.0, 0.1975), 25.0);
  EXPECT_LT(m->expected(SignalKind::kRectifiedVoltage, 1.0, 0.1975), 3.0);
}

TEST(SignalKind, ParseAndPrint) {
  EXPECT_EQ(model::parse_signal_kind("current"), SignalKind::kInputCurrent);
  EXPECT_EQ(model::parse_signal_kind("voltage"), SignalKind::kRectifiedVoltage);
  EXPECT_STREQ(model::to_string(SignalKind::kInputCurrent), "current");
  EXPECT_STREQ(model::to_string(SignalKind::kRectifiedVoltage), "voltage");
  EXPECT_THROW(model::parse_signal_kind("power"), std::invalid_argument);
}

TEST(SweepCsv, RoundTripAndAverage) {
  std::vector<physics::SweepSample> s = {{0.2, 0.0, 0.5, 40.0, 0}, {0.2, 0.0, 0.7, 42.0, 1}, {0.2, 0.001, 0.4, 39.0, 0},
                                         {0.2, 0.001, 0.4, 39.0, 1}, {0.16, 0.0, 0.9, 30.0, 0}};
  const std::string path = temp_path("sw.csv");
  physics::write_sweep_csv(path, s, "test\nsecond comment line");
  const auto back = physics::read_sweep_csv(path);
  ASSERT_EQ(back.size(), s.size());
  EXPECT_EQ(back[1].repeat, 1);
  EXPECT_NEAR(back[1].input_current_a, 0.7, 1e-12);
  const auto planes = physics::average_sweeps(back);
  ASSERT_EQ(planes.size(), 2u);
  EXPECT_NEAR(planes[0].distal_m, 0.16, 1e-12);
  EXPECT_NEAR(planes[1].input_current_a[0], 0.6, 1e-12);
  EXPECT_NEAR(planes[1].rectified_voltage_v[0], 41.0, 1e-12);
  EXPECT_EQ(planes[1].repeats, 2);
}

TEST(SweepCsv, ColumnsInAnyOrder) {
  const auto s = physics::parse_sweep_csv("repeat,lateral_m,distal_m,rectified_voltage_v,input_current_a\n2,0.01,0.2,33,0.4\n", "t");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].repeat, 2);
  EXPECT_NEAR(s[0].distal_m, 0.2, 1e-12);
  EXPECT_NEAR(s[0].input_current_a, 0.4, 1e-12);
}

TEST(SweepCsv, ErrorsNameFileLineAndColumn) {
  const std::string hdr = "distal_m,lateral_m,input_current_a,rectified_voltage_v,repeat\n";
  auto message = [](const std::string& text) {
    try {
      physics::parse_sweep_csv(text, "f.csv");
    } catch (const physics::SweepFormatError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("# c\n" + hdr + "0.2,0,0.5,40,0\n0.2,0.001,abc,40,0\n"),
            "f.csv:4: column 3 (input_current_a): 'abc' is not a number");
  EXPECT_EQ(message(hdr + "0.2,0,0.5,40\n"), "f.csv:2: expected 5 fields, got 4");
  EXPECT_EQ(message("distal_m,lateral_m,input_current_a,repeat\n"), "f.csv:1: header lacks column 'rectified_voltage_v'");
  EXPECT_EQ(message("distal_m,lateral,input_current_a,rectified_voltage_v,repeat\n"),
            "f.csv:1: header column 2 'lateral' is not one of distal_m, lateral_m, input_current_a, rectified_voltage_v, repeat");
  EXPECT_EQ(message(hdr + "0.2,0,0.5,40,1.5\n"), "f.csv:2: column 5 (repeat): '1.5' is not a non-negative integer");
  EXPECT_EQ(message(hdr + "-0.2,0,0.5,40,1\n"), "f.csv:2: column 1 (distal_m): must be > 0");
  EXPECT_EQ(message(""), "f.csv:0: no header line (file is empty or only comments)");
  EXPECT_EQ(message(hdr), "f.csv:1: no data lines after the header");
  EXPECT_THROW(physics::read_sweep_csv("/nonexistent/sweeps.csv"), std::runtime_error);
}

TEST(Sweeps, GenerationIsReproducibleAndFollowsThePlan) {
  const auto& a = plant_sweeps(11);
  const physics::Plant plant(physics::default_plant_params());
  physics::SweepPlan plan;
  plan.distal_m = {0.16, 0.22, 0.30};
  plan.lateral_step_m = 0.002;
  plan.repeats = 3;
  std::mt19937_64 rng(11);
  const auto b = physics::generate_sweeps(plant, plan, rng);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.size(), 3u * 3u * 151u);
  for (std::size_t i = 0; i < a.size(); i += 97) {
    EXPECT_EQ(a[i].rectified_voltage_v, b[i].rectified_voltage_v);
    EXPECT_EQ(a[i].input_current_a, b[i].input_current_a);
  }
  EXPECT_NEAR(a.back().lateral_m, 0.30, 1e-12);
  EXPECT_EQ(a.back().repeat, 2);
}

TEST(ModelTool, MalformedSweepFileGivesDataErrorNamingLineAndColumn) {
  const std::string path = temp_path("broken.csv");
  std::ofstream(path) << "distal_m,lateral_m,input_current_a,rectified_voltage_v,repeat\n0.2,0,0.5,40,0\n0.2,0.001,0.5,4O,0\n";
  model::FitToolOptions opt;
  opt.sweeps_path = path;
  opt.out_path = temp_path("never.yaml");
  testing::internal::CaptureStderr();
  const int rc = model::run_fit(opt);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, model::kExitDataErr);
  EXPECT_NE(err.find(path + ":3: column 4 (rectified_voltage_v): '4O' is not a number"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(opt.out_path));
}
