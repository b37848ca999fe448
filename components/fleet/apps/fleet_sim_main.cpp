// ipt-fleet-sim: N simulated vehicles visiting M simulated nodes over DDS, to drive ipt-fleet
// without the full stack (see components/fleet/include/ipt/fleet/sim.hpp for the story).
#include "ipt/common/cli.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/fleet/sim_runner.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::fleet::sim_schema();
  ipt::cli::Program prog("ipt-fleet-sim", "Simulate a fleet of recharge vehicles and buried nodes over DDS", &schema);
  int vehicles = -1, nodes = -1;
  long long seed = -1;
  std::string truth;
  prog.app().add_option("--vehicles", vehicles, "Overrides fleet.vehicles")->check(CLI::Range(1, 1000));
  prog.app().add_option("--nodes", nodes, "Overrides fleet.nodes")->check(CLI::Range(1, 100000));
  prog.app().add_option("--seed", seed, "Overrides fleet.seed")->check(CLI::NonNegativeNumber);
  prog.app().add_option("--truth", truth, "Overrides fleet.truth_path");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::fleet::SimRunOptions o = ipt::fleet::sim_run_options(ctx.config);
    if (vehicles > 0) o.params.vehicles = vehicles;
    if (nodes > 0) o.params.nodes = nodes;
    if (seed >= 0) o.seed = static_cast<std::uint64_t>(seed);
    if (!truth.empty()) o.truth_path = truth;
    ipt::shutdown::install_handlers();
    ipt::dds::Participant participant(ctx.options.profiles_path, ctx.options.domain_id, "ipt-fleet-sim", ctx.options.qos_set);
    std::atomic<bool> stop{false};
    ipt::fleet::run_sim(o, participant, stop);
    return 0;
  });
}
