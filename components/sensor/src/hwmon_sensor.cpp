#include "ipt/sensor/hwmon_sensor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace ipt::sensor {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

bool read_small_file(const std::string& path, std::string& out, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = fmt::format("cannot read {}: {}", path, std::strerror(errno));
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  out = ss.str();
  if (out.size() > 256) out.resize(256);
  return true;
}

std::string join(const std::vector<std::string>& v) {
  if (v.empty()) return "none";
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

std::optional<double> read_number_file(const std::string& path, std::string& error) {
  std::string raw;
  if (!read_small_file(path, raw, error)) return std::nullopt;
  const std::string t = trim(raw);
  if (t.empty()) {
    error = fmt::format("{} is empty", path);
    return std::nullopt;
  }
  // Sysfs writes plain decimal numbers; strtod alone would also take hex, "inf" and "nan".
  const bool decimal = t.find_first_not_of("0123456789+-.eE") == std::string::npos;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (!decimal || errno != 0 || end != t.c_str() + t.size() || !std::isfinite(v)) {
    error = fmt::format("{} holds '{}', not a number", path, t.substr(0, 40));
    return std::nullopt;
  }
  return v;
}

HwmonSensor::HwmonSensor(HwmonParams params) : params_(std::move(params)) {}

std::optional<std::string> HwmonSensor::find_device(std::string& error) const {
  std::error_code ec;
  if (!fs::is_directory(params_.root, ec)) {
    error = fmt::format("sysfs root {} does not exist", params_.root);
    return std::nullopt;
  }
  const std::string prefix = params_.mode == "iio" ? "iio:device" : "hwmon";
  std::vector<std::string> dirs;
  for (const auto& entry : fs::directory_iterator(params_.root, ec)) {
    const std::string n = entry.path().filename().string();
    if (n.rfind(prefix, 0) == 0) dirs.push_back(entry.path().string());
  }
  std::sort(dirs.begin(), dirs.end());
  std::vector<std::string> names;
  for (const std::string& d : dirs) {
    std::string content, e;
    if (!read_small_file(d + "/name", content, e)) continue;
    const std::string n = trim(content);
    names.push_back(n);
    if (n == params_.device_name) return d;
  }
  error = fmt::format("no {}* device named '{}' under {} (found: {})", prefix, params_.device_name,
                      params_.root, join(names));
  return std::nullopt;
}

std::optional<double> HwmonSensor::read_value(const std::string& stem, std::string& error) const {
  if (params_.mode != "iio") return read_number_file(device_dir_ + "/" + stem, error);
  const auto raw = read_number_file(device_dir_ + "/" + stem + "_raw", error);
  if (!raw) return std::nullopt;
  const auto scale = read_number_file(device_dir_ + "/" + stem + "_scale", error);
  if (!scale) return std::nullopt;
  double offset = 0.0;
  std::error_code ec;
  if (fs::exists(device_dir_ + "/" + stem + "_offset", ec)) {
    const auto o = read_number_file(device_dir_ + "/" + stem + "_offset", error);
    if (!o) return std::nullopt;
    offset = *o;
  }
  return (*raw + offset) * *scale;
}

Reading HwmonSensor::read(std::int64_t now_ns) {
  Reading r;
  r.time_ns = now_ns;
  if (device_dir_.empty()) {
    const auto dir = find_device(r.error);
    if (!dir) return r;
    device_dir_ = *dir;
  }
  const auto current_ma = read_value(params_.current_file, r.error);
  const auto voltage_mv = current_ma ? read_value(params_.voltage_file, r.error) : std::nullopt;
  if (!current_ma || !voltage_mv) {
    device_dir_.clear();  // look the device up again next time (it may have been re-probed)
    return r;
  }
  const double i_a = *current_ma * 1e-3 * params_.current_scale;
  const double v_v = *voltage_mv * 1e-3;
  if (std::fabs(i_a) > params_.max_abs_current_a || std::fabs(v_v) > params_.max_abs_voltage_v) {
    r.error = fmt::format("implausible reading from {}: {} A, {} V (limits {} A, {} V)", device_dir_, i_a, v_v,
                          params_.max_abs_current_a, params_.max_abs_voltage_v);
    return r;
  }
  r.input_current_a = i_a;
  r.input_voltage_v = v_v;
  r.ok = true;
  return r;
}

}  // namespace ipt::sensor
