#include "ipt/model/empirical_model.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace ipt::model {

namespace {

constexpr double kTableStepM = 0.0005;
constexpr const char* kFormat = "ipt-empirical-model/1";

double clip0(double v) { return v > 0.0 ? v : 0.0; }

double plane_fourier(const physics::FourierTerms& t, double r, double r_max) {
  return clip0(t(std::clamp(r, 0.0, r_max)));
}

void emit_terms(YAML::Emitter& out, const char* key, const physics::FourierTerms& t, double rmse) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "a0" << YAML::Value << t.a0;
  out << YAML::Key << "a1" << YAML::Value << t.a1;
  out << YAML::Key << "b1" << YAML::Value << t.b1;
  out << YAML::Key << "a2" << YAML::Value << t.a2;
  out << YAML::Key << "b2" << YAML::Value << t.b2;
  out << YAML::Key << "w_rad_m" << YAML::Value << t.w_rad_m;
  out << YAML::Key << "rmse" << YAML::Value << rmse;
  out << YAML::EndMap;
}

double need_double(const YAML::Node& node, const std::string& where, const std::string& path) {
  if (!node || !node.IsScalar()) {
    throw std::runtime_error(path + ": key '" + where + "' is missing or not a scalar");
  }
  try {
    const double v = node.as<double>();
    if (!std::isfinite(v)) throw YAML::Exception(YAML::Mark(), "not finite");
    return v;
  } catch (const YAML::Exception&) {
    throw std::runtime_error(path + ": key '" + where + "' = '" + node.Scalar() + "' is not a number");
  }
}

physics::FourierTerms read_terms(const YAML::Node& node, const std::string& where,
                                 const std::string& path, double& rmse) {
  if (!node || !node.IsMap()) throw std::runtime_error(path + ": key '" + where + "' is missing or not a map");
  physics::FourierTerms t;
  t.a0 = need_double(node["a0"], where + ".a0", path);
  t.a1 = need_double(node["a1"], where + ".a1", path);
  t.b1 = need_double(node["b1"], where + ".b1", path);
  t.a2 = need_double(node["a2"], where + ".a2", path);
  t.b2 = need_double(node["b2"], where + ".b2", path);
  t.w_rad_m = need_double(node["w_rad_m"], where + ".w_rad_m", path);
  rmse = node["rmse"] ? need_double(node["rmse"], where + ".rmse", path) : 0.0;
  return t;
}

}  // namespace

EmpiricalSignalModel::EmpiricalSignalModel(std::vector<EmpiricalPlane> planes, double fit_lateral_max_m,
                                           std::string source, std::optional<FarField> far_field)
    : planes_(std::move(planes)),
      fit_lateral_max_m_(fit_lateral_max_m),
      source_(std::move(source)),
      far_field_(far_field) {
  if (planes_.empty()) throw std::invalid_argument("EmpiricalSignalModel: no planes");
  if (!(fit_lateral_max_m_ > kTableStepM)) {
    throw std::invalid_argument("EmpiricalSignalModel: fit_lateral_max_m must be > 0.5 mm");
  }
  std::sort(planes_.begin(), planes_.end(),
            [](const EmpiricalPlane& a, const EmpiricalPlane& b) { return a.distal_m < b.distal_m; });
  for (std::size_t k = 0; k < planes_.size(); ++k) {
    if (!(planes_[k].distal_m > 0.0)) throw std::invalid_argument("EmpiricalSignalModel: distal_m must be > 0");
    if (k > 0 && planes_[k].distal_m - planes_[k - 1].distal_m < 1e-6) {
      throw std::invalid_argument("EmpiricalSignalModel: two planes at distal " +
                                  std::to_string(planes_[k].distal_m) + " m");
    }
    distal_.push_back(planes_[k].distal_m);
  }
  samples_ = static_cast<int>(std::ceil(fit_lateral_max_m_ / kTableStepM)) + 1;
  const double step = fit_lateral_max_m_ / (samples_ - 1);
  inv_step_ = 1.0 / step;
  for (const EmpiricalPlane& p : planes_) {
    for (int i = 0; i < samples_; ++i) {
      const double r = std::min(step * i, fit_lateral_max_m_);
      table_current_.push_back(plane_fourier(p.current, r, fit_lateral_max_m_));
      table_voltage_.push_back(plane_fourier(p.voltage, r, fit_lateral_max_m_));
    }
  }
  if (far_field_) {
    if (!(far_field_->current_a >= 0.0) || !(far_field_->voltage_v >= 0.0)) {
      throw std::invalid_argument("EmpiricalSignalModel: far_field values must be >= 0");
    }
    // Taper width from the fit's own slope over its last centimetre: a quadratic that leaves the
    // edge with that slope reaches the floor after w = 2 (edge - floor) / -slope.
    const int back = std::min(samples_ - 1, static_cast<int>(std::lround(0.01 * inv_step_)));
    const double span = back * step;
    auto width = [&](const std::vector<double>& tab, std::size_t k, double floor) {
      const double* t = tab.data() + k * static_cast<std::size_t>(samples_);
      const double edge = t[samples_ - 1], d = edge - floor;
      const double slope = back > 0 ? (edge - t[samples_ - 1 - back]) / span : 0.0;
      double w = kTaperMinM;
      if (d * slope < 0.0) w = 2.0 * std::abs(d) / std::abs(slope);
      return std::clamp(w, kTaperMinM, kTaperMaxM);
    };
    for (std::size_t k = 0; k < planes_.size(); ++k) {
      taper_current_m_.push_back(width(table_current_, k, far_field_->current_a));
      taper_voltage_m_.push_back(width(table_voltage_, k, far_field_->voltage_v));
    }
  }
}

