#include "ipt/node_sim/voltage_source.hpp"

#include <cmath>

#ifdef IPT_NODE_SIM_HAVE_PLANT
#include "ipt/physics/plant.hpp"
#endif

namespace ipt::node_sim {
namespace {

class FixedSource : public VoltageSource {
 public:
  explicit FixedSource(double v) : v_(v) {}
  double rectified_voltage_v(double, double) const override { return v_; }

 private:
  double v_;
};

class SpotSource : public VoltageSource {
 public:
  SpotSource(double x, double y, double peak, double sigma) : x_(x), y_(y), peak_(peak), sigma_(sigma) {}
  double rectified_voltage_v(double tx_x_m, double tx_y_m) const override {
    const double r2 = (tx_x_m - x_) * (tx_x_m - x_) + (tx_y_m - y_) * (tx_y_m - y_);
    return peak_ * std::exp(-r2 / (2.0 * sigma_ * sigma_));
  }

 private:
  double x_, y_, peak_, sigma_;
};

#ifdef IPT_NODE_SIM_HAVE_PLANT
class PlantSource : public VoltageSource {
 public:
  PlantSource(const config::Config& cfg)
      : plant_(physics::plant_params_from_config(cfg)) {
    rx_.x_m = cfg.get_double("plant.receiver_x_m");
    rx_.y_m = cfg.get_double("plant.receiver_y_m");
    rx_.z_m = -cfg.get_double("plant.distal_m");
  }
  double rectified_voltage_v(double tx_x_m, double tx_y_m) const override {
    physics::TransmitterPose tx{tx_x_m, tx_y_m, 0.0};
    return plant_.truth(tx, rx_).rectified_voltage_v;
  }

 private:
  physics::Plant plant_;
  physics::ReceiverPose rx_;
};
#endif

}  // namespace

void add_voltage_source_params(config::Schema& s) {
#ifdef IPT_NODE_SIM_HAVE_PLANT
  s.include("", physics::plant_schema());
  const std::string def = "physics";
#else
  const std::string def = "spot";
#endif
  s.add_string("plant.model", def,
               "where V_Rout comes from: physics (the IPT plant), spot (Gaussian), fixed (constant)",
               {"physics", "spot", "fixed"});
  s.add_double("plant.receiver_x_m", 0.4, -1.0, 2.0, "m", "hidden receiver centre x, gantry frame");
  s.add_double("plant.receiver_y_m", 0.4, -1.0, 2.0, "m", "hidden receiver centre y, gantry frame");
  s.add_double("plant.distal_m", 0.2, 0.05, 1.0, "m", "distal separation h below the transmitter plane");
  s.add_double("plant.spot_peak_v", 20.0, 0.0, 100.0, "V", "spot model: V_Rout when aligned").advanced();
  s.add_double("plant.spot_sigma_m", 0.08, 0.005, 1.0, "m", "spot model: lateral width").advanced();
  s.add_double("plant.fixed_v", 0.0, 0.0, 100.0, "V", "fixed model: V_Rout while the transmitter is near").advanced();
}

std::unique_ptr<VoltageSource> make_voltage_source(const config::Config& cfg) {
  const std::string& model = cfg.get_string("plant.model");
  if (model == "fixed") return std::make_unique<FixedSource>(cfg.get_double("plant.fixed_v"));
  if (model == "spot") {
    return std::make_unique<SpotSource>(cfg.get_double("plant.receiver_x_m"), cfg.get_double("plant.receiver_y_m"),
                                        cfg.get_double("plant.spot_peak_v"), cfg.get_double("plant.spot_sigma_m"));
  }
#ifdef IPT_NODE_SIM_HAVE_PLANT
  return std::make_unique<PlantSource>(cfg);
#else
  throw config::ConfigError("plant.model: 'physics' is not available in this build (components/physics "
                            "missing); expected spot or fixed");
#endif
}

}  // namespace ipt::node_sim
