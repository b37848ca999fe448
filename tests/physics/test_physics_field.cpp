// Biot-Savart field of the transmitter loop against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "ipt/physics/loop_field.hpp"
#include "ipt/physics/receiver_flux.hpp"

using ipt::physics::CircularLoop;
using ipt::physics::kMu0;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Textbook (Smythe) form with k^2 = 4 a rho / ((a + rho)^2 + z^2), written independently of the
// library's Simpson form and evaluated with the standard library's elliptic integrals.
Eigen::Vector2d smythe_field(double a, double current, double rho, double z) {
  const double d2 = (a + rho) * (a + rho) + z * z;
  const double k = std::sqrt(4.0 * a * rho / d2);
  const double kk = std::comp_ellint_1(k);
  const double ee = std::comp_ellint_2(k);
  const double q = (a - rho) * (a - rho) + z * z;
  const double bz = kMu0 * current / (2.0 * kPi * std::sqrt(d2)) * (kk + (a * a - rho * rho - z * z) / q * ee);
  const double brho = rho == 0.0 ? 0.0
                                 : kMu0 * current * z / (2.0 * kPi * rho * std::sqrt(d2)) *
                                       (-kk + (a * a + rho * rho + z * z) / q * ee);
  return {brho, bz};
}

}  // namespace

TEST(LoopField, OnAxisMatchesClosedForm) {
  const CircularLoop loop{0.2, 1.0, 0.0};
  for (double z : {0.0, 0.05, 0.16, 0.2, 0.3, 1.0}) {
    const double expect = kMu0 * 6.25 * 0.04 / (2.0 * std::pow(0.04 + z * z, 1.5));
    const Eigen::Vector3d b = ipt::physics::loop_field_exact(loop, 6.25, {0.0, 0.0, z});
    EXPECT_NEAR(b.z(), expect, 1e-12 * expect) << "z=" << z;
    EXPECT_NEAR(ipt::physics::loop_field_on_axis(loop, 6.25, z), expect, 1e-15 * expect);
    EXPECT_EQ(b.x(), 0.0);
    EXPECT_EQ(b.y(), 0.0);
  }
}

TEST(LoopField, OnAxisSegmentSumConvergesToClosedForm) {
  const CircularLoop loop{0.2, 3.0, 0.0};
  const double expect = ipt::physics::loop_field_on_axis(loop, 6.25, 0.2);
  // A regular n-gon inscribed in the circle: error ~ (pi/n)^2 relative.
  const double b360 = ipt::physics::loop_field_segments(loop, 6.25, {0, 0, 0.2}, 360).z();
  const double b1440 = ipt::physics::loop_field_segments(loop, 6.25, {0, 0, 0.2}, 1440).z();
  EXPECT_NEAR(b360, expect, 1e-4 * expect);
  EXPECT_NEAR(b1440, expect, 1e-5 * expect);
  EXPECT_LT(std::abs(b1440 - expect), std::abs(b360 - expect));
}

TEST(LoopField, OffAxisMatchesEllipticIntegrals) {
  const CircularLoop loop{0.2, 1.0, 0.0};
  for (double rho : {0.01, 0.1, 0.19, 0.21, 0.3, 0.6, 1.1}) {
    for (double z : {-0.2, 0.02, 0.1, 0.16, 0.3}) {
      const Eigen::Vector2d ref = smythe_field(0.2, 6.25, rho, z);
      // Put the point at an arbitrary azimuth: the field must rotate with it.
      const double phi = 0.7;
      const Eigen::Vector3d b = ipt::physics::loop_field_exact(loop, 6.25, {rho * std::cos(phi), rho * std::sin(phi), z});
      const double brho = b.x() * std::cos(phi) + b.y() * std::sin(phi);
      const double scale = std::hypot(ref.x(), ref.y());
      EXPECT_NEAR(b.z(), ref.y(), 1e-10 * scale) << "rho=" << rho << " z=" << z;
      EXPECT_NEAR(brho, ref.x(), 1e-10 * scale) << "rho=" << rho << " z=" << z;
      EXPECT_NEAR(-b.x() * std::sin(phi) + b.y() * std::cos(phi), 0.0, 1e-12 * scale);
    }
  }
}

TEST(LoopField, OffAxisSegmentSumAgreesWithClosedForm) {
  const CircularLoop loop{0.2, 1.0, 0.05};
  for (double x : {0.0, 0.07, 0.15, 0.25, 0.5}) {
    for (double z : {0.15, 0.25}) {
      const Eigen::Vector3d p(x, 0.03, z);
      const Eigen::Vector3d exact = ipt::physics::loop_field_exact(loop, 2.0, p);
      const Eigen::Vector3d seg = ipt::physics::loop_field_segments(loop, 2.0, p, 2000);
      EXPECT_LT((exact - seg).norm(), 1e-5 * exact.norm()) << "x=" << x << " z=" << z;
    }
  }
}

