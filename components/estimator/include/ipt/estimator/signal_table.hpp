// A lookup table of z = f(r, h) built once from a SignalModel, so that the particle filter's hot
// loop never calls a virtual function or a transcendental.
//
// Layout: `rows` distal planes, uniformly spaced over [distal_lo, distal_hi] (two identical rows
// when h is fixed), each with `cols` samples uniform in r^2 over [0, lateral_max^2] plus one pad
// entry. Uniform in r^2 because the signal is flat at the peak (z ~ z0 - c r^2, so linear there)
// and because a particle's r^2 needs no square root. Beyond lateral_max the value is clamped to the
// last column: the signal is at its uncoupled level there.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "ipt/model/signal_model.hpp"

namespace ipt::estimator {

struct SignalTableSpec {
  double distal_lo_m{0.1975};
  double distal_hi_m{0.1975};
  double distal_step_m{0.0025};  // row spacing when distal_lo < distal_hi (rounded to fit)
  double lateral_max_m{0.6};
  int lateral_cols{2048};
};

// Where a distal separation falls in the table: the offset of its lower row and the fraction
// towards the next row.
struct DistalIndex {
  std::int32_t row_offset{0};
  float frac{0.0f};
};

class SignalTable {
 public:
  // Throws std::invalid_argument when the spec is malformed or leaves the model's valid range.
  SignalTable(const model::SignalModel& model, model::SignalKind kind, const SignalTableSpec& spec);

  DistalIndex locate(double distal_m) const;

  // The reference (scalar) lookup; the filter kernels inline the same arithmetic.
  float lookup(float lateral_sq_m2, DistalIndex index) const {
    float u = lateral_sq_m2 * inv_step_r2_;
    u = u < u_max_ ? u : u_max_;
    const auto j = static_cast<std::int32_t>(u);
    const float t = u - static_cast<float>(j);
    const float* p = data_.data() + index.row_offset + j;
    const float lo = p[0] + t * (p[1] - p[0]);
    const float hi = p[stride_] + t * (p[stride_ + 1] - p[stride_]);
    return lo + index.frac * (hi - lo);
  }
  float lookup(double lateral_m, double distal_m) const {
    return lookup(static_cast<float>(lateral_m * lateral_m), locate(distal_m));
  }

  model::SignalKind kind() const { return kind_; }
  const float* data() const { return data_.data(); }
  std::int32_t stride() const { return stride_; }  // floats per row
  float inv_step_r2() const { return inv_step_r2_; }
  float u_max() const { return u_max_; }
  int rows() const { return rows_; }
  bool fixed_distal() const { return fixed_distal_; }
  double distal_lo_m() const { return distal_lo_m_; }
  double distal_hi_m() const { return distal_hi_m_; }
  double lateral_max_m() const { return lateral_max_m_; }
  // Largest and smallest tabulated values: the signal's full scale and its uncoupled floor.
  double peak() const { return peak_; }
  double floor() const { return floor_; }
  // Peak value (r = 0) at one distal separation.
  double peak_at(double distal_m) const { return lookup(0.0f, locate(distal_m)); }

 private:
  model::SignalKind kind_;
  std::vector<float> data_;
  std::int32_t stride_{0};
  float inv_step_r2_{0.0f};
  float u_max_{0.0f};
  int rows_{0};
  bool fixed_distal_{true};
  double distal_lo_m_{0.0};
  double distal_hi_m_{0.0};
  double distal_step_m_{1.0};
  double lateral_max_m_{0.0};
  double peak_{0.0};
  double floor_{0.0};
};

// Tables for both signals over one distal range.
struct SignalTables {
  SignalTables(const model::SignalModel& model, const SignalTableSpec& spec)
      : current(model, model::SignalKind::kInputCurrent, spec),
        voltage(model, model::SignalKind::kRectifiedVoltage, spec),
        spec_used(spec) {}
  const SignalTable& of(model::SignalKind kind) const {
    return kind == model::SignalKind::kInputCurrent ? current : voltage;
  }
  SignalTable current;
  SignalTable voltage;
  SignalTableSpec spec_used;
};

}  // namespace ipt::estimator
