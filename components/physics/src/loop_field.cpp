#include "ipt/physics/loop_field.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

namespace ipt::physics {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

void complete_elliptic_agm(double k, double& k_integral, double& e_integral) {
  double a = 1.0;
  double b = std::sqrt((1.0 - k) * (1.0 + k));
  double c = k;
  double sum = 0.5 * c * c;  // sum of 2^(n-1) c_n^2, n = 0 term
  double pow2 = 0.5;
  for (int i = 0; i < 40 && std::abs(a - b) > 1e-16 * a; ++i) {
    c = 0.5 * (a - b);
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
    pow2 *= 2.0;
    sum += pow2 * c * c;
  }
  k_integral = kPi / (2.0 * a);
  e_integral = k_integral * (1.0 - sum);
}

Eigen::Vector3d loop_field_exact(const CircularLoop& loop, double current_a,
                                 const Eigen::Vector3d& point_m) {
  const double a = loop.radius_m;
  const double x = point_m.x();
  const double y = point_m.y();
  const double z = point_m.z() - loop.axial_m;
  const double rho2 = x * x + y * y;
  const double rho = std::sqrt(rho2);
  const double c = kMu0 * loop.turns * current_a / kPi;
  const double s = a * a + rho2 + z * z;
  const double alpha2 = s - 2.0 * a * rho;
  const double beta2 = s + 2.0 * a * rho;
  if (alpha2 <= 1e-24 * a * a) {
    // On the wire itself the field is singular; callers never integrate there (receiver planes
    // are >= several cm away), so report it loudly rather than return inf/nan silently.
    throw std::domain_error("loop_field_exact: point lies on the transmitter wire");
  }
  const double beta = std::sqrt(beta2);
  const double k2 = 1.0 - alpha2 / beta2;
  const double k = std::sqrt(k2);
  double kk = 0.0;
  double ek = 0.0;
  complete_elliptic_agm(k, kk, ek);
  const double bz = c / (2.0 * alpha2 * beta) * ((a * a - rho2 - z * z) * ek + alpha2 * kk);
  if (rho < 1e-12 * a) return Eigen::Vector3d(0.0, 0.0, bz);
  const double brho = c * z / (2.0 * alpha2 * beta * rho) * ((a * a + rho2 + z * z) * ek - alpha2 * kk);
  return Eigen::Vector3d(brho * x / rho, brho * y / rho, bz);
}

Eigen::Vector3d loop_field_segments(const CircularLoop& loop, double current_a,
                                    const Eigen::Vector3d& point_m, int segments) {
  if (segments < 3) throw std::invalid_argument("loop_field_segments: segments must be >= 3");
  const double pref = kMu0 * loop.turns * current_a / (4.0 * kPi);
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev(loop.radius_m, 0.0, loop.axial_m);
  Eigen::Vector3d r1 = point_m - prev;
  double n1 = r1.norm();
  for (int i = 1; i <= segments; ++i) {
    const double phi = 2.0 * kPi * i / segments;
    const Eigen::Vector3d next(loop.radius_m * std::cos(phi), loop.radius_m * std::sin(phi),
                               loop.axial_m);
    const Eigen::Vector3d r2 = point_m - next;
    const double n2 = r2.norm();
    // Exact field of a straight segment from prev to next (current prev -> next).
    const double denom = n1 * n2 * (n1 * n2 + r1.dot(r2));
    if (denom > 0.0) b += r1.cross(r2) * ((n1 + n2) / denom);
    r1 = r2;
    n1 = n2;
  }
  return pref * b;
}

double loop_field_on_axis(const CircularLoop& loop, double current_a, double z_m) {
  const double r2 = loop.radius_m * loop.radius_m;
  const double dz = z_m - loop.axial_m;
  return kMu0 * loop.turns * current_a * r2 / (2.0 * std::pow(r2 + dz * dz, 1.5));
}

}  // namespace ipt::physics
