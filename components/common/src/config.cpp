#include "ipt/common/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

namespace ipt::config {
namespace {

const char* type_name(ParamType t) {
  switch (t) {
    case ParamType::kDouble: return "a number";
    case ParamType::kInt: return "an integer";
    case ParamType::kBool: return "true or false";
    case ParamType::kString: return "a string";
    case ParamType::kDoubleList: return "a list of numbers";
  }
  return "?";
}

std::string fmt_num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string range_text(const ParamSpec& s) {
  std::string unit = s.unit.empty() ? "" : " " + s.unit;
  return "[" + fmt_num(s.min) + ", " + fmt_num(s.max) + "]" + unit;
}

[[noreturn]] void fail(const std::string& origin, const std::string& key, const std::string& value,
                       const std::string& expected) {
  throw ConfigError(origin + ": key '" + key + "' = '" + value + "': expected " + expected);
}

std::string scalar_text(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

double parse_double(const std::string& origin, const ParamSpec& s, const YAML::Node& n) {
  if (!n.IsScalar()) fail(origin, s.key, scalar_text(n), type_name(s.type));
  const std::string& text = n.Scalar();
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    fail(origin, s.key, text, type_name(s.type));
  }
  if (used != text.size() || !std::isfinite(v)) fail(origin, s.key, text, "a finite number");
  return v;
}

Value parse_value(const std::string& origin, const ParamSpec& s, const YAML::Node& n) {
  switch (s.type) {
    case ParamType::kDouble: {
      double v = parse_double(origin, s, n);
      if (v < s.min || v > s.max) fail(origin, s.key, n.Scalar(), "a value in " + range_text(s));
      return v;
    }
    case ParamType::kInt: {
      if (!n.IsScalar()) fail(origin, s.key, scalar_text(n), type_name(s.type));
      const std::string& text = n.Scalar();
      std::size_t used = 0;
      long long v = 0;
      try {
        v = std::stoll(text, &used);
      } catch (const std::exception&) {
        fail(origin, s.key, text, type_name(s.type));
      }
      if (used != text.size()) fail(origin, s.key, text, type_name(s.type));
      if (v < s.min || v > s.max) fail(origin, s.key, text, "an integer in " + range_text(s));
      return static_cast<std::int64_t>(v);
    }
    case ParamType::kBool: {
      if (!n.IsScalar()) fail(origin, s.key, scalar_text(n), type_name(s.type));
      const std::string& t = n.Scalar();
      if (t == "true" || t == "True" || t == "TRUE") return true;
      if (t == "false" || t == "False" || t == "FALSE") return false;
      fail(origin, s.key, t, type_name(s.type));
    }
    case ParamType::kString: {
      if (!n.IsScalar()) fail(origin, s.key, scalar_text(n), type_name(s.type));
      const std::string& t = n.Scalar();
      if (!s.choices.empty()) {
        bool ok = false;
        std::string list;
        for (const auto& c : s.choices) {
          ok = ok || c == t;
          list += (list.empty() ? "" : " | ") + c;
        }
        if (!ok) fail(origin, s.key, t, "one of " + list);
      }
      return t;
    }
    case ParamType::kDoubleList: {
      if (!n.IsSequence()) fail(origin, s.key, scalar_text(n), type_name(s.type));
      if (n.size() < s.min_len || n.size() > s.max_len) {
        fail(origin, s.key, scalar_text(n),
             "a list of " + std::to_string(s.min_len) + ".." + std::to_string(s.max_len) + " numbers");
      }
      std::vector<double> out;
      for (const auto& e : n) {
        double v = parse_double(origin, s, e);
        if (v < s.min || v > s.max) {
          fail(origin, s.key, scalar_text(n), "every element in " + range_text(s));
        }
        out.push_back(v);
      }
      return out;
    }
  }
  fail(origin, s.key, scalar_text(n), "a known type");
}

std::string value_text(const Value& v) {
  struct V {
    std::string operator()(double d) const { return fmt_num(d); }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
    std::string operator()(const std::vector<double>& l) const {
      std::string out = "[";
      for (std::size_t i = 0; i < l.size(); ++i) out += (i ? ", " : "") + fmt_num(l[i]);
      return out + "]";
    }
  };
  return std::visit(V{}, v);
}

}  // namespace

Schema& Schema::add(ParamSpec spec) {
  if (spec.key.empty() || find(spec.key) != nullptr) {
    throw std::logic_error("config schema: duplicate or empty key '" + spec.key + "'");
  }
  params_.push_back(std::move(spec));
  return *this;
}

Schema& Schema::add_double(const std::string& key, double def, double min, double max,
                           const std::string& unit, const std::string& description) {
  ParamSpec s;
  s.key = key;
  s.type = ParamType::kDouble;
  s.default_value = def;
  s.min = min;
  s.max = max;
  s.unit = unit;
  s.description = description;
  return add(std::move(s));
}

Schema& Schema::add_int(const std::string& key, std::int64_t def, std::int64_t min,
                        std::int64_t max, const std::string& unit,
                        const std::string& description) {
  ParamSpec s;
  s.key = key;
  s.type = ParamType::kInt;
  s.default_value = def;
  s.min = static_cast<double>(min);
  s.max = static_cast<double>(max);
  s.unit = unit;
  s.description = description;
  return add(std::move(s));
}

Schema& Schema::add_bool(const std::string& key, bool def, const std::string& description) {
  ParamSpec s;
  s.key = key;
  s.type = ParamType::kBool;
  s.default_value = def;
  s.description = description;
  return add(std::move(s));
}

Schema& Schema::add_string(const std::string& key, const std::string& def,
                           const std::string& description, std::vector<std::string> choices) {
  ParamSpec s;
  s.key = key;
  s.type = ParamType::kString;
  s.default_value = def;
  s.description = description;
  s.choices = std::move(choices);
  return add(std::move(s));
}

Schema& Schema::add_double_list(const std::string& key, std::vector<double> def,
                                std::size_t min_len, std::size_t max_len, double min, double max,
                                const std::string& unit, const std::string& description) {
  ParamSpec s;
  s.key = key;
  s.type = ParamType::kDoubleList;
  s.default_value = std::move(def);
  s.min_len = min_len;
  s.max_len = max_len;
  s.min = min;
  s.max = max;
  s.unit = unit;
  s.description = description;
  return add(std::move(s));
}

Schema& Schema::advanced() {
  if (!params_.empty()) params_.back().advanced = true;
  return *this;
}

Schema& Schema::include(const std::string& prefix, const Schema& other) {
  for (ParamSpec s : other.params_) {
    s.key = prefix.empty() ? s.key : prefix + "." + s.key;
    add(std::move(s));
  }
  return *this;
}

const ParamSpec* Schema::find(const std::string& key) const {
  for (const auto& p : params_) {
    if (p.key == key) return &p;
  }
  return nullptr;
}

std::string Schema::to_yaml() const {
  // Nested maps, each section once (where its first key was declared: a section whose keys are
  // declared apart is still one map, as the loader refuses a repeated key), keys in declaration
  // order, a comment above each key.
  struct Section {
    std::vector<std::pair<std::string, const ParamSpec*>> items;  // name, spec (null: subsection)
    std::map<std::string, Section> children;
  };
  Section root;
  for (const auto& p : params_) {
    std::vector<std::string> parts;
    std::stringstream ss(p.key);
    for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
    Section* sec = &root;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
      if (sec->children.count(parts[i]) == 0) sec->items.emplace_back(parts[i], nullptr);
      sec = &sec->children[parts[i]];
    }
    sec->items.emplace_back(parts.back(), &p);
  }
  std::ostringstream os;
  std::function<void(const Section&, std::size_t)> emit = [&](const Section& sec, std::size_t depth) {
    const std::string indent(2 * depth, ' ');
    for (const auto& [name, spec] : sec.items) {
      if (spec == nullptr) {
        os << indent << name << ":\n";
        emit(sec.children.at(name), depth + 1);
        continue;
      }
      std::string info = spec->description;
      if (!spec->unit.empty()) info += " [" + spec->unit + "]";
      if (spec->type == ParamType::kDouble || spec->type == ParamType::kInt ||
          spec->type == ParamType::kDoubleList) {
        info += " range " + range_text(*spec);
      }
      if (!spec->choices.empty()) {
        std::string list;
        for (const auto& c : spec->choices) list += (list.empty() ? "" : " | ") + c;
        info += " (one of " + list + ")";
      }
      if (spec->advanced) info += " (advanced)";
      os << indent << "# " << info << "\n";
      os << indent << name << ": " << value_text(spec->default_value) << "\n";
    }
  };
  emit(root, 0);
  return os.str();
}