double EmpiricalSignalModel::tail(SignalKind kind, int k, double lateral_m) const {
  const bool current = kind == SignalKind::kInputCurrent;
  const double floor = current ? far_field_->current_a : far_field_->voltage_v;
  const double w = (current ? taper_current_m_ : taper_voltage_m_)[static_cast<std::size_t>(k)];
  const double edge =
      (current ? table_current_ : table_voltage_)[static_cast<std::size_t>(k) * samples_ + samples_ - 1];
  const double x = (lateral_m - fit_lateral_max_m_) / w;
  const double q = x >= 1.0 ? 0.0 : (1.0 - x) * (1.0 - x);
  return clip0(floor + (edge - floor) * q);
}

template <typename PlaneFn>
double EmpiricalSignalModel::blend(double lateral_m, double distal_m, PlaneFn fn) const {
  const int n = static_cast<int>(distal_.size());
  if (n == 1 || distal_m <= distal_.front()) return fn(0, lateral_m);
  if (distal_m >= distal_.back()) return fn(n - 1, lateral_m);
  const auto it = std::upper_bound(distal_.begin(), distal_.end(), distal_m);
  const int k = static_cast<int>(it - distal_.begin()) - 1;
  const double h0 = distal_[k], h1 = distal_[k + 1], dh = h1 - h0;
  const double z0 = fn(k, lateral_m), z1 = fn(k + 1, lateral_m);
  if (n == 2) return z0 + (distal_m - h0) / dh * (z1 - z0);
  // Cubic Hermite with finite-difference slopes (Catmull-Rom on a non-uniform grid): the metal
  // effect makes z strongly curved in h near 16 cm, where a straight line between planes is off
  // by tens of mA. At the end planes the slope is that of the parabola through the last three.
  auto end_slope = [&](int a, int b, int c) {  // derivative at distal_[a] of the parabola a, b, c
    const double ha = distal_[a], hb = distal_[b], hc = distal_[c];
    return fn(a, lateral_m) * (2 * ha - hb - hc) / ((ha - hb) * (ha - hc)) +
           fn(b, lateral_m) * (ha - hc) / ((hb - ha) * (hb - hc)) +
           fn(c, lateral_m) * (ha - hb) / ((hc - ha) * (hc - hb));
  };
  const double m0 = k > 0 ? (z1 - fn(k - 1, lateral_m)) / (h1 - distal_[k - 1]) : end_slope(0, 1, 2);
  const double m1 = k + 2 < n ? (fn(k + 2, lateral_m) - z0) / (distal_[k + 2] - h0) : end_slope(n - 1, n - 2, n - 3);
  const double t = (distal_m - h0) / dh;
  const double t2 = t * t, t3 = t2 * t;
  const double z = (2 * t3 - 3 * t2 + 1) * z0 + (t3 - 2 * t2 + t) * dh * m0 + (-2 * t3 + 3 * t2) * z1 +
                   (t3 - t2) * dh * m1;
  return z > 0.0 ? z : 0.0;
}

