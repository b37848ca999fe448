#include "ipt/sensor/hwmon_sensor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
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

std::string iio_shared_stem(const std::string& channel) {
  // Drop each digit run that ends the name or precedes '-': the channel index (in_voltage1,
  // in_voltage0-voltage1). Digits inside a word are kept.
  std::string out;
  for (std::size_t i = 0; i < channel.size();) {
    if (std::isdigit(static_cast<unsigned char>(channel[i])) != 0) {
      std::size_t j = i;
      while (j < channel.size() && std::isdigit(static_cast<unsigned char>(channel[j])) != 0) ++j;
      if (j == channel.size() || channel[j] == '-') {
        i = j;
        continue;
      }
      out.append(channel, i, j - i);
      i = j;
      continue;
    }
    out.push_back(channel[i++]);
  }
  return out;
}

HwmonSensor::HwmonSensor(HwmonParams params) : params_(std::move(params)) {
  const bool by_bus = params_.i2c_bus >= 0 || params_.i2c_address >= 0;
  if (by_bus && (params_.i2c_bus < 0 || params_.i2c_address < 0)) {
    throw std::invalid_argument(fmt::format(
        "hwmon.i2c_bus ({}) and hwmon.i2c_address ({}) select a device together: set both or neither",
        params_.i2c_bus, params_.i2c_address));
  }
  if (by_bus && (params_.i2c_address < 0x03 || params_.i2c_address > 0x77)) {
    throw std::invalid_argument(fmt::format("hwmon.i2c_address 0x{:02x} is not a 7-bit I2C client address (0x03..0x77)",
                                            params_.i2c_address));
  }
  if (by_bus && !params_.device_path.empty()) {
    throw std::invalid_argument(fmt::format("hwmon.device_path ({}) and hwmon.i2c_bus/i2c_address ({}-{:04x}) both "
                                            "select the device: use one",
                                            params_.device_path, params_.i2c_bus, params_.i2c_address));
  }
  if (params_.shunt_resistor_uohm > 0 && params_.mode == "iio") {
    throw std::invalid_argument("hwmon.shunt_resistor_uohm is for hwmon mode (the kernel's shunt_resistor "
                                "attribute); an IIO ADC's scale already holds its conversion");
  }
}

namespace {

// The I2C client folder name the kernel gives a device: <bus>-<address, 4 hex digits>.
std::string i2c_client_name(int bus, int address) { return fmt::format("{}-{:04x}", bus, address); }

// The I2C client a sysfs device folder belongs to: the nearest component of its resolved path
// that looks like <bus>-<4 hex digits> (…/i2c-1/1-0040/hwmon/hwmon2 -> 1-0040), or "".
std::string i2c_client_of(const std::string& dir) {
  std::error_code ec;
  const fs::path real = fs::canonical(dir, ec);
  if (ec) return "";
  std::string found;
  for (const auto& part : real) {
    const std::string n = part.string();
    const auto dash = n.find('-');
    if (dash == std::string::npos || dash == 0 || n.size() != dash + 5) continue;
    const bool bus = n.find_first_not_of("0123456789") == dash;
    const bool addr = n.find_first_not_of("0123456789abcdef", dash + 1) == std::string::npos;
    if (bus && addr) found = n;  // the last one: the device itself, not a mux upstream
  }
  return found;
}

}  // namespace

