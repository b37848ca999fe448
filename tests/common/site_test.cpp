// Tier 1: the site file parser (ipt/common/site.hpp): what a field engineer may write, and the
// clear error for everything else.
#include "ipt/common/site.hpp"

#include <gtest/gtest.h>

#include <map>

#include "ipt/common/config.hpp"

using ipt::config::ConfigError;
using ipt::site::parse;

namespace {

std::string error_of(const std::string& text) {
  try {
    parse(text, "site.env");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SiteFile, TheShippedKeysParseWithCommentsBlankLinesAndQuotes) {
  const auto s = parse("# a comment\n\nIPT_DOMAIN_ID=7\nIPT_QOS_SET=field\nIPT_DS_ADDRESS=\"10.1.2.3\"\n"
                       "IPT_DS_PORT=11900\nIPT_DS_ID=2\nIPT_VEHICLE_ID='vehicle-9'\nIPT_STATE_DIR=/srv/ipt\n"
                       "IPT_LOG_DIR=/srv/ipt/log\n",
                       "site.env");
  EXPECT_EQ(s.domain_id, 7);
  EXPECT_EQ(s.ds_address, "10.1.2.3");
  EXPECT_EQ(s.ds_port, 11900);
  EXPECT_EQ(s.ds_id, 2);
  EXPECT_EQ(s.vehicle_id, "vehicle-9");
  EXPECT_EQ(s.state_dir, "/srv/ipt");
  EXPECT_EQ(s.log_dir, "/srv/ipt/log");
  const auto vars = s.env();
  std::map<std::string, std::string> env(vars.begin(), vars.end());
  EXPECT_EQ(env["IPT_SITE_FILE"], "site.env");
  EXPECT_EQ(env["IPT_DS_ADDRESS"], "10.1.2.3");
  EXPECT_EQ(env["IPT_DOMAIN_ID"], "7");
  EXPECT_EQ(env["IPT_VEHICLE_ID"], "vehicle-9");
}

TEST(SiteFile, DefaultsAreTheUnitsOnes) {
  const auto s = parse("IPT_DS_ADDRESS=10.77.0.4\n", "site.env");
  EXPECT_EQ(s.domain_id, 0);
  EXPECT_EQ(s.qos_set, "field");
  EXPECT_EQ(s.ds_port, 11811);
  EXPECT_EQ(s.state_dir, "/var/lib/ipt");
  EXPECT_TRUE(s.log_dir.empty());
}

TEST(SiteFile, SetFieldWithoutADiscoveryServerIsRefused) {
  EXPECT_NE(error_of("IPT_DOMAIN_ID=0\n").find("IPT_DS_ADDRESS is not set"), std::string::npos);
  // A one-host set needs none.
  EXPECT_EQ(error_of("IPT_QOS_SET=\"\"\nIPT_DOMAIN_ID=3\n"), "");
}

TEST(SiteFile, EveryBadLineIsNamedWithItsLineNumber) {
  const std::string ds = "IPT_DS_ADDRESS=10.77.0.4\n";
  EXPECT_NE(error_of(ds + "IPT_FOO=1\n").find("site.env:2: unknown key IPT_FOO"), std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_DS_ADDRESS=10.77.0.5\n").find("site.env:2: IPT_DS_ADDRESS is given twice"),
            std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_DOMAIN_ID=233\n").find("IPT_DOMAIN_ID 233 is out of range 0..232"), std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_DOMAIN_ID=-1\n").find("expected an integer"), std::string::npos);
  EXPECT_NE(error_of("IPT_DS_ADDRESS=fleet.local\n").find("not a dotted IPv4 address"), std::string::npos);
  EXPECT_NE(error_of("IPT_DS_ADDRESS=10.77.0.400\n").find("not a dotted IPv4 address"), std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_DS_PORT=0\n").find("out of range 1..65535"), std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_STATE_DIR=var/lib/ipt\n").find("expected an absolute folder"), std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_VEHICLE_ID=vehicle 1\n").find("needs quotes"), std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_VEHICLE_ID=\"vehicle 1\"\n").find("expected letters, digits"), std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_QOS_SET=Field\n").find("lower-case"), std::string::npos);
  EXPECT_NE(error_of(ds + "IPT_DOMAIN_ID = 0\n").find("not a variable name"), std::string::npos);
  EXPECT_NE(error_of(ds + "export IPT_DOMAIN_ID=0\n").find("not a variable name"), std::string::npos);
  EXPECT_NE(error_of(ds + "just words\n").find("expected KEY=VALUE"), std::string::npos);
}

TEST(SiteFile, AMissingFileIsAConfigErrorNamingIt) {
  try {
    ipt::site::load_file("/nonexistent/site.env");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/site.env: cannot be read"), std::string::npos);
  }
}

TEST(SiteFile, AddressHelpers) {
  EXPECT_EQ(ipt::site::ipv4_error("127.0.0.1"), "");
  EXPECT_NE(ipt::site::ipv4_error("::1"), "");
  EXPECT_TRUE(ipt::site::is_local_address("127.0.0.1"));
  EXPECT_FALSE(ipt::site::is_local_address("192.0.2.77"));  // TEST-NET-1: never assigned
  EXPECT_EQ(ipt::site::route_error("127.0.0.1", 11811), "");
}
