#include "ipt/physics/receiver_flux.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

namespace ipt::physics {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double RelativePose::lateral_m() const { return std::hypot(lateral_x_m, lateral_y_m); }

void gauss_legendre(int order, std::vector<double>& nodes, std::vector<double>& weights) {
  if (order < 1 || order > 200) throw std::invalid_argument("gauss_legendre: order must be in [1, 200]");
  nodes.assign(order, 0.0);
  weights.assign(order, 0.0);
  for (int i = 0; i < order; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (order + 0.5));
    double dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0;
      double p1 = x;
      for (int k = 2; k <= order; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (order == 1) p0 = 1.0;
      dp = order * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-15) break;
    }
    // Recompute the derivative at the converged node for the weight.
    double p0 = 1.0;
    double p1 = x;
    for (int k = 2; k <= order; ++k) {
      const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    dp = order * (x * p1 - p0) / (x * x - 1.0);
    nodes[i] = x;
    weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
  }
}

SquareFluxIntegrator::SquareFluxIntegrator(SquareCoil coil, int order) : coil_(coil) {
  if (!(coil_.side_m > 0.0)) throw std::invalid_argument("SquareFluxIntegrator: side_m must be > 0");
  gauss_legendre(order, nodes_, weights_);
}

double SquareFluxIntegrator::flux_wb(const FieldFn& field, const RelativePose& pose) const {
  return integrate(field, pose, false);
}

double SquareFluxIntegrator::flux_axisymmetric_wb(const FieldFn& field, const RelativePose& pose) const {
  return integrate(field, pose, true);
}

double SquareFluxIntegrator::integrate(const FieldFn& field, const RelativePose& pose, bool axisymmetric) const {
  const Eigen::Matrix3d rot =
      (Eigen::AngleAxisd(pose.yaw_rad, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(pose.tilt_rad, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Vector3d centre(pose.lateral_x_m, pose.lateral_y_m, pose.distal_m);
  const double half = 0.5 * coil_.side_m;
  const Eigen::Vector3d u = rot.col(0) * half;
  const Eigen::Vector3d v = rot.col(1) * half;
  const Eigen::Vector3d normal = rot.col(2);
  double sum = 0.0;
  const std::size_t n = nodes_.size();
  if (axisymmetric && pose.lateral_y_m == 0.0 && pose.tilt_rad == 0.0 && pose.yaw_rad == 0.0) {
    // A coplanar receiver offset along x sees B . n mirror-symmetric in y (the loop is round):
    // integrate one half. Nodes come in +/- pairs (node[j] = -node[n-1-j]).
    for (std::size_t i = 0; i < n; ++i) {
      double row = 0.0;
      for (std::size_t j = 0; j < n / 2; ++j) {
        row += 2.0 * weights_[j] * field(centre + nodes_[i] * u + nodes_[j] * v).dot(normal);
      }
      if (n % 2 == 1) row += weights_[n / 2] * field(centre + nodes_[i] * u + nodes_[n / 2] * v).dot(normal);
      sum += weights_[i] * row;
    }
    return sum * half * half;
  }
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    double row = 0.0;
    for (std::size_t j = 0; j < nodes_.size(); ++j) {
      const Eigen::Vector3d p = centre + nodes_[i] * u + nodes_[j] * v;
      row += weights_[j] * field(p).dot(normal);
    }
    sum += weights_[i] * row;
  }
  return sum * half * half;
}

}  // namespace ipt::physics
