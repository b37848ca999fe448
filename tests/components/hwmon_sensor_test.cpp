// The hwmon/IIO driver against fake sysfs trees in a temp folder, including garbage content.
#include <gtest/gtest.h>

#include <filesystem>

#include "ipt/sensor/hwmon_sensor.hpp"
#include "process_util.hpp"

using namespace ipt::sensor;
using ipt::test::TempDir;
using ipt::test::write_file;
namespace fs = std::filesystem;

namespace {

void make_hwmon(const TempDir& root, const std::string& dir, const std::string& name, const std::string& curr,
                const std::string& volt) {
  fs::create_directories(root / dir);
  write_file(root / (dir + "/name"), name + "\n");
  if (!curr.empty()) write_file(root / (dir + "/curr1_input"), curr);
  if (!volt.empty()) write_file(root / (dir + "/in1_input"), volt);
}

HwmonParams params(const TempDir& root) {
  HwmonParams p;
  p.root = root.path().string();
  p.device_name = "ina226";
  return p;
}

}  // namespace

TEST(HwmonSensor, FindsDeviceByNameAndConvertsUnits) {
  TempDir root;
  make_hwmon(root, "hwmon0", "coretemp", "", "");
  make_hwmon(root, "hwmon1", "acpitz", "", "");
  make_hwmon(root, "hwmon3", "ina226", "512\n", "40025\n");
  HwmonSensor s(params(root));
  const Reading r = s.read(123);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.input_current_a, 0.512, 1e-12);
  EXPECT_NEAR(r.input_voltage_v, 40.025, 1e-12);
  EXPECT_EQ(r.time_ns, 123);
  EXPECT_NE(s.device_dir().find("hwmon3"), std::string::npos);
  // The value changes between reads (files rewritten by the kernel).
  write_file(root / "hwmon3/curr1_input", "-20\n");
  const Reading r2 = s.read(124);
  ASSERT_TRUE(r2.ok) << r2.error;
  EXPECT_NEAR(r2.input_current_a, -0.020, 1e-12);
}

TEST(HwmonSensor, GarbageAndMissingFilesAreClearErrors) {
  TempDir root;
  make_hwmon(root, "hwmon0", "ina226", "12a\n", "40000\n");
  HwmonSensor s(params(root));
  Reading r = s.read(1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("curr1_input"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("not a number"), std::string::npos) << r.error;
  for (const char* bad : {"", "\n", "nan", "1e999", "0x1f", "12 13"}) {
    write_file(root / "hwmon0/curr1_input", bad);
    r = s.read(2);
    EXPECT_FALSE(r.ok) << "accepted '" << bad << "'";
    EXPECT_FALSE(r.error.empty());
  }
  write_file(root / "hwmon0/curr1_input", "100\n");
  fs::remove(root / "hwmon0/in1_input");
  r = s.read(3);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("in1_input"), std::string::npos) << r.error;
  write_file(root / "hwmon0/in1_input", "999999999\n");  // 1 MV: implausible
  r = s.read(4);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("implausible"), std::string::npos) << r.error;
  write_file(root / "hwmon0/in1_input", "40000\n");
  r = s.read(5);
  EXPECT_TRUE(r.ok) << r.error;  // recovers once the data is good again
}