Config Config::defaults(const Schema& schema) {
  Config c(schema);
  for (const auto& p : schema.params()) c.values_[p.key] = p.default_value;
  c.origin_ = "<defaults>";
  return c;
}

Config Config::load_string(const Schema& schema, const std::string& yaml_text,
                           const std::string& origin) {
  Config c = defaults(schema);
  c.origin_ = origin;
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": not valid YAML: " + e.what());
  }
  if (!root || root.IsNull()) return c;  // empty file: all defaults
  if (!root.IsMap()) throw ConfigError(origin + ": expected a map of keys at the top level");

  std::map<std::string, int> seen;  // dotted key -> 1-based line where it was given (0: unknown)
  std::function<void(const YAML::Node&, const std::string&)> walk =
      [&](const YAML::Node& node, const std::string& prefix) {
        for (const auto& kv : node) {
          const std::string name = kv.first.as<std::string>();
          const std::string key = prefix.empty() ? name : prefix + "." + name;
          const YAML::Mark mark = kv.first.Mark();
          const int line = mark.is_null() ? 0 : mark.line + 1;
          if (const ParamSpec* spec = schema.find(key)) {
            // yaml-cpp keeps both pairs of a repeated key and this walk would let the last one
            // win: a key given twice is refused, naming both lines, also when it sits in two
            // copies of its section. (A section given twice with different keys is one section:
            // every value in it is read, none is overridden.)
            const auto [first, inserted] = seen.emplace(key, line);
            if (!inserted) {
              const auto at = [](int l) { return l > 0 ? "line " + std::to_string(l) : std::string("an earlier line"); };
              throw ConfigError(origin + ": " + at(line) + ": duplicate key '" + key + "' (first given at " +
                                at(first->second) + "): each key may appear once");
            }
            c.values_[key] = parse_value(origin, *spec, kv.second);
            c.set_[key] = true;
            continue;
          }
          bool is_section = false;
          for (const auto& p : schema.params()) {
            if (p.key.rfind(key + ".", 0) == 0) {
              is_section = true;
              break;
            }
          }
          if (!is_section) {
            throw ConfigError(origin + ": unknown key '" + key + "'");
          }
          if (!kv.second.IsMap()) {
            throw ConfigError(origin + ": key '" + key + "' = '" + scalar_text(kv.second) +
                              "': expected a section (map of keys)");
          }
          walk(kv.second, key);
        }
      };
  walk(root, "");
  return c;
}

