#include "ipt/common/config.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

using ipt::config::Config;
using ipt::config::ConfigError;
using ipt::config::Schema;

namespace {

Schema make_schema() {
  Schema s;
  s.add_double("gantry.speed_m_s", 0.03, 0.001, 1.0, "m/s", "Feed speed of jog moves")
      .add_int("filter.particles", 1875, 10, 10000000, "", "Particle count")
      .add_bool("gantry.home_on_start", true, "Run the homing cycle at start-up")
      .add_string("driver", "sim", "Hardware driver", {"sim", "grbl"})
      .add_double_list("workspace_m", {0.8, 0.8}, 2, 2, 0.01, 5.0, "m", "Workspace size x, y");
  return s;
}

std::string error_of(const Schema& s, const std::string& yaml) {
  try {
    Config::load_string(s, yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Config, DefaultsApplyWhenKeysAbsent) {
  const Schema s = make_schema();
  const Config c = Config::load_string(s, "driver: grbl\n");
  EXPECT_DOUBLE_EQ(c.get_double("gantry.speed_m_s"), 0.03);
  EXPECT_EQ(c.get_int("filter.particles"), 1875);
  EXPECT_TRUE(c.get_bool("gantry.home_on_start"));
  EXPECT_EQ(c.get_string("driver"), "grbl");
  EXPECT_TRUE(c.is_set("driver"));
  EXPECT_FALSE(c.is_set("gantry.speed_m_s"));
}

TEST(Config, NestedSectionsAndListsParse) {
  const Schema s = make_schema();
  const Config c = Config::load_string(
      s, "gantry:\n  speed_m_s: 0.5\n  home_on_start: false\nworkspace_m: [0.6, 0.7]\n");
  EXPECT_DOUBLE_EQ(c.get_double("gantry.speed_m_s"), 0.5);
  EXPECT_FALSE(c.get_bool("gantry.home_on_start"));
  ASSERT_EQ(c.get_double_list("workspace_m").size(), 2u);
  EXPECT_DOUBLE_EQ(c.get_double_list("workspace_m")[1], 0.7);
}

TEST(Config, UnknownKeyIsRejectedByName) {
  const std::string e = error_of(make_schema(), "gantry:\n  sped_m_s: 0.5\n");
  EXPECT_NE(e.find("unknown key 'gantry.sped_m_s'"), std::string::npos) << e;
}

TEST(Config, WrongTypeNamesKeyValueAndExpectation) {
  const std::string e = error_of(make_schema(), "filter:\n  particles: many\n");
  EXPECT_NE(e.find("filter.particles"), std::string::npos) << e;
  EXPECT_NE(e.find("'many'"), std::string::npos) << e;
  EXPECT_NE(e.find("an integer"), std::string::npos) << e;
  EXPECT_NE(error_of(make_schema(), "gantry:\n  home_on_start: yes please\n"), "");
  EXPECT_NE(error_of(make_schema(), "gantry: 3\n").find("expected a section"), std::string::npos);
}

TEST(Config, OutOfRangeNamesTheRangeAndUnit) {
  const std::string e = error_of(make_schema(), "gantry: {speed_m_s: 2.5}\n");
  EXPECT_NE(e.find("gantry.speed_m_s"), std::string::npos) << e;
  EXPECT_NE(e.find("[0.001, 1] m/s"), std::string::npos) << e;
  EXPECT_NE(error_of(make_schema(), "workspace_m: [0.8]\n").find("list of 2..2"), std::string::npos);
  EXPECT_NE(error_of(make_schema(), "workspace_m: [0.8, 9]\n").find("every element"),
            std::string::npos);
}

TEST(Config, ChoicesAreEnforced) {
  const std::string e = error_of(make_schema(), "driver: hwmon\n");
  EXPECT_NE(e.find("one of sim | grbl"), std::string::npos) << e;
}

TEST(Config, InvalidYamlAndMissingFileAreErrors) {
  EXPECT_NE(error_of(make_schema(), "gantry: [unclosed\n").find("not valid YAML"), std::string::npos);
  EXPECT_THROW(Config::load_file(make_schema(), "/nonexistent/x.yaml"), ConfigError);
}

TEST(Config, NonFiniteNumbersAreRejected) {
  EXPECT_NE(error_of(make_schema(), "gantry: {speed_m_s: .nan}\n"), "");
  EXPECT_NE(error_of(make_schema(), "gantry: {speed_m_s: 0.1abc}\n"), "");
}

// yaml-cpp keeps the last of two equal keys silently (issue 12): a repeated key is refused,
// naming the key, the file and both lines, at any depth and across two copies of its section.
TEST(Config, DuplicateKeyIsRefusedWithBothLines) {
  const Schema s = make_schema();
  std::string e = error_of(s, "driver: sim\ngantry:\n  speed_m_s: 0.1\n  speed_m_s: 0.2\n");
  EXPECT_NE(e.find("test.yaml: line 4: duplicate key 'gantry.speed_m_s' (first given at line 3)"),
            std::string::npos) << e;
  e = error_of(s, "driver: sim\ndriver: grbl\n");
  EXPECT_NE(e.find("test.yaml: line 2: duplicate key 'driver' (first given at line 1)"), std::string::npos) << e;
  // The same key in two copies of its section.
  e = error_of(s, "gantry:\n  speed_m_s: 0.1\nfilter:\n  particles: 100\ngantry:\n  speed_m_s: 0.3\n");
  EXPECT_NE(e.find("line 6: duplicate key 'gantry.speed_m_s' (first given at line 2)"), std::string::npos) << e;
  // Flow maps too.
  e = error_of(s, "gantry: {speed_m_s: 0.1, speed_m_s: 0.1}\n");
  EXPECT_NE(e.find("duplicate key 'gantry.speed_m_s'"), std::string::npos) << e;
  // Equal leaf names in different sections are different keys.
  EXPECT_EQ(error_of(s, "gantry:\n  speed_m_s: 0.1\nworkspace_m: [0.5, 0.5]\n"), "");
}

// A section given twice with different keys (as the shipped bridge configs do) reads every value.
TEST(Config, SectionGivenTwiceReadsBothHalves) {
  const Schema s = make_schema();
  const Config c = Config::load_string(
      s, "gantry:\n  speed_m_s: 0.2\nfilter:\n  particles: 100\ngantry:\n  home_on_start: false\n");
  EXPECT_DOUBLE_EQ(c.get_double("gantry.speed_m_s"), 0.2);
  EXPECT_FALSE(c.get_bool("gantry.home_on_start"));
  EXPECT_EQ(c.get_int("filter.particles"), 100);
}

// --print-config output is a valid config: each section once even when its keys are declared
// apart (here gantry.speed_m_s, then filter, then gantry.home_on_start).
TEST(Config, ToYamlGivesEachSectionOnce) {
  const std::string text = make_schema().to_yaml();
  std::size_t n = 0;
  for (std::size_t at = text.find("\ngantry:"); at != std::string::npos; at = text.find("\ngantry:", at + 1)) ++n;
  if (text.rfind("gantry:", 0) == 0) ++n;
  EXPECT_EQ(n, 1u) << text;
}

TEST(Config, DuplicateKeyInAFileNamesThePath) {
  const std::string path = ::testing::TempDir() + "/ipt_config_dup_test.yaml";
  {
    std::ofstream f(path);
    f << "# comment line\nfilter:\n  particles: 100\n  particles: 200\n";
  }
  try {
    Config::load_file(make_schema(), path);
    ADD_FAILURE() << "a duplicate key was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": line 4: duplicate key 'filter.particles' (first given at line 3)"),
              std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Config, ToYamlRoundTripsToDefaults) {
  const Schema s = make_schema();
  const std::string text = s.to_yaml();
  EXPECT_NE(text.find("# Feed speed of jog moves [m/s]"), std::string::npos) << text;
  const Config c = Config::load_string(s, text);
  EXPECT_DOUBLE_EQ(c.get_double("gantry.speed_m_s"), 0.03);
  EXPECT_EQ(c.get_string("driver"), "sim");
  EXPECT_EQ(c.get_double_list("workspace_m").size(), 2u);
}

TEST(Config, OverrideIsValidated) {
  const Schema s = make_schema();
  Config c = Config::defaults(s);
  c.set_from_text("gantry.speed_m_s", "0.2");
  EXPECT_DOUBLE_EQ(c.get_double("gantry.speed_m_s"), 0.2);
  EXPECT_THROW(c.set_from_text("gantry.speed_m_s", "7"), ConfigError);
  EXPECT_THROW(c.set_from_text("no.such", "1"), ConfigError);
}

TEST(Config, IncludeComposesUnderPrefix) {
  Schema inner;
  inner.add_double("radius_m", 0.2, 0.01, 1.0, "m", "Coil radius");
  Schema outer;
  outer.include("tx", inner);
  const Config c = Config::load_string(outer, "tx: {radius_m: 0.25}\n");
  EXPECT_DOUBLE_EQ(c.get_double("tx.radius_m"), 0.25);
}
