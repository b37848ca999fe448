// Picks a SignalModel from a config string, so the estimator never names an implementation.
//
// Spec strings (parse_signal_model_spec):
//   "numerical"               eqs. 1-8 of the paper (NumericalSignalModel), tabulated from the
//                             LinkParams the caller passes (Table 1 by default). Builds in ~0.3 s.
//   "empirical:<path.yaml>"   an eq. 15 model fitted by `ipt-model fit` (EmpiricalSignalModel),
//                             loaded from <path.yaml> (relative to the working directory).
//   "empirical:default"       the committed model fitted to sweeps of the default plant:
//                             components/physics/data/empirical_default.yaml
//                             (default_empirical_model_path()).
// Anything else throws std::invalid_argument naming the text and the accepted forms.
#pragma once

#include <memory>
#include <string>

#include "ipt/model/numerical_model.hpp"
#include "ipt/model/signal_model.hpp"
#include "ipt/physics/ipt_link.hpp"

namespace ipt::model {

struct SignalModelSpec {
  enum class Kind { kNumerical, kEmpirical };
  Kind kind{Kind::kNumerical};
  std::string empirical_path;  // resolved path for kEmpirical
};

SignalModelSpec parse_signal_model_spec(const std::string& text);
std::string to_string(const SignalModelSpec& spec);

std::unique_ptr<SignalModel> make_signal_model(const SignalModelSpec& spec,
                                               const physics::LinkParams& link = {},
                                               const NumericalTableSpec& table = {});
std::unique_ptr<SignalModel> make_signal_model(const std::string& spec_text,
                                               const physics::LinkParams& link = {});

// Absolute path of components/physics/data/empirical_default.yaml in the source tree.
std::string default_empirical_model_path();

}  // namespace ipt::model
