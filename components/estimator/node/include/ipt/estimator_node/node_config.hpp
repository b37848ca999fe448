// The ipt-estimator node's parameters, declared once, and their mapping onto the estimator
// library's SessionConfig and the protocol's ProtocolConfig.
#pragma once

#include <memory>
#include <string>

#include "ipt/common/config.hpp"
#include "ipt/estimator/alignment_session.hpp"
#include "ipt/estimator_node/alignment_loop.hpp"
#include "ipt/model/signal_model.hpp"

namespace ipt::estimator::node {

config::Schema estimator_node_schema();

// Throws config::ConfigError naming the key when a value the schema cannot check is wrong
// (e.g. a filter combination the library rejects).
SessionConfig session_config_from(const config::Config& cfg);
ProtocolConfig protocol_config_from(const config::Config& cfg);

// `model`: a model_factory spec (numerical | empirical:default | empirical:<file.yaml>).
// Throws config::ConfigError naming the key when it cannot be built.
std::shared_ptr<const model::SignalModel> load_model(const config::Config& cfg);

}  // namespace ipt::estimator::node
