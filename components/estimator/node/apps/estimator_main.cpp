// ipt-estimator: runs one alignment at a time for the mission, over DDS.
#include "ipt/common/cli.hpp"
#include "ipt/estimator_node/estimator_node.hpp"
#include "ipt/estimator_node/node_config.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::estimator::node::estimator_node_schema();
  ipt::cli::Program prog("ipt-estimator",
                         "Coil-alignment estimator node: particle filter and planner driven by AlignmentControl",
                         &schema);
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    return ipt::estimator::node::run_estimator_node(ctx.options, cfg);
  });
}
