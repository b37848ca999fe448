// ipt-mission: the recharge mission state machine (see ipt/mission/mission_machine.hpp).
#include "ipt/common/cli.hpp"
#include "ipt/mission/mission_config.hpp"
#include "ipt/mission/mission_node.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::mission::mission_schema();
  ipt::cli::Program prog("ipt-mission", "Recharge mission controller: align, charge, collect, characterise", &schema);
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    return ipt::mission::run_mission_node(ctx.options, cfg);
  });
}
