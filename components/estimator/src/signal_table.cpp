#include "ipt/estimator/signal_table.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ipt::estimator {

namespace {
std::invalid_argument bad_spec(const std::string& what) {
  return std::invalid_argument("signal table: " + what);
}
}  // namespace

SignalTable::SignalTable(const model::SignalModel& model, model::SignalKind kind,
                         const SignalTableSpec& spec)
    : kind_(kind) {
  if (!(spec.lateral_max_m > 0.0) || spec.lateral_cols < 16) {
    throw bad_spec("lateral_max_m must be > 0 and lateral_cols >= 16");
  }
  if (!(spec.distal_lo_m > 0.0) || spec.distal_hi_m < spec.distal_lo_m) {
    std::ostringstream msg;
    msg << "distal range [" << spec.distal_lo_m << ", " << spec.distal_hi_m
        << "] m must be positive and ordered";
    throw bad_spec(msg.str());
  }
  double valid_lo = 0.0;
  double valid_hi = 0.0;
  model.valid_distal_range(valid_lo, valid_hi);
  constexpr double kSlack = 1e-9;
  if (spec.distal_lo_m < valid_lo - kSlack || spec.distal_hi_m > valid_hi + kSlack) {
    std::ostringstream msg;
    msg << "distal range [" << spec.distal_lo_m << ", " << spec.distal_hi_m << "] m is outside the "
        << model.name() << " model's valid range [" << valid_lo << ", " << valid_hi << "] m";
    throw bad_spec(msg.str());
  }

  distal_lo_m_ = spec.distal_lo_m;
  distal_hi_m_ = spec.distal_hi_m;
  fixed_distal_ = spec.distal_hi_m - spec.distal_lo_m < 1e-9;
  if (fixed_distal_) {
    rows_ = 2;
    distal_step_m_ = 1.0;
  } else {
    if (!(spec.distal_step_m > 0.0)) throw bad_spec("distal_step_m must be > 0");
    const double span = distal_hi_m_ - distal_lo_m_;
    rows_ = std::max(2, static_cast<int>(std::ceil(span / spec.distal_step_m - 1e-9)) + 1);
    distal_step_m_ = span / (rows_ - 1);
  }
  lateral_max_m_ = spec.lateral_max_m;
  const int cols = spec.lateral_cols;
  stride_ = cols + 1;
  const double r2_max = lateral_max_m_ * lateral_max_m_;
  const double step_r2 = r2_max / (cols - 1);
  inv_step_r2_ = static_cast<float>(1.0 / step_r2);
  // Just below cols - 1 so that j + 1 <= cols stays inside the padded row.
  u_max_ = static_cast<float>(cols - 1);

  data_.assign(static_cast<std::size_t>(rows_) * stride_, 0.0f);
  peak_ = -1e300;
  floor_ = 1e300;
  for (int row = 0; row < rows_; ++row) {
    const double h = fixed_distal_ ? distal_lo_m_ : distal_lo_m_ + row * distal_step_m_;
    float* out = data_.data() + static_cast<std::size_t>(row) * stride_;
    for (int c = 0; c < cols; ++c) {
      const double r = std::sqrt(c * step_r2);
      const double z = model.expected(kind, r, std::min(h, distal_hi_m_));
      if (!std::isfinite(z)) {
        std::ostringstream msg;
        msg << model.name() << " model returned " << z << " at r=" << r << " m, h=" << h << " m";
        throw bad_spec(msg.str());
      }
      out[c] = static_cast<float>(z);
      peak_ = std::max(peak_, z);
      floor_ = std::min(floor_, z);
    }
    out[cols] = out[cols - 1];
  }
}

DistalIndex SignalTable::locate(double distal_m) const {
  DistalIndex index;
  if (fixed_distal_) return index;
  double u = (distal_m - distal_lo_m_) / distal_step_m_;
  u = std::clamp(u, 0.0, static_cast<double>(rows_ - 1));
  int row = static_cast<int>(u);
  if (row > rows_ - 2) row = rows_ - 2;
  index.row_offset = row * stride_;
  index.frac = static_cast<float>(u - row);
  return index;
}

}  // namespace ipt::estimator
