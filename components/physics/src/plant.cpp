#include "ipt/physics/plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ipt::physics {

RelativePose relative_pose(const TransmitterPose& tx, const ReceiverPose& rx) {
  RelativePose p;
  p.lateral_x_m = rx.x_m - tx.x_m;
  p.lateral_y_m = rx.y_m - tx.y_m;
  p.distal_m = tx.z_m - rx.z_m;
  p.tilt_rad = rx.tilt_rad;
  p.yaw_rad = rx.yaw_rad;
  if (!(p.distal_m > 0.0)) {
    throw std::invalid_argument("relative_pose: receiver must be below the transmitter (distal " +
                                std::to_string(p.distal_m) + " m)");
  }
  return p;
}

config::Schema plant_schema() {
  const PlantParams d;
  config::Schema s;
  s.include("link", link_schema());
  s.add_double("plant.rectifier.gain", d.rectifier_gain, 0.1, 4.0, "",
               "DC output per volt of induced rms EMF before the diode drop (eq. 6 assumes 1; the "
               "loaded Class D multiplier delivers a little less)");
  s.add_double("plant.rectifier.diode_drop_v", d.diode_drop_v, 0.0, 20.0, "V",
               "Total forward drop of the rectifier diodes in the conduction path; EMFs below it "
               "give 0 V");
  s.add_double("plant.inverter.idle_power_w", d.idle_power_w, 0.0, 50.0, "W",
               "Input power drawn with no receiver present (gate drive, controller)");
  s.add_double("plant.calibration.efficiency", d.calibration_efficiency, 0.01, 1.0, "",
               "End-to-end efficiency P_out/(V_in I_in) the plant must show at perfect alignment "
               "and plant.calibration.distal_m (paper: 40.8 % at 19.75 cm); sets the inverter "
               "efficiency");
  s.add_double("plant.calibration.distal_m", d.calibration_distal_m, 0.05, 1.0, "m",
               "Distal separation of the efficiency calibration point");
  s.add_double("plant.metal.radius_m", d.metal_radius_m, 0.005, 1.0, "m",
               "Radius of the effective eddy-current image loop standing in for nearby metal");
  s.add_double("plant.metal.axial_m", d.metal_axial_m, -0.5, 0.12, "m",
               "Height of the image loop above the transmitter plane (0: in the coil plane, like "
               "the inverter PCB and heat sinks inside the transmitter coil)");
  s.add_double("plant.metal.current_ratio", d.metal_current_ratio, 0.0, 1.0, "",
               "Opposing image-loop current as a fraction of the transmitter ampere-turns at "
               "plant.metal.reference_distal_m (scaled by s(h) elsewhere); 0 removes the field "
               "distortion");
  s.add_double("plant.metal.eddy_loss_fraction", d.metal_eddy_loss_fraction, 0.0, 20.0, "",
               "Eddy loss in the metal as a fraction of the rectifier input power at "
               "plant.metal.reference_distal_m (scaled by s(h)^2 elsewhere: loss ~ current^2); "
               "raises I_in at small distal separation");
  s.add_double("plant.metal.reference_distal_m", d.metal_reference_distal_m, 0.05, 1.0, "m",
               "Distal separation at which plant.metal.current_ratio and "
               "plant.metal.eddy_loss_fraction are stated");
  s.add_double("plant.metal.decay_length_m", d.metal_decay_length_m, 0.001, 10.0, "m",
               "s(h) = exp(-(h - reference_distal_m) / decay_length_m): how fast both metal "
               "effects fade as the receiver moves away from the transmitter-side metal");
  s.add_double("plant.noise.current_sd_a", d.current_noise_a, 0.0, 1.0, "A",
               "Standard deviation of the Gaussian noise on one I_in sample");
  s.add_double("plant.noise.voltage_sd_v", d.voltage_noise_v, 0.0, 50.0, "V",
               "Standard deviation of the Gaussian noise on one V_Rout sample");
  return s;
}

