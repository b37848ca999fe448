// GRBL 1.1 status-line parser and protocol helpers: fields in any order, WPos+WCO, malformed lines
// rejected with a reason.
#include <gtest/gtest.h>

#include "ipt/actuator/grbl_protocol.hpp"

namespace g = ipt::actuator::grbl;

TEST(GrblStatus, ParsesIdleWithMposAndFs) {
  const auto r = g::parse_status("<Idle|MPos:12.500,-3.250,0.000|FS:0,0|WCO:0.000,0.000,0.000>\r\n");
  ASSERT_TRUE(r.report) << r.error;
  EXPECT_EQ(r.report->state, "Idle");
  ASSERT_EQ(r.report->mpos_mm.size(), 3u);
  EXPECT_DOUBLE_EQ(r.report->mpos_mm[0], 12.5);
  EXPECT_DOUBLE_EQ(r.report->mpos_mm[1], -3.25);
  EXPECT_TRUE(r.report->has_feed);
  EXPECT_TRUE(r.report->has_wco);
}

TEST(GrblStatus, FieldsInAnyOrder) {
  const auto a = g::parse_status("<Jog|FS:1800,0|Bf:15,128|MPos:1.000,2.000,3.000|Ln:99>");
  const auto b = g::parse_status("<Jog|Ln:99|MPos:1.000,2.000,3.000|Bf:15,128|FS:1800,0>");
  ASSERT_TRUE(a.report) << a.error;
  ASSERT_TRUE(b.report) << b.error;
  EXPECT_EQ(a.report->mpos_mm, b.report->mpos_mm);
  EXPECT_DOUBLE_EQ(a.report->feed_mm_min, 1800.0);
  EXPECT_DOUBLE_EQ(b.report->feed_mm_min, 1800.0);
  EXPECT_EQ(a.report->other.at("Bf"), "15,128");
}

TEST(GrblStatus, SubstateAndFeedOnly) {
  const auto r = g::parse_status("<Hold:0|MPos:0.000,0.000,0.000|F:500>");
  ASSERT_TRUE(r.report) << r.error;
  EXPECT_EQ(r.report->state, "Hold");
  EXPECT_EQ(r.report->substate, 0);
  EXPECT_DOUBLE_EQ(r.report->feed_mm_min, 500.0);
}

TEST(GrblStatus, WposPlusWcoGivesMachinePosition) {
  const auto r = g::parse_status("<Idle|WPos:10.000,20.000,0.000|FS:0,0|WCO:5.000,-5.000,0.000>");
  ASSERT_TRUE(r.report) << r.error;
  const auto m = g::machine_position_mm(*r.report, {});
  ASSERT_TRUE(m);
  EXPECT_DOUBLE_EQ((*m)[0], 15.0);
  EXPECT_DOUBLE_EQ((*m)[1], 15.0);
  // Without WCO in this report, the last known WCO is used.
  const auto r2 = g::parse_status("<Idle|FS:0,0|WPos:1.000,1.000,0.000>");
  ASSERT_TRUE(r2.report) << r2.error;
  const auto m2 = g::machine_position_mm(*r2.report, {5.0, -5.0, 0.0});
  ASSERT_TRUE(m2);
  EXPECT_DOUBLE_EQ((*m2)[0], 6.0);
  EXPECT_DOUBLE_EQ((*m2)[1], -4.0);
  EXPECT_FALSE(g::machine_position_mm(*r2.report, {}));  // no WCO known yet
}

TEST(GrblStatus, MalformedLinesRejectedWithReason) {
  struct Case {
    const char* line;
    const char* why;  // a fragment of the expected error
  };
  const Case cases[] = {
      {"Idle|MPos:0,0,0>", "not enclosed"},
      {"<Idle|MPos:0,0,0", "not enclosed"},
      {"<Walking|MPos:0,0,0>", "unknown machine state"},
      {"<Idle|MPos:0,abc,0>", "not a number"},
      {"<Idle|MPos:0>", "axes"},
      {"<Idle|FS:0,0>", "neither MPos nor WPos"},
      {"<Idle|MPos:0,0,0|WPos:0,0,0>", "both"},
      {"<Idle|MPos:0,0,0|garbage>", "name:value"},
      {"<Idle|MPos:0,0,0|FS:1>", "bad FS"},
      {"<Idle|MPos:0,0,0|MPos:1,1,1>", "repeated"},
      {"", "not enclosed"},
  };
  for (const Case& c : cases) {
    const auto r = g::parse_status(c.line);
    EXPECT_FALSE(r.report) << "accepted: " << c.line;
    EXPECT_NE(r.error.find(c.why), std::string::npos) << "line '" << c.line << "' error: " << r.error;
  }
}

TEST(GrblProtocol, AlarmErrorBannerSettingJog) {
  EXPECT_EQ(g::parse_alarm("ALARM:1\r"), 1);
  EXPECT_FALSE(g::parse_alarm("ALARM:x"));
  EXPECT_EQ(g::parse_error("error:15"), 15);
  EXPECT_FALSE(g::parse_error("ok"));
  EXPECT_NE(g::alarm_text(1).find("Hard limit"), std::string::npos);
  EXPECT_NE(g::error_text(15).find("Jog target exceeds machine travel"), std::string::npos);
  EXPECT_EQ(g::parse_banner("Grbl 1.1h ['$' for help]\r\n"), std::string("1.1h"));
  EXPECT_FALSE(g::parse_banner("[MSG:'$H'|'$X' to unlock]"));
  const auto s = g::parse_setting("$130=800.000");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->first, 130);
  EXPECT_DOUBLE_EQ(s->second, 800.0);
  EXPECT_FALSE(g::parse_setting("$130=abc"));
  EXPECT_EQ(g::jog_command(-100.0, -250.5, 1800.0), "$J=G53 G21 X-100.000 Y-250.500 F1800");
}
