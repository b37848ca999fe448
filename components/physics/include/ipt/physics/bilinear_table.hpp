// A regular 2-D table z(r, h) with bilinear interpolation: the precomputation that makes one model
// evaluation cost a few nanoseconds. Queries outside the grid are clamped to its edge.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace ipt::physics {

struct GridAxis {
  double lo{0.0};
  double hi{1.0};
  double step{0.1};
  int count() const;  // number of nodes, lo and hi included (hi rounded to a whole step)
  double at(int i) const { return lo + step * i; }
};

class BilinearTable {
 public:
  BilinearTable() = default;
  // Fills node (i, j) with fill(r_i, h_j).
  BilinearTable(GridAxis r, GridAxis h, const std::function<double(double, double)>& fill);
  // Same, from values already computed: values[j * r.count() + i].
  BilinearTable(GridAxis r, GridAxis h, std::vector<double> values);

  double operator()(double r, double h) const {
    const double fr = (std::clamp(r, r_lo_, r_hi_) - r_lo_) * inv_dr_;
    const double fh = (std::clamp(h, h_lo_, h_hi_) - h_lo_) * inv_dh_;
    const int i = std::min(static_cast<int>(fr), nr_ - 2);
    const int j = std::min(static_cast<int>(fh), nh_ - 2);
    const double tr = fr - i;
    const double th = fh - j;
    const double* p0 = values_.data() + static_cast<std::size_t>(j) * nr_ + i;
    const double* p1 = p0 + nr_;
    const double z0 = p0[0] + tr * (p0[1] - p0[0]);
    const double z1 = p1[0] + tr * (p1[1] - p1[0]);
    return z0 + th * (z1 - z0);
  }

  double r_lo() const { return r_lo_; }
  double r_hi() const { return r_hi_; }
  double h_lo() const { return h_lo_; }
  double h_hi() const { return h_hi_; }

 private:
  void init(GridAxis r, GridAxis h);
  std::vector<double> values_;
  int nr_{0};
  int nh_{0};
  double r_lo_{0.0}, r_hi_{0.0}, h_lo_{0.0}, h_hi_{0.0};
  double inv_dr_{1.0}, inv_dh_{1.0};
};

}  // namespace ipt::physics
