#include "ipt/physics/ipt_link.hpp"

#include <cmath>
#include <stdexcept>

namespace ipt::physics {

namespace {
constexpr double kPi = 3.14159265358979323846;

std::string join(const std::string& prefix, const char* key) {
  return prefix.empty() ? std::string(key) : prefix + "." + key;
}
}  // namespace

double LinkParams::omega_rad_s() const { return 2.0 * kPi * frequency_hz; }

config::Schema link_schema() {
  const LinkParams d;
  config::Schema s;
  s.add_double("frequency_hz", d.frequency_hz, 1e3, 1e9, "Hz",
               "Transmission frequency f (Table 1: 13.56 MHz, omega = 85.2 Mrad/s)");
  s.add_double("input_voltage_v", d.input_voltage_v, 1.0, 1000.0, "V",
               "DC input voltage V_in of the Class EF inverter (Table 1)");
  s.add_double("load_ohm", d.load_ohm, 1.0, 1e6, "ohm",
               "Receiver load R_out on the rectifier output (Table 1: 200 ohm rheostat)");
  s.add_double("tx.radius_m", d.tx_radius_m, 0.01, 2.0, "m",
               "Transmitter loop radius (40 cm diameter copper-pipe coil)");
  s.add_int("tx.turns", d.tx_turns, 1, 100, "turns",
            "Transmitter turns; one turn reproduces the paper's 10 W at 20 cm");
  s.add_double("tx.current_rms_a", d.tx_current_rms_a, 0.0, 100.0, "A",
               "Primary coil rms current i_p, held constant by the load-independent Class EF inverter");
  s.add_double("tx.inductance_h", d.tx_inductance_h, 1e-9, 1e-3, "H",
               "Primary self-inductance L_p (Table 1 prints 1181 nF; it means nH)");
  s.add_double("tx.quality_factor", d.tx_quality_factor, 1.0, 1e5, "",
               "Primary coil quality factor Q_p (Table 1)");
  s.add_double("rx.side_m", d.rx_side_m, 0.01, 2.0, "m", "Receiver square PCB coil side (20 cm)");
  s.add_int("rx.turns", d.rx_turns, 1, 100, "turns", "Receiver turns N (Table 1)");
  s.add_double("rx.inductance_h", d.rx_inductance_h, 1e-9, 1e-3, "H",
               "Secondary self-inductance L_s (Table 1 prints 2470 nF; it means nH)");
  s.add_double("rx.quality_factor", d.rx_quality_factor, 1.0, 1e5, "",
               "Secondary coil quality factor Q_s (Table 1)");
  s.add_int("quadrature_order", d.quadrature_order, 2, 64, "nodes",
            "Gauss-Legendre nodes per receiver side for the flux integral (order^2 field samples)")
      .advanced();
  return s;
}

LinkParams link_params_from_config(const config::Config& cfg, const std::string& prefix) {
  LinkParams p;
  p.frequency_hz = cfg.get_double(join(prefix, "frequency_hz"));
  p.input_voltage_v = cfg.get_double(join(prefix, "input_voltage_v"));
  p.load_ohm = cfg.get_double(join(prefix, "load_ohm"));
  p.tx_radius_m = cfg.get_double(join(prefix, "tx.radius_m"));
  p.tx_turns = static_cast<int>(cfg.get_int(join(prefix, "tx.turns")));
  p.tx_current_rms_a = cfg.get_double(join(prefix, "tx.current_rms_a"));
  p.tx_inductance_h = cfg.get_double(join(prefix, "tx.inductance_h"));
  p.tx_quality_factor = cfg.get_double(join(prefix, "tx.quality_factor"));
  p.rx_side_m = cfg.get_double(join(prefix, "rx.side_m"));
  p.rx_turns = static_cast<int>(cfg.get_int(join(prefix, "rx.turns")));
  p.rx_inductance_h = cfg.get_double(join(prefix, "rx.inductance_h"));
  p.rx_quality_factor = cfg.get_double(join(prefix, "rx.quality_factor"));
  p.quadrature_order = static_cast<int>(cfg.get_int(join(prefix, "quadrature_order")));
  return p;
}

double induced_voltage_rms_v(double omega_rad_s, double turns, double flux_rms_wb) {
  return omega_rad_s * turns * std::abs(flux_rms_wb);
}

double mutual_inductance_h(double induced_voltage_rms_v, double omega_rad_s, double current_rms_a) {
  if (!(omega_rad_s > 0.0) || !(current_rms_a > 0.0)) {
    throw std::invalid_argument("mutual_inductance_h: omega and current must be > 0");
  }
  return std::abs(induced_voltage_rms_v) / (omega_rad_s * current_rms_a);
}

double coupling_factor(double mutual_inductance_h, double tx_inductance_h, double rx_inductance_h) {
  return mutual_inductance_h / std::sqrt(tx_inductance_h * rx_inductance_h);
}

double output_power_w(double voltage_rms_v, double load_ohm) {
  return voltage_rms_v * voltage_rms_v / load_ohm;
}

double link_efficiency(double coupling, double tx_quality_factor, double rx_quality_factor) {
  const double x = coupling * coupling * tx_quality_factor * rx_quality_factor;
  const double d = 1.0 + std::sqrt(1.0 + x);
  return x / (d * d);
}

double input_current_a(double output_power_w, double efficiency, double input_voltage_v) {
  if (!(efficiency > 0.0)) throw std::invalid_argument("input_current_a: efficiency must be > 0");
  return output_power_w / (efficiency * input_voltage_v);
}

LinkModel::LinkModel(LinkParams params)
    : params_(params),
      tx_{params.tx_radius_m, static_cast<double>(params.tx_turns), 0.0},
      integrator_(SquareCoil{params.rx_side_m, static_cast<double>(params.rx_turns)},
                  params.quadrature_order) {}

Eigen::Vector3d LinkModel::field_t(const Eigen::Vector3d& point_m) const {
  return loop_field_exact(tx_, params_.tx_current_rms_a, point_m);
}

double LinkModel::flux_wb(const RelativePose& pose) const {
  return std::abs(
      integrator_.flux_axisymmetric_wb([this](const Eigen::Vector3d& p) { return field_t(p); }, pose));
}

LinkState LinkModel::evaluate(const RelativePose& pose) const { return from_flux(flux_wb(pose)); }

LinkState LinkModel::from_flux(double flux_wb) const {
  const LinkParams& p = params_;
  const double w = p.omega_rad_s();
  LinkState s;
  s.flux_wb = std::abs(flux_wb);
  s.induced_voltage_v = induced_voltage_rms_v(w, p.rx_turns, s.flux_wb);
  s.mutual_inductance_h = mutual_inductance_h(s.induced_voltage_v, w, p.tx_current_rms_a);
  s.coupling = coupling_factor(s.mutual_inductance_h, p.tx_inductance_h, p.rx_inductance_h);
  s.efficiency = link_efficiency(s.coupling, p.tx_quality_factor, p.rx_quality_factor);
  s.rectified_voltage_v = s.induced_voltage_v;
  s.output_power_w = output_power_w(s.rectified_voltage_v, p.load_ohm);
  const double qq = p.tx_quality_factor * p.rx_quality_factor;
  const double x = s.coupling * s.coupling * qq;
  const double d = 1.0 + std::sqrt(1.0 + x);
  const double i2 = p.tx_current_rms_a * p.tx_current_rms_a;
  s.input_current_a =
      w * w * p.tx_inductance_h * p.rx_inductance_h * i2 * d * d / (p.load_ohm * qq * p.input_voltage_v);
  return s;
}

}  // namespace ipt::physics
