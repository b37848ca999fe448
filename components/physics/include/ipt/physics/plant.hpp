// The IPT plant: ground truth that simulated sensors read.
//
// Given where the gantry holds the transmitter coil and where the (hidden) receiver really is, the
// plant returns the transmitter's DC input current I_in and the receiver's rectified voltage
// V_Rout, noiseless (truth()) or as one noisy sensor sample (measure()). It is the numerical model
// of ipt_link.hpp plus the non-idealities the reference paper blames for that model's errors
// (Sections 2.1.2 and 3.2), each a documented knob declared once in plant_schema():
//
//  - metal near the coils (the inverter PCB, heat sinks and connectors inside the transmitter
//    coil, the gantry): an effective eddy-current image loop, coaxial with the transmitter, radius
//    plant.metal.radius_m at height plant.metal.axial_m above the transmitter plane, carrying
//    -current_ratio * s(h) times the transmitter ampere-turns, with
//    s(h) = exp(-(h - plant.metal.reference_distal_m) / plant.metal.decay_length_m). Its field
//    opposes the transmitter's, mostly near the axis. The metal also dissipates: an eddy loss of
//    eddy_loss_fraction * s(h)^2 times the rectifier input power (loss ~ induced current squared).
//    This is an effective model, not a CAD model: the paper gives no geometry, only its Table 2,
//    and a purely geometric image loop cannot make the error fall as steeply with h as Table 2
//    does (the 20 cm receiver averages the field near a small metal part), so the h-law s(h) is
//    stated explicitly. It reproduces the paper's observations: the numerical model over-predicts
//    V_Rout most at 16 cm, and at 16 cm received power and efficiency fall at close range.
//  - rectifier: V_Rout = max(0, gain * U_s * R_out / (R_out + R_s) - diode_drop_v), so low signals
//    go to zero (the paper: forward drops dominate at large lateral misalignment); the diodes
//    dissipate diode_drop_v * I_out.
//  - inverter: P_in = idle_power_w + (P_rect / eta_eq8(k) + P_eddy) / eta_inv. eta_inv is not a
//    knob: it is solved at construction so that the end-to-end efficiency P_out / (V_in * I_in) at
//    perfect alignment and plant.calibration.distal_m (19.75 cm) equals
//    plant.calibration.efficiency (the paper's 40.8 %).
//  - sensors: additive Gaussian noise (plant.noise.*) from an injected generator; readings are
//    clipped at 0 like a unipolar ADC.
// With every knob at its ideal value (no metal, gain 1, no drop, no idle power, target efficiency
// equal to eq. 8's) the plant reproduces the numerical model; a test keeps it so.
//
// Frames: world frame of the gantry, z up, metres. The transmitter coil axis is vertical. The
// receiver lies below the transmitter; distal separation h = transmitter z - receiver z must be
// > 0. The field is mirror-symmetric about the transmitter plane, so the receiver is evaluated
// at +h in the transmitter frame of loop_field.hpp (tilt and yaw as in receiver_flux.hpp).
//
// Thread-safety: a Plant is immutable after construction; every const method may be called
// concurrently. One truth() costs about 30-60 us (two flux integrals); it is not meant for
// per-particle use (that is what the SignalModel tables are for).
//
// Usage (simulated sensors, benchmarks):
//   const ipt::physics::Plant plant(ipt::physics::default_plant_params());   // or from config:
//   //   plant_params_from_config(cfg, "sim") after schema.include("sim", plant_schema())
//   std::mt19937_64 rng(seed);                                               // injected, seeded
//   const ipt::physics::TransmitterPose tx{gantry_x_m, gantry_y_m, 0.0};
//   const ipt::physics::ReceiverPose rx{hidden_x_m, hidden_y_m, -0.1975};
//   const ipt::physics::PlantReading s = plant.measure(tx, rx, rng);  // s.input_current_a, s.rectified_voltage_v
//   const double score = plant.efficiency_ratio(tx, rx);              // achieved / best at that h
//
// Default-plant figures (docs/results/models/report.md): 40.8 % end-to-end and 5.9 W at 19.75 cm
// aligned, I_in 0.36 A there and 30 mA (idle) when uncoupled; at 16 cm the metal drops the
// efficiency to ~17 %.
//
// API stability: the types and functions below are used by the sensor and estimator components;
// change them only by adding (new knobs get defaults that keep the current behaviour).
#pragma once

#include <random>
#include <string>

#include "ipt/common/config.hpp"
#include "ipt/physics/ipt_link.hpp"

