// The work behind the `ipt-model` subcommands, kept out of main() so it can be tested.
// Each returns a process exit code: 0 ok, 65 (EX_DATAERR) for malformed input files (the message,
// naming file, line and column, goes to stderr), 73 (EX_CANTCREAT) when an output cannot be
// written; config errors propagate as ipt::config::ConfigError (exit 78 via ipt::cli::Program).
#pragma once

#include <cstdint>
#include <string>

#include "ipt/physics/plant.hpp"

namespace ipt::model {

constexpr int kExitDataErr = 65;
constexpr int kExitCantCreate = 73;

struct SweepToolOptions {
  std::string out_path;
  int repeats{5};
  std::uint64_t seed{1};
  double distal_min_m{0.16};
  double distal_max_m{0.30};
  double distal_step_m{0.02};
  double lateral_max_m{0.30};
  double lateral_step_m{0.001};
  std::string command_line;  // recorded as a comment in the CSV
};
int run_sweep(const physics::PlantParams& plant, const SweepToolOptions& opt);

struct FitToolOptions {
  std::string sweeps_path;
  std::string out_path;
  double lateral_max_m{0.30};
  std::string label;  // what the sweeps are, recorded in the model's `source`
};
int run_fit(const FitToolOptions& opt);

struct ReportToolOptions {
  std::string sweeps_path;
  std::string empirical_path;
  std::string out_dir;
  double lateral_max_m{0.30};
  std::string label;  // what the sweeps are (seed, repeats), recorded in the report
};
// Writes <out_dir>/report.md and the SVG plots next to it.
int run_report(const physics::PlantParams& plant, const ReportToolOptions& opt);

struct BenchToolOptions {
  std::string empirical_path;
  std::uint64_t seed{1};
  long evaluations{20000000};
};
// Prints ns per expected() call for the numerical (tabulated) and empirical models.
int run_bench(const physics::PlantParams& plant, const BenchToolOptions& opt);

}  // namespace ipt::model
