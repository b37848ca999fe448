#include "ipt/model/model_tool.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <iostream>
#include <random>
#include <sstream>

#include "ipt/common/config.hpp"
#include "ipt/model/empirical_model.hpp"
#include "ipt/model/model_report.hpp"
#include "ipt/model/numerical_model.hpp"
#include "ipt/physics/sweep.hpp"

namespace ipt::model {

namespace {

std::string fmt(const char* f, double v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// A plant whose knobs cannot meet the calibration is an invalid config (exit 78), not a crash.
physics::Plant make_plant(const physics::PlantParams& params) {
  try {
    return physics::Plant(params);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(e.what());
  }
}

// RMSE against the noiseless plant at distal separations between the measured planes: what the
// h interpolation of the empirical model costs (the 3-D filter evaluates any h).
std::string between_planes(const physics::Plant& plant, const SignalModel& numerical,
                           const EmpiricalSignalModel& empirical, double lateral_max_m) {
  std::ostringstream md;
  md << "### Between the measured planes (empirical model interpolated in h)\n\n"
     << "RMSE against the noiseless plant on a 2 mm lateral grid, 0 <= r <= " << lateral_max_m
     << " m, at distal separations that were never swept.\n\n"
     << "| Distal Separation (cm) | numerical V | numerical mA | empirical V | empirical mA |\n"
     << "|---:|---:|---:|---:|---:|\n";
  for (double h : {0.17, 0.19, 0.1975, 0.21, 0.23, 0.25, 0.27, 0.29}) {
    double nv = 0, ni = 0, ev = 0, ei = 0;
    int n = 0;
    for (double r = 0.0; r <= lateral_max_m + 1e-9; r += 0.002, ++n) {
      const physics::PlantTruth t = plant.truth(physics::RelativePose{r, 0.0, h, 0.0, 0.0});
      auto sq = [](double x) { return x * x; };
      nv += sq(numerical.expected(SignalKind::kRectifiedVoltage, r, h) - t.rectified_voltage_v);
      ni += sq(numerical.expected(SignalKind::kInputCurrent, r, h) - t.input_current_a);
      ev += sq(empirical.expected(SignalKind::kRectifiedVoltage, r, h) - t.rectified_voltage_v);
      ei += sq(empirical.expected(SignalKind::kInputCurrent, r, h) - t.input_current_a);
    }
    md << "| " << fmt("%.2f", h * 100) << " | " << fmt("%.2f", std::sqrt(nv / n)) << " | "
       << fmt("%.1f", 1e3 * std::sqrt(ni / n)) << " | " << fmt("%.3f", std::sqrt(ev / n)) << " | "
       << fmt("%.2f", 1e3 * std::sqrt(ei / n)) << " |\n";
  }
  md << "\n";
  return md.str();
}

}  // namespace

int run_sweep(const physics::PlantParams& plant_params, const SweepToolOptions& opt) {
  const physics::Plant plant = make_plant(plant_params);
  physics::SweepPlan plan;
  plan.distal_m = physics::distal_range(opt.distal_min_m, opt.distal_max_m, opt.distal_step_m);
  plan.lateral_max_m = opt.lateral_max_m;
  plan.lateral_step_m = opt.lateral_step_m;
  plan.repeats = opt.repeats;
  std::mt19937_64 rng(opt.seed);
  const auto samples = physics::generate_sweeps(plant, plan, rng);
  std::ostringstream comment;
  comment << "linear misalignment sweeps generated from the IPT plant (ground truth + sensor noise)\n"
          << "seed " << opt.seed << ", " << opt.repeats << " repeats, " << plan.distal_m.size()
          << " distal planes, lateral 0.." << opt.lateral_max_m << " m step " << opt.lateral_step_m << " m\n"
          << "format: components/physics/include/ipt/physics/sweep.hpp\n";
  if (!opt.command_line.empty()) comment << "command: " << opt.command_line << "\n";
  try {
    physics::write_sweep_csv(opt.out_path, samples, comment.str());
  } catch (const std::runtime_error& e) {
    std::cerr << "ipt-model sweep: " << e.what() << "\n";
    return kExitCantCreate;
  }
  std::cout << "wrote " << samples.size() << " samples (" << plan.distal_m.size() << " planes x "
            << opt.repeats << " repeats) to " << opt.out_path << " (seed " << opt.seed << ")\n";
  return 0;
}

int run_fit(const FitToolOptions& opt) {
  std::vector<physics::SweepSample> samples;
  try {
    samples = physics::read_sweep_csv(opt.sweeps_path);
  } catch (const std::runtime_error& e) {
    std::cerr << "ipt-model fit: " << e.what() << "\n";
    return kExitDataErr;
  }
  const std::string source = "fitted from " + std::filesystem::path(opt.sweeps_path).filename().string() +
                             (opt.label.empty() ? "" : " (" + opt.label + ")");
  const EmpiricalSignalModel model = fit_empirical_model(samples, opt.lateral_max_m, source);
  try {
    model.save_yaml(opt.out_path);
  } catch (const std::runtime_error& e) {
    std::cerr << "ipt-model fit: " << e.what() << "\n";
    return kExitCantCreate;
  }
  std::cout << "fitted " << model.planes().size() << " planes from " << opt.sweeps_path << " -> " << opt.out_path << "\n";
  for (const EmpiricalPlane& p : model.planes()) {
    std::printf("  h = %.3f m: current w = %.3f rad/m rmse %.3f mA | voltage w = %.3f rad/m rmse %.3f V\n",
                p.distal_m, p.current.w_rad_m, p.current_rmse_a * 1e3, p.voltage.w_rad_m, p.voltage_rmse_v);
  }
  return 0;
}

int run_report(const physics::PlantParams& plant_params, const ReportToolOptions& opt) {
  std::vector<physics::SweepSample> samples;
  std::unique_ptr<EmpiricalSignalModel> empirical;
  try {
    samples = physics::read_sweep_csv(opt.sweeps_path);
    empirical = std::make_unique<EmpiricalSignalModel>(EmpiricalSignalModel::load_yaml(opt.empirical_path));
  } catch (const std::runtime_error& e) {
    std::cerr << "ipt-model report: " << e.what() << "\n";
    return kExitDataErr;
  }
  const std::vector<physics::SweepPlane> planes = physics::average_sweeps(samples);
  const NumericalSignalModel numerical(plant_params.link);
  const physics::Plant plant = make_plant(plant_params);
  const std::vector<PlaneRmse> rows = compute_rmse(planes, numerical, *empirical, opt.lateral_max_m);

  std::ostringstream pre;
  pre << "# Misalignment models against plant sweeps\n\n"
      << "Generated by `ipt-model report`; do not edit by hand. Regenerate with "
      << "`docs/results/models/regenerate.sh`.\n\n";
  namespace fs = std::filesystem;
  const std::string sweeps_name = fs::path(opt.sweeps_path).filename().string();
  std::error_code ec;
  std::string model_name = fs::proximate(opt.empirical_path, ec).string();
  if (ec) model_name = opt.empirical_path;
  pre << "- sweeps: `" << sweeps_name << "`" << (opt.label.empty() ? "" : " (" + opt.label + ")") << ": "
      << planes.size() << " planes, "
      << (planes.empty() ? 0 : planes.front().repeats) << " repeats averaged per plane, RMSE over "
      << "0 <= r <= " << opt.lateral_max_m << " m)\n"
      << "- numerical model: eqs. 1-8, Table 1 (`NumericalSignalModel`, tabulated)\n"
      << "- empirical model: `" << model_name << "` (" << empirical->source() << ")\n";

  // The paper's stated figures, checked on the models used here.
  const physics::LinkState n20 = numerical.link().evaluate(physics::RelativePose{0, 0, 0.20, 0, 0});
  const physics::LinkState n1975 = numerical.link().evaluate(physics::RelativePose{0, 0, 0.1975, 0, 0});
  const physics::PlantTruth p1975 = plant.truth(physics::RelativePose{0, 0, 0.1975, 0, 0});
  const physics::PlantTruth p20 = plant.truth(physics::RelativePose{0, 0, 0.20, 0, 0});
  const double v30 = numerical.link().evaluate(physics::RelativePose{0.30, 0, 0.20, 0, 0}).rectified_voltage_v;
  const double v35 = numerical.link().evaluate(physics::RelativePose{0.35, 0, 0.20, 0, 0}).rectified_voltage_v;
  std::ostringstream app;
  app << "### The paper's stated figures\n\n"
      << "| quantity | paper | here |\n|---|---:|---:|\n"
      << "| numerical P_out at h = 20 cm, aligned (eq. 6) | ~10 W | " << fmt("%.2f W", n20.output_power_w) << " |\n"
      << "| numerical U_s at h = 20 cm, aligned (eq. 3) | - | " << fmt("%.1f V", n20.induced_voltage_v) << " |\n"
      << "| numerical coupling k at 20 cm (eq. 5) | - | " << fmt("%.4f", n20.coupling) << " |\n"
      << "| numerical link efficiency at 19.75 cm (eq. 8) | - | " << fmt("%.1f %%", 100 * n1975.efficiency) << " |\n"
      << "| plant end-to-end efficiency at 19.75 cm, aligned | 40.8 % | " << fmt("%.1f %%", 100 * p1975.efficiency) << " |\n"
      << "| plant P_out / I_in at 20 cm, aligned | 10 W / - | " << fmt("%.2f W", p20.output_power_w) << " / "
      << fmt("%.0f mA", 1e3 * p20.input_current_a) << " |\n"
      << "| plant inverter efficiency (solved) | - | " << fmt("%.3f", plant.inverter_efficiency()) << " |\n"
      << "| numerical V(r) / V(0) at h = 20 cm, r = 30 / 35 cm | usable to ~30 cm | "
      << fmt("%.3f", v30 / n20.rectified_voltage_v) << " / " << fmt("%.3f", v35 / n20.rectified_voltage_v) << " |\n\n"
      << between_planes(plant, numerical, *empirical, opt.lateral_max_m)
      << "Plots: `voltage_planes.svg`, `current_planes.svg` (measured vs models per plane, like Fig. 5), "
      << "`voltage_measured_vs_numerical.svg`, `current_measured_vs_numerical.svg` (like Fig. 6a/b), "
      << "`voltage_measured_vs_empirical.svg`, `current_measured_vs_empirical.svg`.\n";

  try {
    fs::create_directories(opt.out_dir);
    const fs::path dir(opt.out_dir);
    {
      std::ofstream md(dir / "report.md");
      if (!md) throw std::runtime_error("cannot write " + (dir / "report.md").string());
      md << render_markdown(rows, pre.str(), app.str());
    }
    write_planes_svg((dir / "voltage_planes.svg").string(), SignalKind::kRectifiedVoltage, planes, numerical, *empirical, opt.lateral_max_m);
    write_planes_svg((dir / "current_planes.svg").string(), SignalKind::kInputCurrent, planes, numerical, *empirical, opt.lateral_max_m);
    write_measured_vs_predicted_svg((dir / "voltage_measured_vs_numerical.svg").string(), SignalKind::kRectifiedVoltage, planes, numerical, "numerical model", opt.lateral_max_m);
    write_measured_vs_predicted_svg((dir / "current_measured_vs_numerical.svg").string(), SignalKind::kInputCurrent, planes, numerical, "numerical model", opt.lateral_max_m);
    write_measured_vs_predicted_svg((dir / "voltage_measured_vs_empirical.svg").string(), SignalKind::kRectifiedVoltage, planes, *empirical, "empirical model", opt.lateral_max_m);
    write_measured_vs_predicted_svg((dir / "current_measured_vs_empirical.svg").string(), SignalKind::kInputCurrent, planes, *empirical, "empirical model", opt.lateral_max_m);
  } catch (const std::exception& e) {
    std::cerr << "ipt-model report: " << e.what() << "\n";
    return kExitCantCreate;
  }
  std::printf("%-8s %12s %12s %12s %12s\n", "h (cm)", "num V", "num mA", "emp V", "emp mA");
  for (const PlaneRmse& r : rows) {
    std::printf("%-8.0f %12.3f %12.2f %12.4f %12.3f\n", r.distal_m * 100, r.numerical_voltage_v,
                r.numerical_current_a * 1e3, r.empirical_voltage_v, r.empirical_current_a * 1e3);
  }
  std::cout << "wrote " << (fs::path(opt.out_dir) / "report.md").string() << " and 6 SVG plots\n";
  return 0;
}

int run_bench(const physics::PlantParams& plant_params, const BenchToolOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const NumericalSignalModel numerical(plant_params.link);
  const double build_s = std::chrono::duration<double>(clock::now() - t0).count();
  std::unique_ptr<EmpiricalSignalModel> empirical;
  try {
    empirical = std::make_unique<EmpiricalSignalModel>(EmpiricalSignalModel::load_yaml(opt.empirical_path));
  } catch (const std::runtime_error& e) {
    std::cerr << "ipt-model bench: " << e.what() << "\n";
    return kExitDataErr;
  }
  // Query points drawn up front so the generator's cost is not timed: r over the particle
  // filter's range, h over the measured planes.
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> ur(0.0, 1.1), uh(0.16, 0.30);
  constexpr std::size_t kPoints = 4096;
  std::vector<double> r(kPoints), h(kPoints);
  for (std::size_t i = 0; i < kPoints; ++i) {
    r[i] = ur(rng);
    h[i] = uh(rng);
  }
  std::printf("ipt-model bench: seed %llu, %ld evaluations per case, numerical table built in %.3f s\n",
              static_cast<unsigned long long>(opt.seed), opt.evaluations, build_s);
  auto time_model = [&](const SignalModel& m, SignalKind kind) {
    volatile double sink = 0.0;
    double acc = 0.0;
    for (std::size_t i = 0; i < kPoints; ++i) acc += m.expected(kind, r[i], h[i]);  // warm the caches
    const auto start = clock::now();
    for (long n = 0; n < opt.evaluations; ++n) {
      const std::size_t i = static_cast<std::size_t>(n) & (kPoints - 1);
      acc += m.expected(kind, r[i], h[i]);
    }
    const double ns = std::chrono::duration<double, std::nano>(clock::now() - start).count() / opt.evaluations;
    sink = acc;
    (void)sink;
    std::printf("  %-22s %-8s %7.2f ns/eval\n", m.name().c_str(), to_string(kind), ns);
  };
  for (SignalKind k : {SignalKind::kInputCurrent, SignalKind::kRectifiedVoltage}) time_model(numerical, k);
  for (SignalKind k : {SignalKind::kInputCurrent, SignalKind::kRectifiedVoltage}) time_model(*empirical, k);
  // The plant is ground truth, not a per-particle model; its cost matters for simulations.
  const physics::Plant plant = make_plant(plant_params);
  std::uniform_real_distribution<double> uxy(-0.4, 0.4);
  constexpr int kPlantCalls = 2000;
  std::vector<physics::RelativePose> poses;
  for (int i = 0; i < kPlantCalls; ++i) poses.push_back(physics::RelativePose{uxy(rng), uxy(rng), uh(rng), 0.0, 0.0});
  double acc = 0.0;
  const auto start = clock::now();
  for (const physics::RelativePose& p : poses) acc += plant.truth(p).input_current_a;
  const double us = std::chrono::duration<double, std::micro>(clock::now() - start).count() / kPlantCalls;
  std::printf("  %-22s %-8s %7.2f us/eval (x, y offsets; %s)\n", "plant truth", "both", us, acc > 0 ? "ok" : "?");
  return 0;
}

}  // namespace ipt::model
