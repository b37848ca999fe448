// The node's battery and charger. Energy bookkeeping in joules; the terminal voltage is a linear
// open-circuit curve between empty_v and full_v (a Li-ion cell between cut-off and float), which
// is enough for the bridge and the mission to see charging happen.
//
// Charge acceptance: with V_Rout at or above min_charge_voltage_v the charger takes
// P = min(V_Rout^2 / load_resistance_ohm, max_charge_power_w) * charge_efficiency.
// Spending: sleep_power_w always, tx_power_w during each frame's time on air. Below brownout_soc
// the radio is off (the node keeps measuring and storing).
#pragma once

#include <algorithm>

namespace ipt::node_sim {

struct BatteryParams {
  double capacity_j{3000.0};
  double empty_v{3.0};
  double full_v{4.2};
  double brownout_soc{0.02};
  double sleep_power_w{1e-4};
  double tx_power_w{0.4};
  double load_resistance_ohm{50.0};
  double charge_efficiency{0.8};
  double min_charge_voltage_v{3.5};
  double max_charge_power_w{5.0};
};

class Battery {
 public:
  Battery(BatteryParams p, double soc) : p_(p), soc_(std::clamp(soc, 0.0, 1.0)) {}

  // Advances by dt_s with the receiver delivering `rectified_voltage_v`; returns the charge
  // power accepted, W.
  double step(double dt_s, double rectified_voltage_v) {
    double charge_w = 0.0;
    if (rectified_voltage_v >= p_.min_charge_voltage_v) {
      charge_w = std::min(rectified_voltage_v * rectified_voltage_v / p_.load_resistance_ohm,
                          p_.max_charge_power_w) * p_.charge_efficiency;
    }
    add_j((charge_w - p_.sleep_power_w) * dt_s);
    return charge_w;
  }
  void spend_tx(double airtime_s) { add_j(-p_.tx_power_w * airtime_s); }

  double soc() const { return soc_; }
  double voltage_v() const { return p_.empty_v + (p_.full_v - p_.empty_v) * soc_; }
  bool brownout() const { return soc_ < p_.brownout_soc; }
  const BatteryParams& params() const { return p_; }

 private:
  void add_j(double e) { soc_ = std::clamp(soc_ + e / p_.capacity_j, 0.0, 1.0); }
  BatteryParams p_;
  double soc_;
};

}  // namespace ipt::node_sim