PlantParams plant_params_from_config(const config::Config& cfg, const std::string& prefix) {
  const std::string pre = prefix.empty() ? "" : prefix + ".";
  auto get = [&](const char* key) { return cfg.get_double(pre + key); };
  PlantParams p;
  p.link = link_params_from_config(cfg, pre + "link");
  p.rectifier_gain = get("plant.rectifier.gain");
  p.diode_drop_v = get("plant.rectifier.diode_drop_v");
  p.idle_power_w = get("plant.inverter.idle_power_w");
  p.calibration_efficiency = get("plant.calibration.efficiency");
  p.calibration_distal_m = get("plant.calibration.distal_m");
  p.metal_radius_m = get("plant.metal.radius_m");
  p.metal_axial_m = get("plant.metal.axial_m");
  p.metal_current_ratio = get("plant.metal.current_ratio");
  p.metal_eddy_loss_fraction = get("plant.metal.eddy_loss_fraction");
  p.metal_reference_distal_m = get("plant.metal.reference_distal_m");
  p.metal_decay_length_m = get("plant.metal.decay_length_m");
  p.current_noise_a = get("plant.noise.current_sd_a");
  p.voltage_noise_v = get("plant.noise.voltage_sd_v");
  return p;
}

PlantParams default_plant_params() { return PlantParams{}; }

PlantParams ideal_plant_params() {
  PlantParams p;
  p.rectifier_gain = 1.0;
  p.diode_drop_v = 0.0;
  p.idle_power_w = 0.0;
  p.metal_current_ratio = 0.0;
  p.metal_eddy_loss_fraction = 0.0;
  p.current_noise_a = 0.0;
  p.voltage_noise_v = 0.0;
  const LinkModel link(p.link);
  p.calibration_efficiency = link.evaluate(RelativePose{0.0, 0.0, p.calibration_distal_m, 0.0, 0.0}).efficiency;
  return p;
}

Plant::Plant(PlantParams params)
    : params_(params),
      link_(params.link),
      metal_{params.metal_radius_m, 1.0, params.metal_axial_m},
      metal_current_a_(-params.metal_current_ratio * params.link.tx_turns *
                       params.link.tx_current_rms_a) {
  const RelativePose cal{0.0, 0.0, params_.calibration_distal_m, 0.0, 0.0};
  // P_in = idle + X / eta_inv with X independent of eta_inv: solve for eta_inv.
  const PlantTruth unit = evaluate(cal, 1.0);
  const double x = unit.input_power_w - params_.idle_power_w;
  const double target_in = unit.output_power_w / params_.calibration_efficiency;
  const double budget = target_in - params_.idle_power_w;
  if (!(unit.output_power_w > 0.0) || !(budget > 0.0) || !(x > 0.0) || x > budget * (1.0 + 1e-12)) {
    throw std::invalid_argument(
        "Plant: plant.calibration.efficiency " + std::to_string(params_.calibration_efficiency) +
        " cannot be met at " + std::to_string(params_.calibration_distal_m) +
        " m with these losses (needs an inverter efficiency in (0, 1]; got " +
        std::to_string(budget > 0.0 ? x / budget : -1.0) + ")");
  }
  inverter_efficiency_ = std::min(1.0, x / budget);
}

