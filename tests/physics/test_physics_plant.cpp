// The plant: calibration, non-idealities, noise, API.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ipt/model/numerical_model.hpp"
#include "ipt/physics/plant.hpp"

using namespace ipt::physics;

namespace {
const Plant& default_plant() {
  static const Plant plant(default_plant_params());
  return plant;
}
}  // namespace

TEST(Plant, EndToEndEfficiencyAtCalibrationPoseIsThePapers) {
  // Paper, Table 4 note and Section 4.2: 40.8 % at peak alignment and 19.75 cm.
  const Plant& plant = default_plant();
  const TransmitterPose tx{0.3, 0.4, 0.5};
  const ReceiverPose rx{0.3, 0.4, 0.5 - 0.1975};
  const PlantTruth t = plant.truth(tx, rx);
  EXPECT_NEAR(t.efficiency, 0.408, 1e-9);
  EXPECT_NEAR(t.efficiency, t.output_power_w / (40.0 * t.input_current_a), 1e-12);
  EXPECT_NEAR(plant.efficiency(tx, rx), 0.408, 1e-9);
  EXPECT_GT(plant.inverter_efficiency(), 0.3);
  EXPECT_LE(plant.inverter_efficiency(), 1.0);
}

TEST(Plant, IdealPlantEqualsTheNumericalModel) {
  const Plant plant(ideal_plant_params());
  const LinkModel link(LinkParams{});
  EXPECT_NEAR(plant.inverter_efficiency(), 1.0, 1e-12);
  for (double h : {0.16, 0.25}) {
    for (double r : {0.0, 0.12, 0.4}) {
      const PlantTruth t = plant.truth(RelativePose{r, 0, h, 0, 0});
      const LinkState s = link.evaluate({r, 0, h, 0, 0});
      EXPECT_NEAR(t.rectified_voltage_v, s.rectified_voltage_v, 2e-3 * s.rectified_voltage_v + 1e-12)
          << "r=" << r << " h=" << h;  // only R_s/(R_s + R_out) ~ 0.14 % differs
      EXPECT_NEAR(t.input_current_a, s.input_current_a, 4e-3 * s.input_current_a + 1e-12) << "r=" << r << " h=" << h;
    }
  }
}

TEST(Plant, DiodesZeroTheVoltageFarOff) {
  const Plant& plant = default_plant();
  for (double r : {0.36, 0.5, 0.8, 1.1}) {
    const PlantTruth t = plant.truth(RelativePose{r, 0, 0.2, 0, 0});
    EXPECT_EQ(t.rectified_voltage_v, 0.0) << "r=" << r << " emf=" << t.induced_voltage_v;
    EXPECT_GT(t.input_current_a, 0.0);  // idle draw remains
    EXPECT_NEAR(t.input_current_a, plant.params().idle_power_w / 40.0, 1e-9);
  }
}

TEST(Plant, NumericalModelErrorGrowsAsDistalShrinks) {
  // The paper's Table 2 trend, on a 5 mm lateral grid of the noiseless plant.
  const Plant& plant = default_plant();
  const ipt::model::NumericalSignalModel numerical;
  auto rmse = [&](double h, ipt::model::SignalKind kind) {
    double s = 0.0;
    int n = 0;
    for (double r = 0.0; r <= 0.3001; r += 0.005, ++n) {
      const PlantTruth t = plant.truth(RelativePose{r, 0, h, 0, 0});
      const double z = kind == ipt::model::SignalKind::kInputCurrent ? t.input_current_a : t.rectified_voltage_v;
      s += std::pow(numerical.expected(kind, r, h) - z, 2);
    }
    return std::sqrt(s / n);
  };
  double prev_v = 0.0, prev_i = 0.0;
  for (double h = 0.30; h >= 0.159; h -= 0.02) {
    const double v = rmse(h, ipt::model::SignalKind::kRectifiedVoltage);
    const double i = rmse(h, ipt::model::SignalKind::kInputCurrent);
    EXPECT_GT(v, prev_v) << "h=" << h;
    EXPECT_GT(i, prev_i) << "h=" << h;
    prev_v = v;
    prev_i = i;
    if (h > 0.29) {
      EXPECT_GT(v, 2.5) << "30 cm voltage RMSE (paper ~5 V)";
      EXPECT_LT(v, 7.0);
      EXPECT_GT(i, 0.025) << "30 cm current RMSE (paper ~51 mA)";
      EXPECT_LT(i, 0.08);
    }
  }
  EXPECT_GT(prev_v, 10.0) << "16 cm voltage RMSE (paper 15.9 V)";
  EXPECT_LT(prev_v, 22.0);
  EXPECT_GT(prev_i, 0.18) << "16 cm current RMSE (paper 268 mA)";
  EXPECT_LT(prev_i, 0.40);
}

TEST(Plant, SameSeedSameSamplesDifferentSeedDifferent) {
  const Plant& plant = default_plant();
  const RelativePose pose{0.05, 0.02, 0.2, 0, 0};
  std::mt19937_64 a(42), b(42), c(43);
  for (int i = 0; i < 20; ++i) {
    const PlantReading ra = plant.measure(pose, a);
    const PlantReading rb = plant.measure(pose, b);
    EXPECT_EQ(ra.input_current_a, rb.input_current_a);
    EXPECT_EQ(ra.rectified_voltage_v, rb.rectified_voltage_v);
  }
  EXPECT_NE(plant.measure(pose, a).rectified_voltage_v, plant.measure(pose, c).rectified_voltage_v);
}

