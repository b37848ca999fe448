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