double EmpiricalSignalModel::expected(SignalKind kind, double lateral_m, double distal_m) const {
  if (far_field_ && lateral_m > fit_lateral_max_m_) {
    return blend(lateral_m, distal_m, [&](int k, double r) { return tail(kind, k, r); });
  }
  const double* tab = kind == SignalKind::kInputCurrent ? table_current_.data() : table_voltage_.data();
  const double fr = std::clamp(lateral_m, 0.0, fit_lateral_max_m_) * inv_step_;
  const int i = std::min(static_cast<int>(fr), samples_ - 2);
  const double t = fr - i;
  const int stride = samples_;
  return blend(lateral_m, distal_m, [&](int k, double) {
    const double* p = tab + static_cast<std::size_t>(k) * stride + i;
    return p[0] + t * (p[1] - p[0]);
  });
}

double EmpiricalSignalModel::fourier_value(SignalKind kind, double lateral_m, double distal_m) const {
  if (far_field_ && lateral_m > fit_lateral_max_m_) return expected(kind, lateral_m, distal_m);
  return blend(lateral_m, distal_m, [&](int k, double r) {
    const physics::FourierTerms& terms =
        kind == SignalKind::kInputCurrent ? planes_[k].current : planes_[k].voltage;
    return plane_fourier(terms, r, fit_lateral_max_m_);
  });
}

void EmpiricalSignalModel::valid_distal_range(double& lo_m, double& hi_m) const {
  lo_m = distal_.front();
  hi_m = distal_.back();
}

std::string EmpiricalSignalModel::name() const {
  return "empirical(" + std::to_string(planes_.size()) + " planes)";
}