std::optional<std::string> HwmonSensor::find_device(std::string& error) const {
  const bool iio = params_.mode == "iio";
  const std::string prefix = iio ? "iio:device" : "hwmon";
  std::error_code ec;
  // Selector 1: the device's own folder; its hwmon/hwmonN (or iio:deviceN) child is the one.
  if (!params_.device_path.empty()) {
    const fs::path base = iio ? fs::path(params_.device_path) : fs::path(params_.device_path) / "hwmon";
    if (!fs::is_directory(base, ec)) {
      error = fmt::format("hwmon.device_path {}: {} does not exist (no {} driver bound to that device?)",
                          params_.device_path, base.string(), iio ? "IIO" : "hwmon");
      return std::nullopt;
    }
    std::vector<std::string> dirs;
    for (const auto& entry : fs::directory_iterator(base, ec)) {
      if (entry.path().filename().string().rfind(prefix, 0) == 0) dirs.push_back(entry.path().string());
    }
    std::sort(dirs.begin(), dirs.end());
    if (dirs.size() != 1) {
      error = fmt::format("hwmon.device_path {}: expected one {}* folder in {}, found {}", params_.device_path,
                          prefix, base.string(), dirs.empty() ? std::string("none") : join(dirs));
      return std::nullopt;
    }
    std::string content, e;
    if (!read_small_file(dirs[0] + "/name", content, e)) {
      error = e;
      return std::nullopt;
    }
    if (trim(content) != params_.device_name) {
      error = fmt::format("{} is named '{}', not '{}' (hwmon.device_name)", dirs[0], trim(content),
                          params_.device_name);
      return std::nullopt;
    }
    return dirs[0];
  }
  if (!fs::is_directory(params_.root, ec)) {
    error = fmt::format("sysfs root {} does not exist", params_.root);
    return std::nullopt;
  }
  std::vector<std::string> dirs;
  for (const auto& entry : fs::directory_iterator(params_.root, ec)) {
    const std::string n = entry.path().filename().string();
    if (n.rfind(prefix, 0) == 0) dirs.push_back(entry.path().string());
  }
  std::sort(dirs.begin(), dirs.end());
  std::vector<std::string> names;
  std::vector<std::string> matches;
  for (const std::string& d : dirs) {
    std::string content, e;
    if (!read_small_file(d + "/name", content, e)) continue;
    const std::string n = trim(content);
    names.push_back(n);
    if (n == params_.device_name) matches.push_back(d);
  }
  if (matches.empty()) {
    error = fmt::format("no {}* device named '{}' under {} (found: {})", prefix, params_.device_name,
                        params_.root, join(names));
    return std::nullopt;
  }
  auto describe = [&] {
    std::vector<std::string> c;
    for (const auto& d : matches) {
      const std::string client = i2c_client_of(d);
      c.push_back(fs::path(d).filename().string() + " (" + (client.empty() ? "not on I2C" : "I2C " + client) + ")");
    }
    return join(c);
  };
  // Selector 2: the I2C client <bus>-<addr> the device hangs off.
  if (params_.i2c_bus >= 0) {
    const std::string want = i2c_client_name(params_.i2c_bus, params_.i2c_address);
    std::vector<std::string> hits;
    for (const auto& d : matches) {
      if (i2c_client_of(d) == want) hits.push_back(d);
    }
    if (hits.size() == 1) return hits[0];
    error = fmt::format("no single '{}' device on I2C {} (bus {}, address 0x{:02x}) under {}; candidates: {}",
                        params_.device_name, want, params_.i2c_bus, params_.i2c_address, params_.root, describe());
    return std::nullopt;
  }
  if (matches.size() > 1) {
    error = fmt::format("{} devices named '{}' under {}: {}; pick one with hwmon.device_path "
                        "(e.g. /sys/bus/i2c/devices/1-0040) or hwmon.i2c_bus + hwmon.i2c_address",
                        matches.size(), params_.device_name, params_.root, describe());
    return std::nullopt;
  }
  return matches[0];
}

bool HwmonSensor::apply_shunt(const std::string& dir, std::string& error) const {
  if (params_.shunt_resistor_uohm <= 0) return true;
  const std::string path = dir + "/shunt_resistor";
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    error = fmt::format("{} has no shunt_resistor attribute: its driver ('{}') takes the shunt from the device tree "
                        "only (shunt-resistor = <{}>; in micro-ohms); set it there, or leave "
                        "hwmon.shunt_resistor_uohm at 0 and correct the current with hwmon.current_scale",
                        dir, params_.device_name, params_.shunt_resistor_uohm);
    return false;
  }
  const auto now = read_number_file(path, error);
  if (!now) return false;
  if (*now == static_cast<double>(params_.shunt_resistor_uohm)) return true;
  {
    std::ofstream out(path);
    out << params_.shunt_resistor_uohm << "\n";
    out.flush();
    if (!out) {
      error = fmt::format("cannot write {} ({} µΩ; it holds {}): {}; run as root or e.g. "
                          "`echo {} | sudo tee {}` at boot",
                          path, params_.shunt_resistor_uohm, *now, std::strerror(errno), params_.shunt_resistor_uohm,
                          path);
      return false;
    }
  }
  const auto after = read_number_file(path, error);
  if (!after) return false;
  if (*after != static_cast<double>(params_.shunt_resistor_uohm)) {
    error = fmt::format("{} holds {} after writing {} µΩ (the driver refused the value)", path, *after,
                        params_.shunt_resistor_uohm);
    return false;
  }
  return true;
}

std::optional<double> HwmonSensor::read_value(const std::string& stem, std::string& error) const {
  if (params_.mode != "iio") return read_number_file(device_dir_ + "/" + stem, error);
  const auto raw = read_number_file(device_dir_ + "/" + stem + "_raw", error);
  if (!raw) return std::nullopt;
  // Per-channel attribute, else the channel type's shared one (sysfs-bus-iio: in_voltageY_scale
  // and in_voltage_scale; the per-channel one wins when both exist).
  const std::string shared = iio_shared_stem(stem);
  auto pick = [&](const std::string& what) -> std::string {
    std::error_code ec;
    const std::string own = device_dir_ + "/" + stem + "_" + what;
    if (fs::exists(own, ec)) return own;
    const std::string common = device_dir_ + "/" + shared + "_" + what;
    if (shared != stem && fs::exists(common, ec)) return common;
    return "";
  };
  const std::string scale_path = pick("scale");
  if (scale_path.empty()) {
    error = fmt::format("{}: neither {}_scale nor {}_scale exists", device_dir_, stem, shared);
    return std::nullopt;
  }
  const auto scale = read_number_file(scale_path, error);
  if (!scale) return std::nullopt;
  double offset = 0.0;
  if (const std::string offset_path = pick("offset"); !offset_path.empty()) {
    const auto o = read_number_file(offset_path, error);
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
    if (!dir || !apply_shunt(*dir, r.error)) return r;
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
