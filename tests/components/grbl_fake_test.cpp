// The fake GRBL's protocol engine in-process (no pty): the behaviours the driver tests rely on and
// the ones they cannot reach through the controller (hard limit with soft limits off, lockout).
#include <gtest/gtest.h>

#include "ipt/actuator/fake_grbl.hpp"

using ipt::actuator::FakeGrbl;
using ipt::actuator::FakeGrblParams;

namespace {

// Feeds `bytes` at time t, ticks, and returns everything the fake said.
std::string say(FakeGrbl& g, const std::string& bytes, double t) {
  g.receive(bytes, t);
  g.tick(t);
  return g.take_output();
}

FakeGrbl booted(FakeGrblParams p) {
  FakeGrbl g(p);
  g.tick(1.0);  // past banner_delay_s
  const std::string banner = g.take_output();
  EXPECT_NE(banner.find("Grbl 1.1h ['$' for help]"), std::string::npos) << banner;
  return g;
}

}  // namespace

TEST(GrblFake, BootsLockedAndRefusesGcodeUntilUnlocked) {
  FakeGrbl g = booted(FakeGrblParams{});
  EXPECT_EQ(g.state(), "Alarm");
  EXPECT_EQ(say(g, "$J=G90 G21 X10 Y10 F1000\n", 1.1), "error:9\r\n");
  EXPECT_NE(say(g, "$X\n", 1.2).find("ok"), std::string::npos);
  EXPECT_EQ(g.state(), "Idle");
  EXPECT_EQ(say(g, "$J=G90 G21 X10 Y10 F1000\n", 1.3), "ok\r\n");
  EXPECT_EQ(g.state(), "Jog");
}

TEST(GrblFake, SoftLimitsRejectAndHardLimitAlarms) {
  FakeGrblParams p;
  p.homing_enabled = false;
  FakeGrbl soft = booted(p);
  EXPECT_EQ(say(soft, "$J=G90 G21 X900 Y400 F3000\n", 1.1), "error:15\r\n");
  p.soft_limits = false;
  p.time_scale = 100.0;
  FakeGrbl hard = booted(p);
  EXPECT_EQ(say(hard, "$J=G90 G21 X900 Y400 F3000\n", 1.1), "ok\r\n");
  std::string out;
  for (double t = 1.1; t < 3.0 && out.find("ALARM") == std::string::npos; t += 0.01) out += say(hard, "", t);
  EXPECT_NE(out.find("ALARM:1"), std::string::npos) << out;
  EXPECT_EQ(hard.state(), "Alarm");
  EXPECT_NEAR(hard.x_mm(), 800.0, 1e-9);
}

TEST(GrblFake, RealtimeStatusInsideALineAndJogCancel) {
  FakeGrblParams p;
  p.homing_enabled = false;
  FakeGrbl g = booted(p);
  // '?' in the middle of a line is answered at once and does not corrupt the line.
  const std::string out = say(g, "$J=G90 G21 X5?00 Y400 F1800\n", 1.1);
  EXPECT_EQ(out.rfind("<Idle|MPos:400.000,400.000,0.000|FS:0,0", 0), 0u) << out;
  EXPECT_NE(out.find("ok"), std::string::npos) << out;
  say(g, "", 2.0);
  EXPECT_EQ(g.state(), "Jog");
  say(g, std::string(1, static_cast<char>(0x85)), 2.1);
  EXPECT_EQ(g.state(), "Idle");
  EXPECT_GT(g.x_mm(), 400.0);
  EXPECT_LT(g.x_mm(), 500.0);
}

TEST(GrblFake, SoftResetInMotionGivesAlarm3ThenBanner) {
  FakeGrblParams p;
  p.homing_enabled = false;
  FakeGrbl g = booted(p);
  say(g, "$J=G90 G21 X500 Y400 F1800\n", 1.1);
  const std::string out = say(g, std::string(1, 0x18), 1.5);
  EXPECT_NE(out.find("ALARM:3"), std::string::npos) << out;
  const std::string later = say(g, "", 2.0);
  EXPECT_NE(later.find("Grbl 1.1h"), std::string::npos) << later;
  EXPECT_EQ(g.state(), "Alarm");
}
