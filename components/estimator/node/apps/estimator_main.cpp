// ipt-estimator: runs one alignment at a time for the mission, over DDS.
#include "ipt/common/cli.hpp"
#include "ipt/estimator_node/estimator_node.hpp"
#include "ipt/estimator_node/node_config.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::estimator::node::estimator_node_schema();
  ipt::cli::Program prog("ipt-estimator",
                         "Coil-alignment estimator node: particle filter and planner driven by AlignmentControl",
                         &schema);
  std::vector<std::string> overrides;
  prog.app().add_option("--set", overrides, "Override one config key: --set planner.kind=mls (repeatable)");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    for (const std::string& kv : overrides) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw ipt::config::ConfigError("--set '" + kv + "': expected KEY=VALUE");
      cfg.set_from_text(kv.substr(0, eq), kv.substr(eq + 1));
    }
    return ipt::estimator::node::run_estimator_node(ctx.options, cfg);
  });
}
