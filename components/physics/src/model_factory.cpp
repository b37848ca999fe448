#include "ipt/model/model_factory.hpp"

#include <stdexcept>

#include "ipt/model/empirical_model.hpp"

#ifndef IPT_PHYSICS_DATA_DIR
#define IPT_PHYSICS_DATA_DIR "components/physics/data"
#endif

namespace ipt::model {

SignalKind parse_signal_kind(const std::string& text) {
  if (text == "current") return SignalKind::kInputCurrent;
  if (text == "voltage") return SignalKind::kRectifiedVoltage;
  throw std::invalid_argument("signal kind '" + text + "' is not one of: current, voltage");
}

const char* to_string(SignalKind kind) {
  switch (kind) {
    case SignalKind::kInputCurrent:
      return "current";
    case SignalKind::kRectifiedVoltage:
      return "voltage";
  }
  return "?";
}

std::string default_empirical_model_path() {
  return std::string(IPT_PHYSICS_DATA_DIR) + "/empirical_default.yaml";
}

SignalModelSpec parse_signal_model_spec(const std::string& text) {
  static const std::string kPrefix = "empirical:";
  SignalModelSpec spec;
  if (text == "numerical") return spec;
  if (text.compare(0, kPrefix.size(), kPrefix) == 0 && text.size() > kPrefix.size()) {
    spec.kind = SignalModelSpec::Kind::kEmpirical;
    const std::string path = text.substr(kPrefix.size());
    spec.empirical_path = path == "default" ? default_empirical_model_path() : path;
    return spec;
  }
  throw std::invalid_argument("signal model '" + text +
                              "' is not one of: numerical, empirical:<path.yaml>, empirical:default");
}

std::string to_string(const SignalModelSpec& spec) {
  return spec.kind == SignalModelSpec::Kind::kNumerical ? std::string("numerical")
                                                        : "empirical:" + spec.empirical_path;
}

std::unique_ptr<SignalModel> make_signal_model(const SignalModelSpec& spec, const physics::LinkParams& link,
                                               const NumericalTableSpec& table) {
  if (spec.kind == SignalModelSpec::Kind::kNumerical) {
    return std::make_unique<NumericalSignalModel>(link, table);
  }
  return std::make_unique<EmpiricalSignalModel>(EmpiricalSignalModel::load_yaml(spec.empirical_path));
}

std::unique_ptr<SignalModel> make_signal_model(const std::string& spec_text, const physics::LinkParams& link) {
  return make_signal_model(parse_signal_model_spec(spec_text), link);
}

}  // namespace ipt::model
