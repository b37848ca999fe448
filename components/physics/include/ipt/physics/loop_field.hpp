// Magnetic field of the transmitter: a flat circular loop (eq. 1 of the reference paper).
//
// Frame: the loop lies in the plane z = 0, centred on the origin, its axis is +z, and a positive
// current circulates counter-clockwise seen from +z (so B_z > 0 on the axis). All fields are in
// tesla for the current given (rms current in, rms field out: the relations are linear).
//
// Two evaluations of the same Biot-Savart integral are provided:
//  - loop_field_segments(): eq. 1 literally, the loop replaced by a regular polygon of straight
//    segments, each integrated exactly. Converges as O(1/n^2); used to validate the closed form and
//    as the template for non-circular coils.
//  - loop_field_exact(): the integral in closed form with complete elliptic integrals (Simpson et
//    al., NASA/TM-2001-210657). This is what the flux integration uses, because it is ~100x cheaper
//    than a 360-gon at the same accuracy.
#pragma once

#include <Eigen/Core>

namespace ipt::physics {

// Vacuum permeability, H/m (CODATA 2018).
constexpr double kMu0 = 1.25663706212e-6;

struct CircularLoop {
  double radius_m{0.2};
  double turns{1.0};    // the field scales with turns * current
  double axial_m{0.0};  // plane of the loop, z = axial_m (used for the plant's metal image loop)
};

// B (T) at `point_m` for `current_a` per turn; closed form with complete elliptic integrals.
Eigen::Vector3d loop_field_exact(const CircularLoop& loop, double current_a,
                                 const Eigen::Vector3d& point_m);

// B (T) at `point_m` by summing `segments` straight segments (eq. 1). segments >= 3.
Eigen::Vector3d loop_field_segments(const CircularLoop& loop, double current_a,
                                    const Eigen::Vector3d& point_m, int segments);

// Complete elliptic integrals K(k) and E(k) of modulus k (0 <= k < 1) by the arithmetic-geometric
// mean (Abramowitz & Stegun 17.6); same convention as std::comp_ellint_1/2, ~5x cheaper, which
// matters because the numerical model's table needs millions of field samples.
void complete_elliptic_agm(double k, double& k_integral, double& e_integral);

// Closed form on the axis: mu0 * N * I * R^2 / (2 (R^2 + z^2)^1.5), z measured from the loop plane.
double loop_field_on_axis(const CircularLoop& loop, double current_a, double z_m);

}  // namespace ipt::physics