TEST(HwmonSensor, MissingDeviceNamesWhatWasFound) {
  TempDir root;
  make_hwmon(root, "hwmon0", "ina219", "1", "1");
  HwmonSensor s(params(root));
  const Reading r = s.read(1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("ina226"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("ina219"), std::string::npos) << r.error;
  HwmonParams p = params(root);
  p.root = (root / "nope");
  HwmonSensor s2(p);
  EXPECT_FALSE(s2.read(1).ok);
  // Hot-plug: the device appears later and is found without a restart.
  make_hwmon(root, "hwmon7", "ina226", "250", "39000");
  const Reading r3 = s.read(2);
  EXPECT_TRUE(r3.ok) << r3.error;
  EXPECT_NEAR(r3.input_current_a, 0.25, 1e-12);
}

TEST(HwmonSensor, IioRawTimesScale) {
  TempDir root;
  fs::create_directories(root / "iio:device0");
  write_file(root / "iio:device0/name", "ina226\n");
  write_file(root / "iio:device0/in_current3_raw", "400\n");
  write_file(root / "iio:device0/in_current3_scale", "1.250000\n");  // mA per LSB
  write_file(root / "iio:device0/in_voltage1_raw", "32000\n");
  write_file(root / "iio:device0/in_voltage1_scale", "1.25\n");      // mV per LSB
  HwmonParams p = params(root);
  p.mode = "iio";
  p.current_file = "in_current3";
  p.voltage_file = "in_voltage1";
  HwmonSensor s(p);
  EXPECT_STREQ(s.name(), "iio");
  Reading r = s.read(1);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.input_current_a, 0.5, 1e-12);
  EXPECT_NEAR(r.input_voltage_v, 40.0, 1e-12);
  write_file(root / "iio:device0/in_current3_scale", "oops\n");
  r = s.read(2);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("in_current3_scale"), std::string::npos) << r.error;
}

// --- Device selection. A fake sysfs laid out like the kernel's: the device lives under
// devices/.../i2c-1/<bus>-<addr>/hwmon/hwmonN, class/hwmon/hwmonN is a symlink to it and
// bus/i2c/devices/<bus>-<addr> a symlink to the I2C client folder (drivers/hwmon/hwmon.c
// registers hwmonN as a child of the client device; drivers/i2c/i2c-core-base.c names clients
// "%d-%04x"). hwmon numbers follow probe order, so a reboot can swap them.
namespace {

struct FakeSys {
  TempDir t;
  std::string cls() const { return t / "class/hwmon"; }
  std::string client(const std::string& name) const { return t / ("devices/soc/i2c-1/" + name); }
  std::string bus_link(const std::string& name) const { return t / ("bus/i2c/devices/" + name); }
  // Binds hwmon<n> named `chip` under I2C client `name` with the given readings.
  void bind(const std::string& name, int n, const std::string& chip, const std::string& curr_ma,
            const std::string& volt_mv) {
    const std::string dir = client(name) + "/hwmon/hwmon" + std::to_string(n);
    fs::create_directories(dir);
    write_file(dir + "/name", chip + "\n");
    write_file(dir + "/curr1_input", curr_ma);
    write_file(dir + "/in1_input", volt_mv);
    fs::create_directories(cls());
    fs::create_directory_symlink(dir, cls() + "/hwmon" + std::to_string(n));
    fs::create_directories(t / "bus/i2c/devices");
    if (!fs::exists(fs::symlink_status(bus_link(name)))) fs::create_directory_symlink(client(name), bus_link(name));
  }
  // A reboot: every hwmon device gone (numbers freed), clients stay.
  void unbind_all() {
    fs::remove_all(cls());
    for (const auto& c : fs::directory_iterator(t / "devices/soc/i2c-1")) fs::remove_all(c.path() / "hwmon");
  }
};

HwmonParams sel(const FakeSys& s) {
  HwmonParams p;
  p.root = s.cls();
  p.device_name = "ina238";
  return p;
}

}  // namespace

TEST(HwmonSensor, TwoDevicesOfOneNameWithoutSelectorIsAnErrorNamingBoth) {
  FakeSys s;
  s.bind("1-0040", 2, "ina238", "1500\n", "40000\n");
  s.bind("1-0041", 10, "ina238", "700\n", "12000\n");
  HwmonSensor h(sel(s));
  const Reading r = h.read(1);
  EXPECT_FALSE(r.ok) << "silently picked " << h.device_dir();
  for (const char* want : {"2 devices named 'ina238'", "hwmon2 (I2C 1-0040)", "hwmon10 (I2C 1-0041)", "hwmon.device_path",
                           "hwmon.i2c_bus"}) {
    EXPECT_NE(r.error.find(want), std::string::npos) << want << " missing in: " << r.error;
  }
}