Config Config::load_file(const Schema& schema, const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  return load_string(schema, ss.str(), path);
}

const Value& Config::raw(const std::string& key, ParamType type) const {
  const ParamSpec* spec = schema_->find(key);
  if (spec == nullptr) throw std::logic_error("config: undeclared key '" + key + "' read");
  if (spec->type != type) throw std::logic_error("config: key '" + key + "' read as wrong type");
  return values_.at(key);
}

double Config::get_double(const std::string& key) const {
  return std::get<double>(raw(key, ParamType::kDouble));
}
std::int64_t Config::get_int(const std::string& key) const {
  return std::get<std::int64_t>(raw(key, ParamType::kInt));
}
bool Config::get_bool(const std::string& key) const {
  return std::get<bool>(raw(key, ParamType::kBool));
}
const std::string& Config::get_string(const std::string& key) const {
  return std::get<std::string>(raw(key, ParamType::kString));
}
const std::vector<double>& Config::get_double_list(const std::string& key) const {
  return std::get<std::vector<double>>(raw(key, ParamType::kDoubleList));
}

bool Config::is_set(const std::string& key) const { return set_.count(key) != 0; }

void Config::set_from_text(const std::string& key, const std::string& text) {
  const ParamSpec* spec = schema_->find(key);
  if (spec == nullptr) throw ConfigError("override: unknown key '" + key + "'");
  YAML::Node n;
  try {
    n = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError("override: key '" + key + "' = '" + text + "': not valid YAML");
  }
  values_[key] = parse_value("override", *spec, n);
  set_[key] = true;
}

}  // namespace ipt::config