PlantTruth Plant::evaluate(const RelativePose& pose, double eta_inv) const {
  const LinkParams& lp = params_.link;
  const SquareFluxIntegrator& integ = link_.integrator();
  const double flux_tx =
      integ.flux_axisymmetric_wb([this](const Eigen::Vector3d& p) { return link_.field_t(p); }, pose);
  // Both metal effects fade with distance from the metal (see plant.hpp).
  const double metal_scale =
      std::exp(-(pose.distal_m - params_.metal_reference_distal_m) / params_.metal_decay_length_m);
  double flux_metal = 0.0;
  if (params_.metal_current_ratio > 0.0) {
    flux_metal = metal_scale * integ.flux_axisymmetric_wb(
        [this](const Eigen::Vector3d& p) { return loop_field_exact(metal_, metal_current_a_, p); },
        pose);
  }
  PlantTruth t;
  t.distal_m = pose.distal_m;
  t.lateral_m = pose.lateral_m();
  t.flux_wb = std::abs(flux_tx + flux_metal);
  const double w = lp.omega_rad_s();
  t.induced_voltage_v = induced_voltage_rms_v(w, lp.rx_turns, t.flux_wb);
  const double m = mutual_inductance_h(t.induced_voltage_v, w, lp.tx_current_rms_a);
  t.coupling = coupling_factor(m, lp.tx_inductance_h, lp.rx_inductance_h);
  const double rs = w * lp.rx_inductance_h / lp.rx_quality_factor;
  const double v_dc = params_.rectifier_gain * t.induced_voltage_v * lp.load_ohm / (lp.load_ohm + rs) -
                      params_.diode_drop_v;
  t.rectified_voltage_v = std::max(0.0, v_dc);
  t.output_power_w = output_power_w(t.rectified_voltage_v, lp.load_ohm);
  const double p_rect = t.output_power_w + params_.diode_drop_v * t.rectified_voltage_v / lp.load_ohm;
  // Dissipation goes with the square of the induced eddy current.
  const double p_eddy = p_rect * params_.metal_eddy_loss_fraction * metal_scale * metal_scale;
  // P_rect / eta_eq8 written without the 0/0 at k -> 0 (see LinkModel::from_flux).
  double p_link = 0.0;
  if (p_rect > 0.0) p_link = p_rect / link_efficiency(t.coupling, lp.tx_quality_factor, lp.rx_quality_factor);
  t.input_power_w = params_.idle_power_w + (p_link + p_eddy) / eta_inv;
  t.input_current_a = t.input_power_w / lp.input_voltage_v;
  t.efficiency = t.input_power_w > 0.0 ? t.output_power_w / t.input_power_w : 0.0;
  return t;
}

PlantTruth Plant::truth(const RelativePose& pose) const { return evaluate(pose, inverter_efficiency_); }

PlantTruth Plant::truth(const TransmitterPose& tx, const ReceiverPose& rx) const {
  return truth(relative_pose(tx, rx));
}

PlantReading Plant::measure(const RelativePose& pose, std::mt19937_64& rng) const {
  return add_noise(truth(pose), rng);
}

PlantReading Plant::add_noise(const PlantTruth& t, std::mt19937_64& rng) const {
  std::normal_distribution<double> unit(0.0, 1.0);
  const double ni = unit(rng);
  const double nv = unit(rng);
  PlantReading r;
  r.input_current_a = std::max(0.0, t.input_current_a + params_.current_noise_a * ni);
  r.rectified_voltage_v = std::max(0.0, t.rectified_voltage_v + params_.voltage_noise_v * nv);
  return r;
}

PlantReading Plant::measure(const TransmitterPose& tx, const ReceiverPose& rx,
                            std::mt19937_64& rng) const {
  return measure(relative_pose(tx, rx), rng);
}

double Plant::efficiency(const TransmitterPose& tx, const ReceiverPose& rx) const {
  return truth(tx, rx).efficiency;
}

double Plant::peak_efficiency(double distal_m) const {
  auto eff = [&](double x) { return truth(RelativePose{x, 0.0, distal_m, 0.0, 0.0}).efficiency; };
  constexpr double kMax = 0.15;
  constexpr int kCoarse = 16;
  int best = 0;
  double best_eff = -1.0;
  for (int i = 0; i <= kCoarse; ++i) {
    const double e = eff(kMax * i / kCoarse);
    if (e > best_eff) {
      best_eff = e;
      best = i;
    }
  }
  // Golden-section refinement around the best coarse sample.
  double lo = kMax * std::max(0, best - 1) / kCoarse;
  double hi = kMax * std::min(kCoarse, best + 1) / kCoarse;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = hi - g * (hi - lo);
  double b = lo + g * (hi - lo);
  double fa = eff(a);
  double fb = eff(b);
  for (int it = 0; it < 30 && hi - lo > 1e-5; ++it) {
    if (fa > fb) {
      hi = b;
      b = a;
      fb = fa;
      a = hi - g * (hi - lo);
      fa = eff(a);
    } else {
      lo = a;
      a = b;
      fa = fb;
      b = lo + g * (hi - lo);
      fb = eff(b);
    }
  }
  return std::max({best_eff, fa, fb});
}

double Plant::efficiency_ratio(const TransmitterPose& tx, const ReceiverPose& rx) const {
  const RelativePose p = relative_pose(tx, rx);
  return truth(p).efficiency / peak_efficiency(p.distal_m);
}

}  // namespace ipt::physics
