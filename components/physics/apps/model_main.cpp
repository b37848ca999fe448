// ipt-model: generate plant sweeps, fit the empirical model, report model RMSE, time the models.
//   ipt-model [--config plant.yaml] sweep  --out sweeps.csv [--repeats 5] [--seed 1] ...
//   ipt-model fit    --sweeps sweeps.csv --out model.yaml
//   ipt-model report --sweeps sweeps.csv --empirical model.yaml --out-dir docs/results/models
//   ipt-model bench  [--empirical model.yaml] [--seed 1]
// --config takes the plant schema (components/physics/config/ipt_link.yaml is the shipped file).
#include <iostream>
#include <sstream>

#include "ipt/common/cli.hpp"
#include "ipt/model/model_factory.hpp"
#include "ipt/model/model_tool.hpp"
#include "ipt/physics/plant.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::physics::plant_schema();
  ipt::cli::Program prog("ipt-model", "IPT misalignment models: plant sweeps, empirical fit, RMSE report", &schema);
  CLI::App& app = prog.app();
  app.require_subcommand(0, 1);

  ipt::model::SweepToolOptions sweep;
  sweep.out_path = "sweeps.csv";
  CLI::App* s = app.add_subcommand("sweep", "Generate linear sweeps from the plant (CSV)");
  s->add_option("--out", sweep.out_path, "Output CSV")->capture_default_str();
  s->add_option("--repeats", sweep.repeats, "Repeats per plane")->check(CLI::Range(1, 1000));
  s->add_option("--seed", sweep.seed, "Seed of the noise generator");
  s->add_option("--distal-min", sweep.distal_min_m, "First plane, m")->check(CLI::Range(0.05, 1.0));
  s->add_option("--distal-max", sweep.distal_max_m, "Last plane, m")->check(CLI::Range(0.05, 1.0));
  s->add_option("--distal-step", sweep.distal_step_m, "Plane spacing, m")->check(CLI::Range(0.001, 1.0));
  s->add_option("--lateral-max", sweep.lateral_max_m, "Sweep length, m")->check(CLI::Range(0.0, 1.5));
  s->add_option("--lateral-step", sweep.lateral_step_m, "Sweep resolution, m")->check(CLI::Range(0.0001, 0.1));

  ipt::model::FitToolOptions fit;
  CLI::App* f = app.add_subcommand("fit", "Fit the eq. 15 empirical model to sweeps (YAML)");
  f->add_option("--sweeps", fit.sweeps_path, "Sweep CSV")->required()->check(CLI::ExistingFile);
  f->add_option("--out", fit.out_path, "Output model YAML")->required();
  f->add_option("--lateral-max", fit.lateral_max_m, "Fit range, m")->check(CLI::Range(0.01, 1.5));
  f->add_option("--label", fit.label, "What the sweeps are, recorded in the model file");

  ipt::model::ReportToolOptions report;
  CLI::App* r = app.add_subcommand("report", "RMSE of both models per plane (markdown + SVG)");
  r->add_option("--sweeps", report.sweeps_path, "Sweep CSV")->required()->check(CLI::ExistingFile);
  r->add_option("--empirical", report.empirical_path, "Empirical model YAML")->required()->check(CLI::ExistingFile);
  r->add_option("--out-dir", report.out_dir, "Output directory")->required();
  r->add_option("--lateral-max", report.lateral_max_m, "RMSE range, m")->check(CLI::Range(0.01, 1.5));
  r->add_option("--label", report.label, "What the sweeps are (seed, repeats), recorded in the report");

  ipt::model::BenchToolOptions bench;
  bench.empirical_path = ipt::model::default_empirical_model_path();
  CLI::App* b = app.add_subcommand("bench", "Time one model evaluation (ns)");
  b->add_option("--empirical", bench.empirical_path, "Empirical model YAML")->check(CLI::ExistingFile);
  b->add_option("--seed", bench.seed, "Seed of the query points");
  b->add_option("--evaluations", bench.evaluations, "Calls per case")->check(CLI::Range(1000L, 2000000000L));

  std::ostringstream cmd;
  for (int i = 0; i < argc; ++i) cmd << (i ? " " : "") << argv[i];

  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    const ipt::physics::PlantParams plant = ipt::physics::plant_params_from_config(ctx.config);
    if (*s) {
      sweep.command_line = cmd.str();
      return ipt::model::run_sweep(plant, sweep);
    }
    if (*f) return ipt::model::run_fit(fit);
    if (*r) return ipt::model::run_report(plant, report);
    if (*b) return ipt::model::run_bench(plant, bench);
    std::cerr << app.help() << "\nipt-model: one subcommand is required: sweep, fit, report or bench\n";
    return ipt::cli::kExitUsage;
  });
}
