// Launch manifests: defaults inherited, paths resolved, variables expanded, bad input rejected
// naming the component and key.
#include <gtest/gtest.h>

#include <cstdlib>

#include "ipt/launch/manifest.hpp"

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

}  // namespace
}  // namespace ipt::launch