TEST(LoopField, FarFieldIsTheDipoleField) {
  const CircularLoop loop{0.2, 1.0, 0.0};
  const double m = 6.25 * kPi * 0.04;  // magnetic moment, A m^2
  const double z = 20.0;
  const double dipole = kMu0 * m / (2.0 * kPi * z * z * z);
  EXPECT_NEAR(ipt::physics::loop_field_exact(loop, 6.25, {0, 0, z}).z(), dipole, 1e-3 * dipole);
}

TEST(LoopField, AgmEllipticMatchesStandardLibrary) {
  // 1e-11: the AGM loses a few digits as k -> 1 (sqrt(1 - k^2) and 1 - sum cancel); the receiver
  // never comes close enough to the wire for k > 0.99.
  for (double k : {0.0, 0.1, 0.5, 0.9, 0.99, 0.999999}) {
    double kk = 0.0, ee = 0.0;
    ipt::physics::complete_elliptic_agm(k, kk, ee);
    EXPECT_NEAR(kk, std::comp_ellint_1(k), 1e-11 * std::comp_ellint_1(k)) << "k=" << k;
    EXPECT_NEAR(ee, std::comp_ellint_2(k), 1e-11) << "k=" << k;
  }
}

TEST(LoopField, OnTheWireIsRejected) {
  const CircularLoop loop{0.2, 1.0, 0.0};
  EXPECT_THROW(ipt::physics::loop_field_exact(loop, 1.0, {0.2, 0.0, 0.0}), std::domain_error);
}

TEST(GaussLegendre, IntegratesPolynomialsExactly) {
  std::vector<double> x, w;
  ipt::physics::gauss_legendre(12, x, w);
  double sw = 0.0, s22 = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sw += w[i];
    s22 += w[i] * std::pow(x[i], 22);
    EXPECT_NEAR(x[i], -x[x.size() - 1 - i], 1e-15);  // the symmetric pairs the fast path relies on
  }
  EXPECT_NEAR(sw, 2.0, 1e-14);
  EXPECT_NEAR(s22, 2.0 / 23.0, 1e-14);  // degree 2n-2 = 22 is exact
}

TEST(SquareFlux, UniformFieldGivesBACosTilt) {
  const ipt::physics::SquareFluxIntegrator integ({0.2, 2.0}, 6);
  const auto uniform = [](const Eigen::Vector3d&) { return Eigen::Vector3d(0.0, 0.0, 1e-5); };
  for (double tilt : {0.0, 0.3, 1.0}) {
    const double flux = integ.flux_wb(uniform, {0.1, -0.2, 0.2, tilt, 0.4});
    EXPECT_NEAR(flux, 1e-5 * 0.04 * std::cos(tilt), 1e-18) << "tilt=" << tilt;
  }
}

TEST(SquareFlux, SymmetricFastPathEqualsFullIntegral) {
  const CircularLoop loop{0.2, 1.0, 0.0};
  const auto field = [&](const Eigen::Vector3d& p) { return ipt::physics::loop_field_exact(loop, 6.25, p); };
  for (int order : {11, 12}) {
    const ipt::physics::SquareFluxIntegrator integ({0.2, 2.0}, order);
    for (double x : {0.0, 0.1, 0.3}) {
      const ipt::physics::RelativePose pose{x, 0.0, 0.18, 0.0, 0.0};
      const double full = integ.flux_wb(field, pose);
      EXPECT_NEAR(integ.flux_axisymmetric_wb(field, pose), full, 1e-13 * std::abs(full) + 1e-20)
          << "order=" << order << " x=" << x;
    }
  }
}

TEST(SquareFlux, Order12IsConvergedOverTheWorkingRange) {
  const CircularLoop loop{0.2, 1.0, 0.0};
  const auto field = [&](const Eigen::Vector3d& p) { return ipt::physics::loop_field_exact(loop, 6.25, p); };
  const ipt::physics::SquareFluxIntegrator q12({0.2, 2.0}, 12);
  const ipt::physics::SquareFluxIntegrator q40({0.2, 2.0}, 40);
  const double peak = q40.flux_wb(field, {0, 0, 0.10, 0, 0});
  for (double h : {0.10, 0.16, 0.30}) {
    for (double x : {0.0, 0.1, 0.2, 0.3, 0.6}) {
      const ipt::physics::RelativePose pose{x, 0.0, h, 0.0, 0.0};
      EXPECT_NEAR(q12.flux_wb(field, pose), q40.flux_wb(field, pose), 1e-6 * peak) << "h=" << h << " x=" << x;
    }
  }
}
