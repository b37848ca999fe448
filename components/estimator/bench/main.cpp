// ipt-bench: the estimator's benchmarks.
//   ipt-bench align --scenario FILE.yaml [--trials N] [--seed S] [--variants a,b,...] [--json]
//                   [--trace K] [--per-trial FILE.csv]
//   ipt-bench update [--seed S] [--particles 1875,100000,1000000] [--seconds T]
//   ipt-bench dds-loop [--rounds N] [--domain D]   (ipt-sensor and ipt-actuator against a raw echo)
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "ipt/common/cli.hpp"
#include "ipt/dds/dds_loop_bench.hpp"
#include "ipt/estimator/bench/align.hpp"
#include "ipt/estimator/bench/update.hpp"
#include "ipt/model/model_factory.hpp"

int main(int argc, char** argv) {
  using namespace ipt::estimator::bench;
  // The scenario file carries the physics of a run; the config only says how the tool reports.
  ipt::config::Schema schema;
  schema.add_bool("progress", true, "Print per-variant progress of `align` on stderr");
  ipt::cli::Program prog("ipt-bench", "Alignment and compute benchmarks of the estimator", &schema);
  CLI::App& app = prog.app();
  app.require_subcommand(1);
  std::string scenario_path;
  AlignOptions align;
  std::string variants = "sis2d_i,sis2d_v,sis2d_c,sir2d_i,sir2d_v,sir2d_i_kernel,sir2d_v_kernel,sis3d_i,sis3d_v,ours";
  bool json = false;
  CLI::App* a = app.add_subcommand("align", "Seeded alignment trials on the plant simulator");
  a->add_option("--scenario", scenario_path, "Scenario YAML (required)")->check(CLI::ExistingFile);
  a->add_option("--trials", align.trials, "Trials per variant")->check(CLI::Range(1, 1000000));
  a->add_option("--seed", align.seed, "Seed of the whole run (printed)");
  a->add_option("--variants", variants, "Comma-separated variant names");
  a->add_flag("--json", json, "Print JSON instead of the table");
  a->add_option("--trace", align.trace_trial, "Print the decisions of this trial to stderr");
  a->add_option("--per-trial", align.per_trial_csv, "Write one CSV row per trial to this file");
  a->add_option("--trace-svg", align.trace_svg, "With --trace N: draw that trial's paths (every variant) as SVG");
  a->add_option("--path-cost-per-m", align.path_cost_per_m,
                "Our variants: planner's travel price, nats per metre (default: the variant's)")
      ->check(CLI::Range(0.0, 100.0));
  a->add_option("--remaining-path-weight", align.remaining_path_weight,
                "Our variants: weight of the expected distance left after a move (default: the variant's)")
      ->check(CLI::Range(0.0, 10.0));
  a->add_option("--stop-mode-m", align.stop_mode_m,
                "Our variants: the stop needs the mode this close to the gantry, m (0 = off; default: the variant's)")
      ->check(CLI::Range(0.0, 0.05));
  std::uint64_t update_seed = 1;
  std::vector<std::size_t> sizes = {1875, 100000, 1000000};
  double seconds = 1.0;
  std::string model_spec = "empirical:default";
  CLI::App* u = app.add_subcommand("update", "ns per particle of a weight update and a resampling");
  u->add_option("--seed", update_seed, "Seed (printed)");
  u->add_option("--particles", sizes, "Particle counts")->delimiter(',');
  u->add_option("--seconds", seconds, "Measuring time per figure")->check(CLI::Range(0.01, 60.0));
  u->add_option("--model", model_spec, "Signal model spec (ipt::model factory)");
  ipt::dds::bench::LoopOptions loop;
  CLI::App* l = app.add_subcommand("dds-loop",
                                   "Measurement and gantry round trips of ipt-sensor and ipt-actuator against a raw Fast "
                                   "DDS echo (same types, same QoS roles), in one run");
  l->fallthrough();  // --domain, --profiles, --qos-set after the subcommand too
  l->add_option("--rounds", loop.rounds, "Round trips per path")->check(CLI::Range(10, 1000000));
  l->add_option("--timeout-s", loop.timeout_s, "A later answer counts as lost, s")->check(CLI::Range(0.01, 60.0));
  std::string echo_vehicle;
  CLI::App* e = app.add_subcommand("dds-echo", "The raw echo of dds-loop (started by it)");
  e->fallthrough();
  e->add_option("--vehicle", echo_vehicle, "Vehicle id it answers")->required();

  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    if (*l) {
      loop.bin_dir = std::filesystem::read_symlink("/proc/self/exe").parent_path().string();
      loop.profiles_path = ctx.options.profiles_path;
      loop.qos_set = ctx.options.qos_set;
      loop.domain_id = ctx.options.domain_id;
      return ipt::dds::bench::run_loop(loop);
    }
    if (*e) return ipt::dds::bench::run_echo(ctx.options.profiles_path, ctx.options.qos_set, ctx.options.domain_id, echo_vehicle);
    if (*a) {
      if (scenario_path.empty()) {
        std::cerr << "ipt-bench align: --scenario FILE.yaml is required "
                     "(see components/estimator/bench/scenarios/)\n";
        return ipt::cli::kExitUsage;
      }
      const Scenario scenario = load_scenario(scenario_path);
      align.variants.clear();
      std::stringstream ss(variants);
      for (std::string v; std::getline(ss, v, ',');) {
        if (v.empty()) continue;
        const auto& known = known_variants();
        if (std::find(known.begin(), known.end(), v) == known.end()) {
          std::string all;
          for (const auto& k : known) all += " " + k;
          std::cerr << "ipt-bench: --variants: unknown variant '" << v << "'; known:" << all << "\n";
          return ipt::cli::kExitUsage;
        }
        align.variants.push_back(v);
      }
      if (ctx.config.get_bool("progress")) {
        align.progress = [](const std::string& v, int done, int total) {
          std::cerr << "ipt-bench align: " << v << " " << done << "/" << total << "\n";
        };
      }
      std::cerr << "ipt-bench align: scenario " << scenario.name << ", seed " << align.seed << ", "
                << align.trials << " trials per variant\n";
      const auto stats = run_align(scenario, align);
      std::cout << (json ? format_json(scenario, align.seed, stats)
                         : format_table(scenario, align.seed, stats));
      return 0;
    }
    const auto model = ipt::model::make_signal_model(model_spec);
    std::cout << format_update(run_update(*model, sizes, update_seed, seconds), update_seed,
                               model->name());
    return 0;
  });
}
