// ipt-actuator: takes GantryCommand, drives the gantry (driver sim | grbl), publishes GantryState.
#include "ipt/actuator/actuator_config.hpp"
#include "ipt/actuator/actuator_node.hpp"
#include "ipt/common/cli.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::actuator::actuator_schema();
  ipt::cli::Program prog("ipt-actuator", "Gantry actuator: GantryCommand in, GantryState out", &schema);
  std::string driver;
  std::vector<std::string> overrides;
  prog.app().add_option("--driver", driver, "Override the config key `driver` (sim | grbl)");
  prog.app().add_option("--set", overrides, "Override one config key: --set grbl.port=/tmp/grbl (repeatable)");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    if (!driver.empty()) cfg.set_from_text("driver", driver);
    for (const std::string& kv : overrides) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw ipt::config::ConfigError("--set '" + kv + "': expected KEY=VALUE");
      cfg.set_from_text(kv.substr(0, eq), kv.substr(eq + 1));
    }
    return ipt::actuator::run_actuator_node(ctx.options, cfg);
  });
}