TEST(HwmonSensor, I2cBusAndAddressSelectTheSameChipAcrossARenumbering) {
  FakeSys s;
  s.bind("1-0040", 2, "ina238", "1500\n", "40000\n");
  s.bind("1-0041", 10, "ina238", "700\n", "12000\n");
  HwmonParams p = sel(s);
  p.i2c_bus = 1;
  p.i2c_address = 0x40;
  {
    HwmonSensor h(p);
    const Reading r = h.read(1);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_NEAR(r.input_current_a, 1.5, 1e-12);
    EXPECT_NEAR(r.input_voltage_v, 40.0, 1e-12);
    EXPECT_NE(h.device_dir().find("hwmon2"), std::string::npos) << h.device_dir();
  }
  p.i2c_address = 0x41;
  {
    HwmonSensor h(p);
    const Reading r = h.read(1);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_NEAR(r.input_current_a, 0.7, 1e-12);
    EXPECT_NE(h.device_dir().find("hwmon10"), std::string::npos) << h.device_dir();
  }
  // Reboot: the chips probe in the other order. The address still finds the 0x40 chip, and a
  // running sensor re-finds it after its files vanished.
  p.i2c_address = 0x40;
  HwmonSensor h(p);
  ASSERT_TRUE(h.read(1).ok);
  s.unbind_all();
  EXPECT_FALSE(h.read(2).ok);
  s.bind("1-0041", 2, "ina238", "700\n", "12000\n");
  s.bind("1-0040", 10, "ina238", "1500\n", "40000\n");
  const Reading r = h.read(3);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.input_current_a, 1.5, 1e-12);
  EXPECT_NE(h.device_dir().find("hwmon10"), std::string::npos) << h.device_dir();
  // An address with no such chip names what is there.
  p.i2c_address = 0x45;
  HwmonSensor none(p);
  const Reading r2 = none.read(4);
  EXPECT_FALSE(r2.ok);
  EXPECT_NE(r2.error.find("1-0045"), std::string::npos) << r2.error;
  EXPECT_NE(r2.error.find("hwmon2 (I2C 1-0041)"), std::string::npos) << r2.error;
}

TEST(HwmonSensor, DevicePathResolvesItsHwmonChild) {
  FakeSys s;
  s.bind("1-0040", 2, "ina238", "1500\n", "40000\n");
  s.bind("1-0041", 10, "ina238", "700\n", "12000\n");
  HwmonParams p = sel(s);
  p.root = "/nonexistent";  // not needed with a device path
  p.device_path = s.bus_link("1-0041");
  HwmonSensor h(p);
  Reading r = h.read(1);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.input_current_a, 0.7, 1e-12);
  EXPECT_NE(h.device_dir().find("1-0041/hwmon/hwmon10"), std::string::npos) << h.device_dir();
  // Wrong chip at that path, and a client with no hwmon driver bound: clear errors.
  p.device_name = "ina226";
  r = HwmonSensor(p).read(2);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("named 'ina238', not 'ina226'"), std::string::npos) << r.error;
  fs::create_directories(s.client("1-0044"));
  p.device_name = "ina238";
  p.device_path = s.client("1-0044");
  r = HwmonSensor(p).read(3);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("1-0044/hwmon does not exist"), std::string::npos) << r.error;
}

TEST(HwmonSensor, ContradictorySelectorsAreRefused) {
  HwmonParams p;
  p.i2c_bus = 1;  // no address
  EXPECT_THROW(HwmonSensor{p}, std::invalid_argument);
  p.i2c_address = 0x80;  // not 7-bit
  EXPECT_THROW(HwmonSensor{p}, std::invalid_argument);
  p.i2c_address = 0x40;
  p.device_path = "/sys/bus/i2c/devices/1-0040";  // two selectors
  try {
    HwmonSensor h(p);
    ADD_FAILURE() << "accepted two selectors";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("use one"), std::string::npos) << e.what();
  }
  HwmonParams q;
  q.mode = "iio";
  q.shunt_resistor_uohm = 2000;
  EXPECT_THROW(HwmonSensor{q}, std::invalid_argument);
}