void EmpiricalSignalModel::save_yaml(const std::string& path) const {
  YAML::Emitter out;
  out.SetDoublePrecision(10);
  out << YAML::Comment(
      "ipt empirical misalignment model: eq. 15 z(r) = a0 + a1 cos(w r + b1) + a2 cos(2 w r + b2)\n"
      "per distal plane; current in A, voltage in V, phases in rad, w in rad/m, rmse = fit residual.\n"
      "Beyond fit_lateral_max_m: a quadratic taper to far_field when given, else the edge value held;\n"
      "between planes, cubic in h;\n"
      "outside the planes, the nearest plane. See components/physics/include/ipt/model/empirical_model.hpp");
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kFormat;
  out << YAML::Key << "fit_lateral_max_m" << YAML::Value << fit_lateral_max_m_;
  out << YAML::Key << "source" << YAML::Value << source_;
  out << YAML::Key << "planes" << YAML::Value << YAML::BeginSeq;
  for (const EmpiricalPlane& p : planes_) {
    out << YAML::BeginMap;
    out << YAML::Key << "distal_m" << YAML::Value << p.distal_m;
    out << YAML::Key << "repeats" << YAML::Value << p.repeats;
    emit_terms(out, "current", p.current, p.current_rmse_a);
    emit_terms(out, "voltage", p.voltage, p.voltage_rmse_v);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  if (far_field_) {
    out << YAML::Key << "far_field" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "current_a" << YAML::Value << far_field_->current_a;
    out << YAML::Key << "voltage_v" << YAML::Value << far_field_->voltage_v;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write empirical model '" + path + "'");
  f << out.c_str() << "\n";
  if (!f) throw std::runtime_error("error writing empirical model '" + path + "'");
}

EmpiricalSignalModel EmpiricalSignalModel::load_yaml(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error("cannot open empirical model '" + path + "'");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw std::runtime_error(path + ": top level must be a map");
  if (!root["format"] || root["format"].as<std::string>() != kFormat) {
    throw std::runtime_error(path + ": key 'format' must be '" + kFormat + "'");
  }
  const double r_max = need_double(root["fit_lateral_max_m"], "fit_lateral_max_m", path);
  const YAML::Node planes = root["planes"];
  if (!planes || !planes.IsSequence() || planes.size() == 0) {
    throw std::runtime_error(path + ": key 'planes' must be a non-empty list");
  }
  std::vector<EmpiricalPlane> out;
  for (std::size_t k = 0; k < planes.size(); ++k) {
    const std::string where = "planes[" + std::to_string(k) + "]";
    EmpiricalPlane p;
    p.distal_m = need_double(planes[k]["distal_m"], where + ".distal_m", path);
    p.repeats = planes[k]["repeats"] ? static_cast<int>(need_double(planes[k]["repeats"], where + ".repeats", path)) : 0;
    p.current = read_terms(planes[k]["current"], where + ".current", path, p.current_rmse_a);
    p.voltage = read_terms(planes[k]["voltage"], where + ".voltage", path, p.voltage_rmse_v);
    out.push_back(p);
  }
  const std::string source = root["source"] ? root["source"].as<std::string>() : "";
  std::optional<FarField> far;
  if (const YAML::Node ff = root["far_field"]) {
    if (!ff.IsMap()) throw std::runtime_error(path + ": key 'far_field' must be a map");
    far = FarField{need_double(ff["current_a"], "far_field.current_a", path),
                   need_double(ff["voltage_v"], "far_field.voltage_v", path)};
  }
  try {
    return EmpiricalSignalModel(std::move(out), r_max, source, far);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

EmpiricalSignalModel fit_empirical_model(const std::vector<physics::SweepSample>& samples,
                                         double fit_lateral_max_m, const std::string& source) {
  std::vector<EmpiricalPlane> planes;
  const std::vector<physics::SweepPlane> averaged = physics::average_sweeps(samples);
  double reach = 0.0;
  for (const physics::SweepPlane& sp : averaged) {
    if (!sp.lateral_m.empty()) reach = std::max(reach, sp.lateral_m.back());
  }
  std::optional<FarField> far;
  if (reach >= fit_lateral_max_m + kFarFieldSpanM - 1e-9) {
    // Outer half of the tail: past where the coupling collapses, the signal is its floor.
    const double from = 0.5 * (fit_lateral_max_m + reach);
    double sc = 0.0, sv = 0.0;
    int n = 0;
    for (const physics::SweepPlane& sp : averaged) {
      for (std::size_t i = 0; i < sp.lateral_m.size(); ++i) {
        if (sp.lateral_m[i] < from - 1e-9) continue;
        sc += sp.input_current_a[i];
        sv += sp.rectified_voltage_v[i];
        ++n;
      }
    }
    far = FarField{clip0(sc / n), clip0(sv / n)};
  }
  for (const physics::SweepPlane& sp : averaged) {
    std::vector<double> r, cur, vol;
    for (std::size_t i = 0; i < sp.lateral_m.size(); ++i) {
      if (sp.lateral_m[i] > fit_lateral_max_m + 1e-9) continue;
      r.push_back(sp.lateral_m[i]);
      cur.push_back(sp.input_current_a[i]);
      vol.push_back(sp.rectified_voltage_v[i]);
    }
    if (r.size() < 6) {
      throw std::invalid_argument("fit_empirical_model: plane at " + std::to_string(sp.distal_m) +
                                  " m has " + std::to_string(r.size()) + " points within the fit range (need 6)");
    }
    const physics::FourierFitResult fc = physics::fit_fourier(r, cur);
    const physics::FourierFitResult fv = physics::fit_fourier(r, vol);
    EmpiricalPlane p;
    p.distal_m = sp.distal_m;
    p.repeats = sp.repeats;
    p.current = fc.terms;
    p.voltage = fv.terms;
    p.current_rmse_a = fc.rmse;
    p.voltage_rmse_v = fv.rmse;
    planes.push_back(p);
  }
  return EmpiricalSignalModel(std::move(planes), fit_lateral_max_m, source, far);
}

}  // namespace ipt::model
