#include "ipt/sensor/plant_source.hpp"

#include "ipt/physics/plant.hpp"

namespace ipt::sensor {

namespace {

class PlantSource final : public SignalSource {
 public:
  PlantSource(physics::PlantParams params, physics::ReceiverPose rx)
      : plant_(std::move(params)), rx_(rx) {}
  double input_current_a(double tx_x_m, double tx_y_m, std::mt19937_64& rng) const override {
    physics::TransmitterPose tx;
    tx.x_m = tx_x_m;
    tx.y_m = tx_y_m;
    tx.z_m = 0.0;
    return plant_.measure(tx, rx_, rng).input_current_a;
  }
  double input_voltage_v() const override { return plant_.params().link.input_voltage_v; }

 private:
  physics::Plant plant_;
  physics::ReceiverPose rx_;
};

}  // namespace

void add_plant_keys(config::Schema& s) {
  s.include("", physics::plant_schema());
  s.add_double("plant.receiver_x_m", 0.55, -1.0, 5.0, "m", "sim: hidden receiver centre x in the gantry frame (ground truth the estimator must find)");
  s.add_double("plant.receiver_y_m", 0.30, -1.0, 5.0, "m", "sim: hidden receiver centre y in the gantry frame");
  s.add_double("plant.distal_m", 0.20, 0.05, 1.0, "m", "sim: distal separation h, transmitter plane to receiver plane");
  s.add_double("plant.receiver_tilt_rad", 0.0, -0.8, 0.8, "rad", "sim: receiver coil tilt about its x edge").advanced();
  s.add_double("plant.receiver_yaw_rad", 0.0, -3.15, 3.15, "rad", "sim: receiver square turned about the vertical").advanced();
}

std::shared_ptr<const SignalSource> make_plant_source(const config::Config& cfg) {
  physics::ReceiverPose rx;
  rx.x_m = cfg.get_double("plant.receiver_x_m");
  rx.y_m = cfg.get_double("plant.receiver_y_m");
  rx.z_m = -cfg.get_double("plant.distal_m");
  rx.tilt_rad = cfg.get_double("plant.receiver_tilt_rad");
  rx.yaw_rad = cfg.get_double("plant.receiver_yaw_rad");
  return std::make_shared<PlantSource>(physics::plant_params_from_config(cfg), rx);
}

}  // namespace ipt::sensor