TEST(Plant, NoiseHasTheConfiguredSpread) {
  const Plant& plant = default_plant();
  const RelativePose pose{0.0, 0.0, 0.2, 0, 0};
  const PlantTruth t = plant.truth(pose);
  std::mt19937_64 rng(7);
  double si = 0.0, si2 = 0.0, sv = 0.0, sv2 = 0.0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const PlantReading r = plant.add_noise(t, rng);
    si += r.input_current_a - t.input_current_a;
    si2 += std::pow(r.input_current_a - t.input_current_a, 2);
    sv += r.rectified_voltage_v - t.rectified_voltage_v;
    sv2 += std::pow(r.rectified_voltage_v - t.rectified_voltage_v, 2);
  }
  EXPECT_NEAR(si / n, 0.0, 4.0 * 0.003 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(si2 / n), 0.003, 0.0002);
  EXPECT_NEAR(sv / n, 0.0, 4.0 * 0.3 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sv2 / n), 0.3, 0.02);
}

TEST(Plant, PeakEfficiencyAndRatio) {
  const Plant& plant = default_plant();
  const double peak = plant.peak_efficiency(0.1975);
  EXPECT_GE(peak, 0.408 - 1e-9);
  EXPECT_LT(peak, 0.42);
  const TransmitterPose tx{0.0, 0.0, 0.0};
  EXPECT_NEAR(plant.efficiency_ratio(tx, ReceiverPose{0.0, 0.0, -0.1975}), 0.408 / peak, 1e-9);
  const double off = plant.efficiency_ratio(tx, ReceiverPose{0.10, 0.05, -0.1975});
  EXPECT_LT(off, 0.99);
  EXPECT_GT(off, 0.5);
  // At 16 cm the metal moves the best efficiency off-centre or at least not above the centre's.
  EXPECT_GE(plant.peak_efficiency(0.16), plant.truth(RelativePose{0, 0, 0.16, 0, 0}).efficiency - 1e-12);
}

TEST(Plant, MetalHurtsMostAtSmallDistal) {
  const Plant& plant = default_plant();
  PlantParams no_metal = default_plant_params();
  no_metal.metal_current_ratio = 0.0;
  no_metal.metal_eddy_loss_fraction = 0.0;
  const Plant clean(no_metal);
  const double loss16 = 1.0 - plant.truth(RelativePose{0, 0, 0.16, 0, 0}).rectified_voltage_v /
                                  clean.truth(RelativePose{0, 0, 0.16, 0, 0}).rectified_voltage_v;
  const double loss30 = 1.0 - plant.truth(RelativePose{0, 0, 0.30, 0, 0}).rectified_voltage_v /
                                  clean.truth(RelativePose{0, 0, 0.30, 0, 0}).rectified_voltage_v;
  EXPECT_GT(loss16, 0.25) << loss16;
  EXPECT_LT(loss30, 0.05) << loss30;
  EXPECT_LT(plant.truth(RelativePose{0, 0, 0.16, 0, 0}).efficiency, 0.3);  // anomalous at 16 cm
}

TEST(Plant, ReceiverAboveTransmitterIsRejected) {
  EXPECT_THROW(relative_pose(TransmitterPose{0, 0, 0}, ReceiverPose{0, 0, 0.1}), std::invalid_argument);
  EXPECT_THROW(default_plant().truth(TransmitterPose{0, 0, 0}, ReceiverPose{0, 0, 0.0}), std::invalid_argument);
}

TEST(Plant, UnreachableCalibrationIsRejected) {
  PlantParams p = default_plant_params();
  p.calibration_efficiency = 0.99;  // more than eq. 8 allows
  EXPECT_THROW(Plant{p}, std::invalid_argument);
}

TEST(Plant, ConfigUnderAComponentPrefix) {
  ipt::config::Schema component;
  component.include("sim", plant_schema());
  const ipt::config::Config cfg = ipt::config::Config::load_string(
      component, "sim:\n  plant:\n    rectifier:\n      diode_drop_v: 1.0\n  link:\n    load_ohm: 150\n");
  const PlantParams p = plant_params_from_config(cfg, "sim");
  EXPECT_EQ(p.diode_drop_v, 1.0);
  EXPECT_EQ(p.link.load_ohm, 150.0);
  EXPECT_EQ(p.metal_current_ratio, PlantParams{}.metal_current_ratio);
}

TEST(Plant, SquareReceiverSeesTheOffsetDirectionOnlySlightly) {
  // The plant is not exactly rotationally symmetric (square receiver); the r-only models ignore
  // that. Check it stays a small effect so they remain adequate.
  const Plant& plant = default_plant();
  const double r = 0.15;
  const double along = plant.truth(RelativePose{r, 0.0, 0.2, 0, 0}).rectified_voltage_v;
  const double diagonal = plant.truth(RelativePose{r / std::sqrt(2.0), r / std::sqrt(2.0), 0.2, 0, 0}).rectified_voltage_v;
  EXPECT_NEAR(diagonal, along, 0.05 * along) << "along " << along << " diagonal " << diagonal;
  EXPECT_NE(diagonal, along);
}