namespace ipt::physics {

struct TransmitterPose {
  double x_m{0.0};
  double y_m{0.0};
  double z_m{0.0};  // height of the transmitter coil plane
};

struct ReceiverPose {
  double x_m{0.0};
  double y_m{0.0};
  double z_m{-0.2};      // below the transmitter: distal = transmitter z - receiver z
  double tilt_rad{0.0};  // coil plane rotated about its own x edge direction
  double yaw_rad{0.0};   // square turned about the vertical
};

// Throws std::invalid_argument if the receiver is not below the transmitter.
RelativePose relative_pose(const TransmitterPose& tx, const ReceiverPose& rx);

// The shipped plant (see plant_schema() for each knob's meaning). These defaults were chosen so
// that the numerical model's RMSE against this plant has the scale and trend of the paper's
// Table 2 (about 15 V / 260 mA at 16 cm falling to about 4 V / 40 mA at 30 cm); the report in
// docs/results/models/ shows the figures. ideal_plant_params() switches every non-ideality off.
struct PlantParams {
  LinkParams link;
  double rectifier_gain{0.90};
  double diode_drop_v{2.5};
  double idle_power_w{1.2};
  double calibration_efficiency{0.408};
  double calibration_distal_m{0.1975};
  double metal_radius_m{0.08};
  double metal_axial_m{0.0};
  double metal_current_ratio{0.9};
  double metal_eddy_loss_fraction{1.6};
  double metal_reference_distal_m{0.16};
  double metal_decay_length_m{0.025};
  double current_noise_a{0.003};
  double voltage_noise_v{0.3};
};

// Every plant knob with its default, range, unit and meaning; the link parameters are included
// under "link.", the plant's own under "plant.". The defaults are the shipped plant.
config::Schema plant_schema();
// Reads the keys of plant_schema(); `prefix` is where a component schema included it, e.g.
// schema.include("sim", plant_schema()) -> plant_params_from_config(cfg, "sim").
PlantParams plant_params_from_config(const config::Config& cfg, const std::string& prefix = "");
// The shipped defaults (= plant_params_from_config(Config::defaults(plant_schema()))).
PlantParams default_plant_params();
// No metal, unit rectifier gain, no diode drop, no idle power, no noise, and a calibration target
// equal to eq. 8's efficiency at the calibration pose: the plant then equals the numerical model.
PlantParams ideal_plant_params();

struct PlantTruth {
  double distal_m{0.0};
  double lateral_m{0.0};
  double flux_wb{0.0};              // per receiver turn, transmitter + metal image, rms magnitude
  double coupling{0.0};             // k seen by the receiver (with the metal)
  double induced_voltage_v{0.0};    // U_s,rms
  double rectified_voltage_v{0.0};  // V_Rout, DC
  double output_power_w{0.0};       // V_Rout^2 / R_out
  double input_power_w{0.0};        // V_in * I_in
  double input_current_a{0.0};      // I_in, DC
  double efficiency{0.0};           // end-to-end P_out / P_in
};

struct PlantReading {
  double input_current_a{0.0};      // one noisy sample of I_in, A
  double rectified_voltage_v{0.0};  // one noisy sample of V_Rout, V
};

class Plant {
 public:
  // Throws std::invalid_argument if the knobs cannot meet the calibration (eta_inv outside (0, 1]).
  explicit Plant(PlantParams params);

  const PlantParams& params() const { return params_; }
  // The solved inverter efficiency eta_inv (see the header comment).
  double inverter_efficiency() const { return inverter_efficiency_; }

  PlantTruth truth(const TransmitterPose& tx, const ReceiverPose& rx) const;
  PlantTruth truth(const RelativePose& pose) const;

  // One sample of both sensors: truth plus Gaussian noise drawn from `rng` (two normal draws in a
  // fixed order: current, then voltage), clipped at 0.
  PlantReading measure(const TransmitterPose& tx, const ReceiverPose& rx, std::mt19937_64& rng) const;
  PlantReading measure(const RelativePose& pose, std::mt19937_64& rng) const;
  // The sensor noise alone, applied to a truth computed earlier (same draws as measure()).
  PlantReading add_noise(const PlantTruth& truth, std::mt19937_64& rng) const;

  // End-to-end efficiency P_out / P_in at a pose.
  double efficiency(const TransmitterPose& tx, const ReceiverPose& rx) const;
  // The best efficiency reachable at distal separation h by moving laterally (tilt = yaw = 0):
  // a search over lateral offset 0..0.15 m (at small h the metal moves the peak off-centre).
  // Costs ~2 ms.
  double peak_efficiency(double distal_m) const;
  // efficiency(tx, rx) / peak_efficiency(distal of that pose), the alignment benchmark's score.
  double efficiency_ratio(const TransmitterPose& tx, const ReceiverPose& rx) const;

 private:
  PlantTruth evaluate(const RelativePose& pose, double inverter_efficiency) const;

  PlantParams params_;
  LinkModel link_;
  CircularLoop metal_;
  double metal_current_a_{0.0};
  double inverter_efficiency_{1.0};
};

}  // namespace ipt::physics
