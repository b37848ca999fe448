// Declared-once configuration: every parameter has a type, a default, a range and a unit.
//
// A Schema declares parameters under dotted keys that map to nested YAML maps
// (`gantry.speed_m_s` <-> `gantry: {speed_m_s: 0.03}`). Config::load_file validates a YAML file
// against it: unknown keys, a key given twice (naming both lines; yaml-cpp would let the last
// win), wrong types and out-of-range values are rejected with a ConfigError naming the key, the
// value and what was expected. A section given twice with different keys reads as one. Invalid config is never quietly repaired.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace ipt::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ParamType { kDouble, kInt, kBool, kString, kDoubleList };

using Value = std::variant<double, std::int64_t, bool, std::string, std::vector<double>>;

struct ParamSpec {
  std::string key;
  ParamType type{ParamType::kDouble};
  Value default_value;
  double min{0.0};  // numeric range (ints and list elements too)
  double max{0.0};
  std::size_t min_len{0};  // list length bounds
  std::size_t max_len{0};
  std::vector<std::string> choices;  // strings: allowed values, empty = any
  std::string unit;
  std::string description;
  bool advanced{false};
};

class Schema {
 public:
  Schema& add_double(const std::string& key, double default_value, double min, double max,
                     const std::string& unit, const std::string& description);
  Schema& add_int(const std::string& key, std::int64_t default_value, std::int64_t min,
                  std::int64_t max, const std::string& unit, const std::string& description);
  Schema& add_bool(const std::string& key, bool default_value, const std::string& description);
  Schema& add_string(const std::string& key, const std::string& default_value,
                     const std::string& description, std::vector<std::string> choices = {});
  Schema& add_double_list(const std::string& key, std::vector<double> default_value,
                          std::size_t min_len, std::size_t max_len, double min, double max,
                          const std::string& unit, const std::string& description);
  // Marks the most recently added parameter as rarely needed (shown as such in to_yaml()).
  Schema& advanced();

  // Adds every parameter of `other` under `prefix.` (for composing a component's schema).
  Schema& include(const std::string& prefix, const Schema& other);

  const ParamSpec* find(const std::string& key) const;
  const std::vector<ParamSpec>& params() const { return params_; }

  // A commented YAML file holding every default: the shipped config is its own manual.
  std::string to_yaml() const;

 private:
  Schema& add(ParamSpec spec);
  std::vector<ParamSpec> params_;
};

class Config {
 public:
  static Config defaults(const Schema& schema);
  static Config load_file(const Schema& schema, const std::string& path);
  static Config load_string(const Schema& schema, const std::string& yaml_text,
                            const std::string& origin = "<string>");

  double get_double(const std::string& key) const;
  std::int64_t get_int(const std::string& key) const;
  bool get_bool(const std::string& key) const;
  const std::string& get_string(const std::string& key) const;
  const std::vector<double>& get_double_list(const std::string& key) const;

  // True when the key was given in the file (not defaulted).
  bool is_set(const std::string& key) const;

  // Overrides one value after validation against the schema (e.g. from a command-line flag);
  // throws ConfigError like load does.
  void set_from_text(const std::string& key, const std::string& text);

  const std::string& origin() const { return origin_; }

 private:
  explicit Config(const Schema& schema) : schema_(&schema) {}
  const Value& raw(const std::string& key, ParamType type) const;

  const Schema* schema_;
  std::map<std::string, Value> values_;
  std::map<std::string, bool> set_;
  std::string origin_;
};

}  // namespace ipt::config
