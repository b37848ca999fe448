// The numerical model's circuit relations (eqs. 3-8) and the paper's stated figures.
#include <gtest/gtest.h>

#include <cmath>

#include "ipt/common/config.hpp"
#include "ipt/physics/ipt_link.hpp"
#include "ipt/physics/plant.hpp"

#ifndef IPT_PHYSICS_CONFIG_DIR
#error "IPT_PHYSICS_CONFIG_DIR must point at components/physics/config"
#endif

using namespace ipt::physics;

TEST(Link, TenWattsAtTwentyCentimetresAligned) {
  // Paper, Section 2.1: about 10 W into 200 ohm at 20 cm and perfect alignment. The literal
  // equations with Table 1 and a one-turn transmitter give 9.1 W (no calibration factor).
  const LinkModel link(LinkParams{});
  const LinkState s = link.evaluate({0.0, 0.0, 0.20, 0.0, 0.0});
  EXPECT_GT(s.output_power_w, 8.5) << "P_out = " << s.output_power_w;
  EXPECT_LT(s.output_power_w, 11.0) << "P_out = " << s.output_power_w;
  EXPECT_NEAR(s.output_power_w, s.induced_voltage_v * s.induced_voltage_v / 200.0, 1e-12);
}

TEST(Link, OmegaIsTable1) { EXPECT_NEAR(LinkParams{}.omega_rad_s(), 85.2e6, 0.01e6); }

TEST(Link, CircuitRelationsAreTheEquations) {
  const LinkParams p;
  const LinkModel link(p);
  const LinkState s = link.evaluate({0.05, 0.0, 0.22, 0.0, 0.0});
  const double w = p.omega_rad_s();
  EXPECT_NEAR(s.induced_voltage_v, w * 2.0 * s.flux_wb, 1e-12 * s.induced_voltage_v);        // eq. 3
  EXPECT_NEAR(s.mutual_inductance_h, s.induced_voltage_v / (w * 6.25), 1e-20);               // eq. 4
  EXPECT_NEAR(s.coupling, s.mutual_inductance_h / std::sqrt(1181e-9 * 2470e-9), 1e-12);     // eq. 5
  const double x = s.coupling * s.coupling * 767.0 * 767.0;
  EXPECT_NEAR(s.efficiency, x / std::pow(1.0 + std::sqrt(1.0 + x), 2), 1e-12);              // eq. 8
  EXPECT_NEAR(s.input_current_a, s.output_power_w / (s.efficiency * 40.0), 1e-9);           // eq. 7
}

TEST(Link, InputCurrentStaysFiniteAsCouplingVanishes) {
  const LinkModel link(LinkParams{});
  const LinkState zero = link.from_flux(0.0);
  EXPECT_TRUE(std::isfinite(zero.input_current_a));
  EXPECT_GE(zero.input_current_a, 0.0);
  EXPECT_LT(zero.input_current_a, 2e-3) << zero.input_current_a;  // the eq. 7/8 limit: ~0.7 mA
  EXPECT_EQ(zero.output_power_w, 0.0);
}

TEST(Link, UsableLateralRangeIsAboutThirtyCentimetres) {
  // Paper, Figure 3 and Section 3.2: the model predicts a maximal lateral tolerance of ~30 cm.
  const LinkModel link(LinkParams{});
  for (double h : {0.16, 0.20, 0.30}) {
    const double v0 = link.evaluate({0, 0, h, 0, 0}).rectified_voltage_v;
    const double v15 = link.evaluate({0.15, 0, h, 0, 0}).rectified_voltage_v;
    EXPECT_GT(v15, 0.5 * v0) << "h=" << h << ": still coupled at 15 cm";
    // Beyond ~35 cm only the small reversed-flux lobe remains (the rectified |U_s| of the
    // return field), a few percent of the aligned signal; it spreads a little as h grows.
    const double limit = h <= 0.2 ? 0.06 : 0.14;
    for (double r = 0.36; r <= 1.1; r += 0.02) {
      const double v = link.evaluate({r, 0, h, 0, 0}).rectified_voltage_v;
      EXPECT_LT(v, limit * v0) << "h=" << h << " r=" << r << " v=" << v << " v0=" << v0;
    }
  }
}

TEST(Link, SignalFallsWithLateralAndDistalMisalignment) {
  const LinkModel link(LinkParams{});
  double prev = 1e9;
  for (double r = 0.0; r <= 0.30; r += 0.01) {
    const double v = link.evaluate({r, 0, 0.2, 0, 0}).rectified_voltage_v;
    EXPECT_LT(v, prev) << "r=" << r;
    prev = v;
  }
  EXPECT_GT(link.evaluate({0, 0, 0.16, 0, 0}).input_current_a, link.evaluate({0, 0, 0.30, 0, 0}).input_current_a);
}

TEST(Link, TiltReducesFlux) {
  const LinkModel link(LinkParams{});
  const double flat = link.flux_wb({0, 0, 0.2, 0, 0});
  const double tilted = link.flux_wb({0, 0, 0.2, 0.5, 0});
  EXPECT_LT(tilted, flat);
  EXPECT_GT(tilted, 0.7 * flat);
}

TEST(LinkConfig, SchemaDefaultsAreTheStructDefaults) {
  const ipt::config::Schema schema = plant_schema();
  const ipt::config::Config cfg = ipt::config::Config::defaults(schema);
  const LinkParams a = link_params_from_config(cfg, "link");
  const LinkParams b;
  EXPECT_EQ(a.frequency_hz, b.frequency_hz);
  EXPECT_EQ(a.tx_turns, b.tx_turns);
  EXPECT_EQ(a.rx_inductance_h, b.rx_inductance_h);
  EXPECT_EQ(a.quadrature_order, b.quadrature_order);
  const PlantParams pa = plant_params_from_config(cfg);
  const PlantParams pb;
  EXPECT_EQ(pa.metal_current_ratio, pb.metal_current_ratio);
  EXPECT_EQ(pa.diode_drop_v, pb.diode_drop_v);
  EXPECT_EQ(pa.calibration_efficiency, pb.calibration_efficiency);
}

TEST(LinkConfig, ShippedFileLoadsAndEqualsDefaults) {
  const ipt::config::Schema schema = plant_schema();
  const ipt::config::Config cfg =
      ipt::config::Config::load_file(schema, std::string(IPT_PHYSICS_CONFIG_DIR) + "/ipt_link.yaml");
  const PlantParams p = plant_params_from_config(cfg);
  EXPECT_EQ(p.link.tx_current_rms_a, 6.25);
  EXPECT_EQ(p.link.load_ohm, 200.0);
  EXPECT_EQ(p.link.tx_quality_factor, 767.0);
  EXPECT_EQ(p.calibration_efficiency, 0.408);
  EXPECT_EQ(p.metal_decay_length_m, PlantParams{}.metal_decay_length_m);
}

TEST(LinkConfig, OutOfRangeValueIsRejectedNamingTheKey) {
  const ipt::config::Schema schema = plant_schema();
  try {
    ipt::config::Config::load_string(schema, "link:\n  tx:\n    current_rms_a: -3\n");
    FAIL() << "negative current accepted";
  } catch (const ipt::config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("link.tx.current_rms_a"), std::string::npos) << e.what();
  }
}
