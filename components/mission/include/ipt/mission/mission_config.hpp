// ipt-mission's parameters, declared once, and the physics hooks (model efficiency, model fitting).
#pragma once

#include <string>

#include "ipt/common/config.hpp"
#include "ipt/mission/mission_machine.hpp"

namespace ipt::mission {

config::Schema mission_schema();
MissionConfig mission_config_from(const config::Config& cfg);

// Efficiency from the signal model (`model`) and the fitting of sweeps into a new model file.
// Throws config::ConfigError naming `model` when it cannot be built.
ModelHooks make_model_hooks(const config::Config& cfg);

}  // namespace ipt::mission
