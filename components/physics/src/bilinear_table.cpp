#include "ipt/physics/bilinear_table.hpp"

#include <stdexcept>

namespace ipt::physics {

int GridAxis::count() const {
  if (!(step > 0.0) || !(hi > lo)) throw std::invalid_argument("GridAxis: need step > 0 and hi > lo");
  return static_cast<int>(std::llround((hi - lo) / step)) + 1;
}

void BilinearTable::init(GridAxis r, GridAxis h) {
  nr_ = r.count();
  nh_ = h.count();
  if (nr_ < 2 || nh_ < 2) throw std::invalid_argument("BilinearTable: each axis needs >= 2 nodes");
  r_lo_ = r.lo;
  r_hi_ = r.at(nr_ - 1);
  h_lo_ = h.lo;
  h_hi_ = h.at(nh_ - 1);
  inv_dr_ = 1.0 / r.step;
  inv_dh_ = 1.0 / h.step;
}

BilinearTable::BilinearTable(GridAxis r, GridAxis h, const std::function<double(double, double)>& fill) {
  init(r, h);
  values_.resize(static_cast<std::size_t>(nr_) * nh_);
  for (int j = 0; j < nh_; ++j) {
    for (int i = 0; i < nr_; ++i) values_[static_cast<std::size_t>(j) * nr_ + i] = fill(r.at(i), h.at(j));
  }
}

BilinearTable::BilinearTable(GridAxis r, GridAxis h, std::vector<double> values) : values_(std::move(values)) {
  init(r, h);
  if (values_.size() != static_cast<std::size_t>(nr_) * nh_) {
    throw std::invalid_argument("BilinearTable: values size does not match the axes");
  }
}

}  // namespace ipt::physics
