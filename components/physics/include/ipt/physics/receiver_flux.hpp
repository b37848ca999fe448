// Flux of a field through the square receiver coil (eq. 2), by Gauss-Legendre quadrature of
// B . n over the coil's area.
//
// Pose frame: the transmitter-coil frame of loop_field.hpp (transmitter at the origin, axis +z).
// The receiver centre sits at (lateral_x_m, lateral_y_m, distal_m). Its orientation is
// R = Rz(yaw) * Rx(tilt): yaw turns the square about the vertical, tilt then rotates the coil
// plane about the receiver's own (yawed) x edge direction. tilt = yaw = 0 means coplanar coils
// with parallel edges.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

namespace ipt::physics {

struct RelativePose {
  double lateral_x_m{0.0};
  double lateral_y_m{0.0};
  double distal_m{0.2};  // > 0: receiver plane above the transmitter plane (mirror-symmetric below)
  double tilt_rad{0.0};
  double yaw_rad{0.0};

  double lateral_m() const;  // hypot(lateral_x_m, lateral_y_m)
};

struct SquareCoil {
  double side_m{0.2};
  double turns{2.0};  // the flux linkage is turns * flux; every turn is taken as the same square
};

// Field functor: B (T) at a point (m) in the transmitter frame.
using FieldFn = std::function<Eigen::Vector3d(const Eigen::Vector3d&)>;

class SquareFluxIntegrator {
 public:
  // `order` Gauss-Legendre nodes per side (order^2 field evaluations per flux). 12 reaches ~1e-9
  // relative accuracy for the distal range here; the tests check the convergence.
  SquareFluxIntegrator(SquareCoil coil, int order);

  // Flux of one turn, Wb (signed: positive when B points along the receiver normal).
  double flux_wb(const FieldFn& field, const RelativePose& pose) const;
  // Same, for a field symmetric about the z axis (any coaxial loop): a coplanar receiver offset
  // along x (lateral_y = tilt = yaw = 0) then sees B . n mirror-symmetric in y, and only half the
  // nodes are evaluated. Other poses fall back to flux_wb().
  double flux_axisymmetric_wb(const FieldFn& field, const RelativePose& pose) const;

  const SquareCoil& coil() const { return coil_; }
  int order() const { return static_cast<int>(nodes_.size()); }

 private:
  double integrate(const FieldFn& field, const RelativePose& pose, bool axisymmetric) const;

  SquareCoil coil_;
  std::vector<double> nodes_;    // on [-1, 1]
  std::vector<double> weights_;  // sum to 2
};

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre recurrence).
void gauss_legendre(int order, std::vector<double>& nodes, std::vector<double>& weights);

}  // namespace ipt::physics
