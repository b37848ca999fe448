// ipt-sysfs-feeder: plays an INA226-style hwmon device in a folder, fed from the plant at the
// gantry pose of GantryState, so that ipt-sensor --driver hwmon can run the simulated mission.
//   ipt-sysfs-feeder --config feeder.yaml      (keys: root, device_dir, device_name, rate_hz, plant.*)
// Writes <root>/<device_dir>/name once, then curr1_input (mA) and in1_input (mV) as integers, each
// atomically (write a temp file, rename), at rate_hz. Nothing is written before the first pose.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <random>

#include "gantryPubSubTypes.h"
#include "ipt/common/cli.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/sensor/plant_source.hpp"

namespace {

namespace fs = std::filesystem;

void write_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out << text << "\n";
  }
  fs::rename(tmp, path);
}

}  // namespace

int main(int argc, char** argv) {
  ipt::config::Schema schema;
  schema.add_string("vehicle_id", "vehicle-1", "Vehicle whose GantryState gives the transmitter pose");
  schema.add_string("root", "/tmp/ipt-hwmon", "Folder playing /sys/class/hwmon (created if missing)");
  schema.add_string("device_dir", "hwmon0", "Device folder under root");
  schema.add_string("device_name", "ina226", "Written to the device's `name` file");
  schema.add_double("rate_hz", 50.0, 1.0, 1000.0, "Hz", "How often the value files are rewritten");
  schema.add_int("seed", 1, 0, 2147483647, "", "Seed of the plant's sensor noise");
  ipt::sensor::add_plant_keys(schema);
  ipt::cli::Program prog("ipt-sysfs-feeder", "Feeds a fake hwmon sysfs tree from the plant at the gantry pose", &schema);
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    const std::string vehicle_id = cfg.get_string("vehicle_id");
    const fs::path dir = fs::path(cfg.get_string("root")) / cfg.get_string("device_dir");
    fs::create_directories(dir);
    write_atomic(dir / "name", cfg.get_string("device_name"));
    auto source = ipt::sensor::make_plant_source(cfg);
    std::mt19937_64 rng(static_cast<std::uint64_t>(cfg.get_int("seed")));

    ipt::shutdown::install_handlers();
    std::mutex mutex;
    std::optional<std::pair<double, double>> pose;
    ipt::dds::Participant participant(ctx.options.profiles_path, ctx.options.domain_id, "ipt-sysfs-feeder", ctx.options.qos_set);
    ipt::dds::Reader<ipt::msg::GantryStatePubSubType> gantry(
        participant, ipt::dds::topics::kGantryState, ipt::dds::roles::kStateReader,
        [&](const ipt::msg::GantryState& m, const ipt::dds::SampleContext&) {
          if (m.vehicle_id().to_string() != vehicle_id) return;
          std::lock_guard<std::mutex> lock(mutex);
          pose = std::make_pair(m.pose().x_m(), m.pose().y_m());
        });
    spdlog::info("ipt-sysfs-feeder: writing {} ({}) for vehicle {}", dir.string(), cfg.get_string("device_name"), vehicle_id);
    const auto period = std::chrono::milliseconds(static_cast<int>(1000.0 / cfg.get_double("rate_hz")));
    bool announced = false;
    while (!ipt::shutdown::requested()) {
      std::optional<std::pair<double, double>> p;
      {
        std::lock_guard<std::mutex> lock(mutex);
        p = pose;
      }
      if (p) {
        const double i_a = source->input_current_a(p->first, p->second, rng);
        const double v_v = source->input_voltage_v();
        write_atomic(dir / "curr1_input", std::to_string(std::lround(i_a * 1000.0)));
        write_atomic(dir / "in1_input", std::to_string(std::lround(v_v * 1000.0)));
        if (!announced) spdlog::info("first pose ({:.3f}, {:.3f}) m: I_in {:.4f} A", p->first, p->second, i_a);
        announced = true;
      }
      ipt::shutdown::wait_for(period);
    }
    return 0;
  });
}
