// Launch manifests: defaults inherited, paths resolved, variables expanded, bad input rejected
// naming the component and key; the state files a component's config names.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "ipt/launch/manifest.hpp"
#include "ipt/launch/state_dirs.hpp"

namespace ipt::launch {
namespace {

TEST(LaunchManifest, DefaultsPathsAndVariables) {
  setenv("IPT_TEST_SPEED", "7", 1);
  const Manifest m = load_manifest_string(R"(
version: 1
defaults:
  profiles: qos/profiles.xml
  restart: {policy: on-failure, max_restarts: 2}
components:
  - name: actuator
    executable: ipt-actuator
    config: configs/actuator.yaml
    args: [--speed, "${IPT_TEST_SPEED}", "${IPT_TEST_UNSET:-x}"]
  - name: mission
    executable: ipt-mission
    host: vehicle
    restart: {policy: never}
)", "/opt/deploy");
  ASSERT_EQ(m.components.size(), 2u);
  const auto& a = m.components[0];
  EXPECT_EQ(a.profiles, "/opt/deploy/qos/profiles.xml");
  EXPECT_EQ(a.config, "/opt/deploy/configs/actuator.yaml");
  EXPECT_EQ(a.host, "local");
  EXPECT_EQ(a.restart.policy, RestartPolicy::kOnFailure);
  EXPECT_EQ(a.restart.max_restarts, 2);
  ASSERT_EQ(a.args.size(), 3u);
  EXPECT_EQ(a.args[1], "7");
  EXPECT_EQ(a.args[2], "x");
  EXPECT_EQ(m.components[1].restart.policy, RestartPolicy::kNever);
  EXPECT_EQ(m.components[1].host, "vehicle");
  EXPECT_EQ(m.hosts(), (std::vector<std::string>{"local", "vehicle"}));
}

TEST(LaunchManifest, RejectsUnknownKeysBadPoliciesAndDuplicates) {
  auto expect_error = [](const std::string& yaml, const std::string& needle) {
    try {
      load_manifest_string(yaml, "/d", "m.yaml");
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("components:\n  - {name: a, executable: x, colour: red}\n", "colour");
  expect_error("components:\n  - {name: a, executable: x, restart: {policy: always}}\n", "never | on-failure");
  expect_error("components:\n  - {name: a, executable: x}\n  - {name: a, executable: y}\n", "not used by another");
  expect_error("components:\n  - {name: a}\n", "executable");
  expect_error("components: []\n", "non-empty");
  expect_error("components:\n  - {name: a, executable: \"${IPT_SURELY_UNSET_VAR}\"}\n", "IPT_SURELY_UNSET_VAR");
}

TEST(LaunchManifest, UserKeyIsAName) {
  const Manifest m = load_manifest_string("defaults: {user: ipt}\ncomponents:\n  - {name: a, executable: x}\n"
                                          "  - {name: b, executable: y, user: nobody}\n", "/d");
  EXPECT_EQ(m.components[0].user, "ipt");
  EXPECT_EQ(m.components[1].user, "nobody");
  EXPECT_THROW(load_manifest_string("components:\n  - {name: a, executable: x, user: \"ro ot\"}\n", "/d"),
               config::ConfigError);
}

// The state files a component writes, from its config (sections given twice included, relative
// paths against the launcher's folder) and its --set arguments (the last wins); empty = off.
TEST(LaunchStateFiles, FromConfigAndSetArguments) {
  const auto dir = std::filesystem::temp_directory_path() / ("ipt-launch-state-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string cfg = (dir / "c.yaml").string();
  std::ofstream(cfg) << "store:\n  path: rel/s.sqlite\nhttp:\n  port_file: \"\"\nstore:\n  retention_s: 60\n"
                        "archive:\n  path: /var/lib/ipt/a.sqlite\ntransport:\n  serial_port: /dev/ttyUSB0\n";
  auto files = state_files("c", cfg, {"ipt-x", "--config", cfg}, "/work");
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].key, "store.path");
  EXPECT_EQ(files[0].file, "/work/rel/s.sqlite");
  EXPECT_EQ(files[0].origin, cfg);
  EXPECT_EQ(files[1].file, "/var/lib/ipt/a.sqlite");
  files = state_files("c", cfg, {"ipt-x", "--set", "archive.path=/a/1", "--set=archive.path=/b/2",
                                 "--set", "http.port_file=/run/p", "--set", "store.path="}, "/work");
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].key, "archive.path");
  EXPECT_EQ(files[0].file, "/b/2");
  EXPECT_EQ(files[0].origin, "--set");
  EXPECT_EQ(files[1].key, "http.port_file");
  EXPECT_TRUE(state_files("c", (dir / "missing.yaml").string(), {}, "/").empty());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ipt::launch
