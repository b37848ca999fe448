// Where the simulated node's rectified voltage V_Rout comes from, given where the gantry holds the
// transmitter. One narrow method, picked by `plant.model`:
//   physics  the IPT plant of components/physics (truth at the hidden receiver pose)
//   spot     a Gaussian spot, peak_v * exp(-r^2 / (2 sigma^2)): cheap, for link-only tests
//   fixed    a constant: for bridge tests that do not care about alignment
#pragma once

#include <memory>
#include <string>

#include "ipt/common/config.hpp"

namespace ipt::node_sim {

class VoltageSource {
 public:
  virtual ~VoltageSource() = default;
  // V_Rout with the transmitter coil centred at (x, y) in the gantry frame and switched on.
  virtual double rectified_voltage_v(double tx_x_m, double tx_y_m) const = 0;
};

// Adds plant.* (and, when the physics library is built, link.* and the plant knobs) to `schema`.
void add_voltage_source_params(config::Schema& schema);
// Throws config::ConfigError when the chosen model is not available in this build.
std::unique_ptr<VoltageSource> make_voltage_source(const config::Config& cfg);

}  // namespace ipt::node_sim
