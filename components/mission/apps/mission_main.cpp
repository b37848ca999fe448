// ipt-mission: the recharge mission state machine (see ipt/mission/mission_machine.hpp).
#include "ipt/common/cli.hpp"
#include "ipt/mission/mission_config.hpp"
#include "ipt/mission/mission_node.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::mission::mission_schema();
  ipt::cli::Program prog("ipt-mission", "Recharge mission controller: align, charge, collect, characterise", &schema);
  std::vector<std::string> overrides;
  prog.app().add_option("--set", overrides, "Override one config key: --set seed=7 (repeatable)");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    for (const std::string& kv : overrides) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw ipt::config::ConfigError("--set '" + kv + "': expected KEY=VALUE");
      cfg.set_from_text(kv.substr(0, eq), kv.substr(eq + 1));
    }
    return ipt::mission::run_mission_node(ctx.options, cfg);
  });
}