// drivers/hwmon/ina2xx.c: shunt_resistor is read-write, in micro-ohms; the driver recomputes its
// calibration from it, so curr1_input and power1_input follow.
TEST(HwmonSensor, ShuntResistorIsWrittenToTheKernelAttribute) {
  FakeSys s;
  s.bind("1-0040", 3, "ina226", "500\n", "30000\n");
  const std::string attr = s.client("1-0040") + "/hwmon/hwmon3/shunt_resistor";
  write_file(attr, "10000\n");  // the driver's default, 10 mOhm
  HwmonParams p = sel(s);
  p.device_name = "ina226";
  p.shunt_resistor_uohm = 2000;
  HwmonSensor h(p);
  ASSERT_TRUE(h.read(1).ok);
  EXPECT_EQ(ipt::test::read_file(attr), "2000\n");
  // A driver without the attribute (ina238 takes it from the device tree only): the read fails
  // and says where the value belongs.
  s.bind("1-0041", 4, "ina238", "500\n", "30000\n");
  p.device_name = "ina238";
  const Reading r = HwmonSensor(p).read(2);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("device tree"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("shunt-resistor = <2000>"), std::string::npos) << r.error;
}

// --- IIO scale and offset (Documentation/ABI/testing/sysfs-bus-iio): in_voltageY_scale applies
// to one channel, in_voltage_scale to every voltage channel without its own; same for _offset.
// ADC drivers that declare the scale info_mask_shared_by_type (e.g. drivers/iio/adc/imx93_adc.c,
// npcm_adc.c) expose only the shared in_voltage_scale.
TEST(HwmonSensor, IioSharedScaleAndOffsetWithPerChannelOverride) {
  EXPECT_EQ(iio_shared_stem("in_voltage1"), "in_voltage");
  EXPECT_EQ(iio_shared_stem("in_current12"), "in_current");
  EXPECT_EQ(iio_shared_stem("in_voltage0-voltage1"), "in_voltage-voltage");
  TempDir root;
  const std::string d = root / "iio:device0";
  fs::create_directories(d);
  write_file(d + "/name", "ads1115\n");
  write_file(d + "/in_voltage1_raw", "16000\n");
  write_file(d + "/in_voltage_scale", "2.5\n");    // mV per LSB, shared by every voltage channel
  write_file(d + "/in_current3_raw", "400\n");
  write_file(d + "/in_current_scale", "1.25\n");   // mA per LSB, shared
  write_file(d + "/in_current_offset", "-8\n");    // shared offset, added to raw
  HwmonParams p;
  p.mode = "iio";
  p.root = root.path().string();
  p.device_name = "ads1115";
  p.current_file = "in_current3";
  p.voltage_file = "in_voltage1";
  HwmonSensor s(p);
  Reading r = s.read(1);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.input_voltage_v, 40.0, 1e-12);           // 16000 * 2.5 mV
  EXPECT_NEAR(r.input_current_a, 0.49, 1e-12);           // (400 - 8) * 1.25 mA
  // A per-channel file overrides the shared one.
  write_file(d + "/in_voltage1_scale", "2.0\n");
  write_file(d + "/in_current3_offset", "0\n");
  r = s.read(2);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.input_voltage_v, 32.0, 1e-12);
  EXPECT_NEAR(r.input_current_a, 0.5, 1e-12);
  // No scale of either kind: the error names both files it looked for.
  fs::remove(d + "/in_voltage1_scale");
  fs::remove(d + "/in_voltage_scale");
  r = s.read(3);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("in_voltage1_scale nor in_voltage_scale"), std::string::npos) << r.error;
}
