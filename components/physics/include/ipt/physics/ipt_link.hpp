// The numerical model of the IPT link: eqs. 1-8 of the reference paper, with Table 1 as defaults.
//
//   eq. 1  B from Biot-Savart of the round transmitter loop     (loop_field.hpp)
//   eq. 2  flux Phi through the square receiver, B . dA          (receiver_flux.hpp)
//   eq. 3  U_s,rms = omega * N * Phi_rms                          induced_voltage_rms_v()
//   eq. 4  L_ps = U_s / (omega * i_p)                             mutual_inductance_h()
//   eq. 5  k = L_ps / sqrt(L_p L_s)                               coupling_factor()
//   eq. 6  P_out = V_Rout^2 / R_out ~= U_s,rms^2 / R_out          output_power_w()
//   eq. 7  I_in = P_out / (eta * V_in)                            input_current_a()
//   eq. 8  eta = k^2 Qp Qs / (1 + sqrt(1 + k^2 Qp Qs))^2          link_efficiency()
//
// Calibration note (checked by tests/physics/test_physics_link.cpp): with Table 1 and a one-turn
// transmitter these equations give 9.1 W into 200 ohm at 20 cm and perfect alignment, matching the
// paper's "10 W" without any fudge factor. They do NOT give the paper's 40 % efficiency: eq. 8 is the
// coil-to-coil efficiency at optimum load (about 95 % here), and the paper itself notes it omits the
// inverter's switching losses. This numerical model keeps eq. 8 literally (it is the paper's "pure
// numerical model" whose RMSE Table 2 reports); the end-to-end 40.8 % is a property of the plant
// (plant.hpp), which adds inverter, rectifier and metal losses.
//
// Magnitudes only: signals are rms magnitudes and the sign of the flux is dropped (the rectified
// voltage and the input current do not see it).
#pragma once

#include <string>

#include "ipt/common/config.hpp"
#include "ipt/physics/loop_field.hpp"
#include "ipt/physics/receiver_flux.hpp"

namespace ipt::physics {

struct LinkParams {
  double frequency_hz{13.56e6};
  double input_voltage_v{40.0};
  double load_ohm{200.0};
  double tx_radius_m{0.2};
  int tx_turns{1};
  double tx_current_rms_a{6.25};
  double tx_inductance_h{1181e-9};
  double tx_quality_factor{767.0};
  double rx_side_m{0.2};
  int rx_turns{2};
  double rx_inductance_h{2470e-9};
  double rx_quality_factor{767.0};
  int quadrature_order{12};

  double omega_rad_s() const;
};

// Declares every link parameter (Table 1 defaults, ranges, units) with keys relative to the
// schema, e.g. "frequency_hz", "tx.radius_m", taking the defaults from LinkParams{} (declared
// once). Include it under a prefix ("link") in a component schema.
config::Schema link_schema();
// Reads the keys declared by link_schema() under `prefix` ("" for none) from a validated Config.
LinkParams link_params_from_config(const config::Config& cfg, const std::string& prefix = "link");

// eq. 3, rms magnitude.
double induced_voltage_rms_v(double omega_rad_s, double turns, double flux_rms_wb);
// eq. 4, magnitude.
double mutual_inductance_h(double induced_voltage_rms_v, double omega_rad_s, double current_rms_a);
// eq. 5.
double coupling_factor(double mutual_inductance_h, double tx_inductance_h, double rx_inductance_h);
// eq. 6.
double output_power_w(double voltage_rms_v, double load_ohm);
// eq. 8.
double link_efficiency(double coupling, double tx_quality_factor, double rx_quality_factor);
// eq. 7. eta must be > 0; see LinkModel::from_flux for the k -> 0 limit.
double input_current_a(double output_power_w, double efficiency, double input_voltage_v);

struct LinkState {
  double flux_wb{0.0};               // per receiver turn, rms magnitude
  double induced_voltage_v{0.0};     // U_s,rms
  double mutual_inductance_h{0.0};   // L_ps
  double coupling{0.0};              // k
  double efficiency{0.0};            // eq. 8
  double output_power_w{0.0};        // eq. 6
  double input_current_a{0.0};       // eq. 7
  double rectified_voltage_v{0.0};   // eq. 6's approximation V_Rout ~= U_s,rms
};

class LinkModel {
 public:
  explicit LinkModel(LinkParams params);

  const LinkParams& params() const { return params_; }
  const CircularLoop& transmitter() const { return tx_; }
  const SquareFluxIntegrator& integrator() const { return integrator_; }

  // B of the transmitter at a point of its frame, T rms.
  Eigen::Vector3d field_t(const Eigen::Vector3d& point_m) const;
  // Flux through one receiver turn, Wb rms magnitude (~30 us: precompute for hot loops).
  double flux_wb(const RelativePose& pose) const;
  LinkState evaluate(const RelativePose& pose) const;
  // eqs. 3-8 from a flux. I_in uses the identity P_out/eta = w^2 Lp Ls i_p^2 (1+sqrt(1+x))^2 /
  // (R Qp Qs), x = k^2 Qp Qs, which is eq. 7 with eq. 8 substituted and stays finite as k -> 0.
  LinkState from_flux(double flux_wb) const;

 private:
  LinkParams params_;
  CircularLoop tx_;
  SquareFluxIntegrator integrator_;
};

}  // namespace ipt::physics
