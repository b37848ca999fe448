// The one seam between the estimator and whatever predicts the signal.
//
// The particle filter asks for z = f(r, h): the expected value of one scalar signal when the
// transmitter and receiver coil centres are `lateral_m` apart in the horizontal plane and
// `distal_m` apart vertically. It does not know whether the answer comes from Biot-Savart
// (numerical) or from a Fourier fit of sweeps (empirical). Implementations are chosen by a config
// string through make_signal_model() (see model_factory.hpp).
#pragma once

#include <string>

namespace ipt::model {

// The scalar signals the system can align on.
enum class SignalKind {
  kInputCurrent,      // transmitter DC input current I_in, amperes (measured on the vehicle)
  kRectifiedVoltage,  // receiver rectified output voltage V_Rout, volts (measured underground)
};

// "current" | "voltage"; throws std::invalid_argument naming the bad text.
SignalKind parse_signal_kind(const std::string& text);
const char* to_string(SignalKind kind);

class SignalModel {
 public:
  virtual ~SignalModel() = default;

  // Expected signal (A for kInputCurrent, V for kRectifiedVoltage). Must be cheap, thread-safe
  // and deterministic; defined for lateral_m >= 0 and distal_m inside valid_distal_range().
  virtual double expected(SignalKind kind, double lateral_m, double distal_m) const = 0;

  // The distal range [lo, hi] in metres over which the model is trustworthy.
  virtual void valid_distal_range(double& lo_m, double& hi_m) const = 0;

  // Short human-readable name, e.g. "numerical" or "empirical(8 planes)".
  virtual std::string name() const = 0;
};

}  // namespace ipt::model
