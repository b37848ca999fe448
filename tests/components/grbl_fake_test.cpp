// The fake GRBL's protocol engine in-process (no pty). Each test names the firmware behaviour it
// reproduces (gnea/grbl v1.1h, grbl/*.c); the driver tests then run against the same engine.
#include <gtest/gtest.h>

#include <cmath>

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

// Runs the fake from t to t_end in 10 ms steps, returning its output.
std::string run(FakeGrbl& g, double& t, double t_end) {
  std::string out;
  for (; t < t_end; t += 0.01) out += say(g, "", t);
  return out;
}

FakeGrblParams fast() {
  FakeGrblParams p;
  p.boot_delay_s = 0.5;
  p.banner_delay_s = 0.01;
  p.time_scale = 100.0;
  return p;
}

// Powered up at t = 0 and past the boot delay.
FakeGrbl booted(FakeGrblParams p, const std::string& expect_banner = "Grbl 1.1h ['$' for help]") {
  FakeGrbl g(p);
  g.power_up(0.0);
  EXPECT_EQ(say(g, "?", 0.1), "") << "no answer while the bootloader runs";
  const std::string banner = say(g, "", 1.0);
  EXPECT_NE(banner.find(expect_banner), std::string::npos) << banner;
  return g;
}

// Homes and returns the time after the cycle.
double home(FakeGrbl& g, double t) {
  g.receive("$H\n", t);
  std::string out;
  for (; out.find("ok") == std::string::npos && t < t + 100; t += 0.01) out += say(g, "", t);
  EXPECT_EQ(g.state(), "Idle") << out;
  return t;
}

}  // namespace

// main.c / protocol.c protocol_main_loop: $22=1 boots into Alarm with the unlock message;
// system.c: $J outside Idle/Jog is error:8, other G-code in Alarm is error:9.
TEST(GrblFake, BootsLockedAndJogInAlarmIsError8) {
  FakeGrbl g = booted(fast());
  EXPECT_EQ(g.state(), "Alarm");
  EXPECT_EQ(say(g, "$J=G53 G21 X-10 Y-10 F1000\n", 1.1), "error:8\r\n");
  EXPECT_EQ(say(g, "G10 L2 P1 X1\n", 1.1), "error:9\r\n");
  EXPECT_EQ(say(g, "$X\n", 1.2), "[MSG:Caution: Unlocked]\r\nok\r\n");
  EXPECT_EQ(g.state(), "Idle");
  // protocol.c: '\r' and '\n' both end a line: "\r\n" is a line and an empty line.
  EXPECT_EQ(say(g, "$X\r\n", 1.3), "ok\r\nok\r\n");
}

// main.c: sys_position is cleared at power-up wherever the gantry stands; limits.c limits_go_home:
// homing towards + ($23 bit clear) sets -pulloff, towards - sets -max_travel + pulloff; no status
// report while the cycle runs (one, state Home, when it ends, before the ok); Z first (config.h).
TEST(GrblFake, PowerUpReadsZeroAndHomingSetsTheNegativeFrame) {
  FakeGrblParams p = fast();
  p.start_x_mm = 300;
  p.start_y_mm = 600;
  p.homing_dir_mask = 2;  // y homes towards its min end
  FakeGrbl g = booted(p);
  EXPECT_EQ(say(g, "?", 1.0).rfind("<Alarm|MPos:0.000,0.000,0.000|", 0), 0u);
  double t = 1.0;
  g.receive("$H\n", t);
  std::string during;
  for (int i = 0; i < 20; ++i) {
    t += 0.002;
    during += say(g, "?", t);
  }
  EXPECT_EQ(during, "") << "GRBL answers no '?' during the homing cycle";
  EXPECT_EQ(g.state(), "Home");
  std::string out = run(g, t, t + 3.0);
  EXPECT_EQ(out.rfind("<Home|MPos:-2.000,-798.000,-2.000|", 0), 0u) << out;
  EXPECT_NE(out.find(">\r\nok\r\n"), std::string::npos) << out;
  EXPECT_EQ(out.find("<", 1), std::string::npos) << "one deferred report only: " << out;
  EXPECT_EQ(g.state(), "Idle");
  EXPECT_DOUBLE_EQ(g.physical_x_mm(), 798.0);  // pulled off the max-end switch
  EXPECT_DOUBLE_EQ(g.physical_y_mm(), 2.0);    // pulled off the min-end switch
  // The cycle took its physical time: (800-300) mm at $25=1500 mm/min is 20 s of machine time.
  FakeGrbl slow = booted(p);
  slow.receive("$H\n", 1.0);
  double ts = 1.0;
  run(slow, ts, 1.19);
  EXPECT_EQ(slow.state(), "Home") << "homing 500 mm at 1500 mm/min cannot end in 19 s of machine time";
}

// limits.c with HOMING_FORCE_SET_ORIGIN: homing sets 0; system.c system_check_travel_limits: a
// $23-set axis then accepts [0, max_travel].
TEST(GrblFake, ForceSetOriginHomesToZeroAndFlipsTheSoftLimitsOfMaskedAxes) {
  FakeGrblParams p = fast();
  p.force_set_origin = true;
  p.homing_dir_mask = 1;
  FakeGrbl g = booted(p);
  EXPECT_NE(say(g, "$I\n", 1.0).find("[OPT:VZ,15,128]"), std::string::npos);
  double t = home(g, 1.0);
  EXPECT_EQ(say(g, "?", t).rfind("<Idle|MPos:0.000,0.000,0.000|", 0), 0u);
  EXPECT_EQ(say(g, "$J=G53 G21 X100 Y-1 F1000\n", t), "ok\r\n");
  g.receive(std::string(1, static_cast<char>(0x85)), t + 0.001);
  run(g, t, t + 1.0);
  EXPECT_EQ(say(g, "$J=G53 G21 X-1 Y-1 F1000\n", t), "error:15\r\n") << "x homes to min: [0, 800]";
  EXPECT_EQ(say(g, "$J=G53 G21 X1 Y1 F1000\n", t), "error:15\r\n") << "y homes to max: [-800, 0]";
}

// jog.c jog_execute: soft limits check the target against the machine space [-max_travel, 0].
TEST(GrblFake, SoftLimitsAcceptOnlyTheNegativeMachineSpace) {
  FakeGrbl g = booted(fast());
  double t = home(g, 1.0);
  EXPECT_EQ(say(g, "$J=G53 G21 X100 Y-100 F3000\n", t), "error:15\r\n");
  EXPECT_EQ(say(g, "$J=G53 G21 X-801 Y-100 F3000\n", t), "error:15\r\n");
  EXPECT_EQ(say(g, "$J=G53 G21 X-700 Y-100 F3000\n", t), "ok\r\n");
  run(g, t, t + 2.0);
  EXPECT_NEAR(g.x_mm(), -700.0, 1e-9);
  EXPECT_NEAR(g.physical_x_mm(), 100.0, 1e-9);
}

// protocol.c protocol_exec_rt_system: ALARM:1 is critical: "[MSG:Reset to continue]", then no
// reply to anything (not even '?') until a reset; main.c: it then comes up in Alarm.
TEST(GrblFake, HardLimitAlarmIsCriticalUntilReset) {
  FakeGrblParams p = fast();
  p.homing_enabled = false;
  p.soft_limits = false;
  FakeGrbl g = booted(p);
  EXPECT_EQ(say(g, "$J=G91 G21 X500 F3000\n", 1.1), "ok\r\n");  // from 400 mm: past the 800 mm switch
  double t = 1.1;
  std::string out = run(g, t, 3.0);
  EXPECT_EQ(out, "ALARM:1\r\n[MSG:Reset to continue]\r\n");
  EXPECT_EQ(g.state(), "Alarm");
  EXPECT_NEAR(g.physical_x_mm(), 800.0, 1e-9);
  EXPECT_EQ(say(g, "?$X\n$J=G91 X-1 F100\n", 3.1), "") << "the critical loop answers nothing";
  std::string after = say(g, std::string(1, 0x18), 3.2);
  after += say(g, "", 3.3);
  EXPECT_EQ(after, "\r\nGrbl 1.1h ['$' for help]\r\n[MSG:'$H'|'$X' to unlock]\r\n");
  EXPECT_NE(say(g, "?", 3.4).find("|Pn:X"), std::string::npos) << "the x switch is still pressed";
}

// main.c prior_state: after a soft reset GRBL is in Alarm only if it was; motion_control.c
// mc_reset: a reset in motion is ALARM:3 (position kept by the step counter).
TEST(GrblFake, SoftResetAtRestKeepsIdleInMotionGivesAlarm3) {
  FakeGrbl g = booted(fast());
  double t = home(g, 1.0);
  std::string banner = say(g, std::string(1, 0x18), t);
  banner += say(g, "", t + 0.1);
  EXPECT_EQ(banner, "\r\nGrbl 1.1h ['$' for help]\r\n");
  EXPECT_EQ(g.state(), "Idle");
  t += 0.1;
  EXPECT_EQ(say(g, "$J=G53 G21 X-500 Y-500 F600\n", t), "ok\r\n");
  run(g, t, t + 0.05);
  std::string out = say(g, std::string(1, 0x18), t);
  out += say(g, "", t + 0.1);
  EXPECT_EQ(out, "ALARM:3\r\n\r\nGrbl 1.1h ['$' for help]\r\n[MSG:'$H'|'$X' to unlock]\r\n");
  EXPECT_EQ(g.state(), "Alarm");
  EXPECT_LT(g.x_mm(), -2.1);
  EXPECT_GT(g.x_mm(), -500.0);
}

// system.c: a reset during homing is ALARM:6 and $H still answers ok, then the banner.
// limits.c: no Z switch -> ALARM:9 after searching 1.5 x $132, ok, reset banner.
TEST(GrblFake, HomingFailuresAlarm6And9ThenOkThenBanner) {
  FakeGrbl g = booted(fast());
  g.receive("$H\n", 1.0);
  std::string out = say(g, std::string(1, 0x18), 1.001);
  out += say(g, "", 1.1);
  EXPECT_EQ(out, "ALARM:6\r\nok\r\n\r\nGrbl 1.1h ['$' for help]\r\n[MSG:'$H'|'$X' to unlock]\r\n");
  FakeGrblParams p = fast();
  p.z_limit_switch = false;
  FakeGrbl noz = booted(p);
  noz.receive("$H\n", 1.0);
  double t = 1.0;
  const std::string out9 = run(noz, t, 2.0);
  EXPECT_EQ(out9, "ALARM:9\r\nok\r\n\r\nGrbl 1.1h ['$' for help]\r\n[MSG:'$H'|'$X' to unlock]\r\n");
}

// serial.c: 0x85 acts only in Jog; protocol.c: a feed hold in Jog is a jog cancel (decelerating,
// not stopping dead), in Idle it suspends (Hold:0) until '~'.
TEST(GrblFake, JogCancelDeceleratesAndFeedHoldAtRestIsHold) {
  FakeGrblParams p = fast();
  p.time_scale = 1.0;
  FakeGrbl g = booted(p);
  double t = home(g, 1.0);
  t += 0.01;
  EXPECT_EQ(say(g, std::string(1, static_cast<char>(0x85)) + "?", t).rfind("<Idle|", 0), 0u);
  EXPECT_EQ(say(g, "$J=G53 G21 X-400 Y-2 F3000\n", t), "ok\r\n");  // 50 mm/s, 100 mm/s^2
  run(g, t, t + 1.0);                                                // cruising by now
  const std::string r = say(g, "?", t);
  EXPECT_NE(r.find("|FS:3000,0"), std::string::npos) << r;
  const double at_cancel = g.x_mm();
  say(g, "!", t);
  EXPECT_EQ(g.state(), "Jog") << "still decelerating";
  run(g, t, t + 1.0);
  EXPECT_EQ(g.state(), "Idle");
  // 50 mm/s at 100 mm/s^2 stops in 12.5 mm.
  EXPECT_NEAR(at_cancel - g.x_mm(), 12.5, 0.6);
  EXPECT_EQ(say(g, "!", t), "");
  EXPECT_EQ(g.state(), "Hold:0");
  EXPECT_EQ(say(g, "$J=G53 G21 X-10 Y-2 F3000\n", t), "error:8\r\n");
  say(g, "~", t);
  EXPECT_EQ(g.state(), "Idle");
}

// jog.c / doc/markdown/jogging.md: jogs sent while jogging are queued in the planner (Bf shows it,
// only with $10 bit 1, report.c), and a jog cancel flushes the queue.
TEST(GrblFake, JogWhileJoggingIsQueued) {
  FakeGrblParams p = fast();
  p.report_buffer = true;
  FakeGrbl g = booted(p);
  double t = home(g, 1.0);
  EXPECT_EQ(say(g, "$J=G53 G21 X-100 Y-2 F3000\n", t), "ok\r\n");
  EXPECT_EQ(say(g, "$J=G53 G21 X-100 Y-100 F3000\n", t), "ok\r\n");
  EXPECT_EQ(g.queued_jogs(), 1u);
  EXPECT_NE(say(g, "?", t).find("|Bf:13,128|"), std::string::npos);
  run(g, t, t + 1.0);
  EXPECT_NEAR(g.x_mm(), -100.0, 1e-9);
  EXPECT_NEAR(g.y_mm(), -100.0, 1e-9);
  FakeGrbl plain = booted(fast());
  EXPECT_EQ(say(plain, "?", 1.1).find("|Bf:"), std::string::npos) << "no Bf without $10 bit 1";
}

// gcode.c: G90 jog targets are work coordinates (G54 + G92 offsets), G53 ones machine
// coordinates; report.c: WCO is sent on the first report, after a change, and every 10th at rest.
TEST(GrblFake, WorkOffsetMovesG90JogsButNotG53Jogs) {
  FakeGrbl g = booted(fast());
  double t = home(g, 1.0);
  EXPECT_EQ(say(g, "G10 L2 P1 X-300 Y-200\n", t), "ok\r\n");
  EXPECT_NE(say(g, "?", t).find("|WCO:-300.000,-200.000,0.000"), std::string::npos);
  EXPECT_EQ(say(g, "?", t).find("WCO"), std::string::npos);
  EXPECT_EQ(say(g, "$J=G90 G21 X-100 Y-100 F3000\n", t), "ok\r\n");
  run(g, t, t + 2.0);
  EXPECT_NEAR(g.x_mm(), -400.0, 1e-9);
  EXPECT_NEAR(g.y_mm(), -300.0, 1e-9);
  EXPECT_EQ(say(g, "$J=G53 G21 X-100 Y-100 F3000\n", t), "ok\r\n");
  run(g, t, t + 2.0);
  EXPECT_NEAR(g.x_mm(), -100.0, 1e-9);
  EXPECT_EQ(say(g, "G92 X0 Y0\n", t), "ok\r\n");
  EXPECT_NE(say(g, "?", t).find("|WCO:-100.000,-100.000,0.000"), std::string::npos);
  int wco = 0;
  for (int i = 0; i < 20; ++i) wco += say(g, "?", t).find("WCO") != std::string::npos;
  EXPECT_EQ(wco, 2) << "every 10th report at rest";
}

// print.c printFloat_CoordValue / printFloat_RateValue: $13=1 reports inches (4 decimals).
TEST(GrblFake, Setting13ReportsInches) {
  FakeGrbl g = booted(fast());
  double t = home(g, 1.0);
  EXPECT_EQ(say(g, "$13=1\n", t), "ok\r\n");
  EXPECT_NE(say(g, "$$\n", t).find("$13=1\r\n"), std::string::npos);
  EXPECT_EQ(say(g, "$J=G53 G21 X-254 Y-2 F3000\n", t), "ok\r\n");
  run(g, t, t + 2.0);
  EXPECT_EQ(say(g, "?", t).rfind("<Idle|MPos:-10.0000,-0.0787,-0.0787|", 0), 0u);
  // settings.c: $20=1 needs $22=1.
  EXPECT_EQ(say(g, "$22=0\n", t), "ok\r\n");
  EXPECT_EQ(say(g, "$20=1\n", t), "error:10\r\n");
}

// The failure knobs the driver and mission tests use.
TEST(GrblFake, FailureKnobs) {
  FakeGrblParams p = fast();
  p.error_on_jog = 1;
  p.error_code = 15;
  p.alarm_on_jog = 2;
  FakeGrbl g = booted(p);
  double t = home(g, 1.0);
  EXPECT_EQ(say(g, "$J=G53 G21 X-100 Y-2 F3000\n", t), "error:15\r\n");
  EXPECT_EQ(say(g, "$J=G53 G21 X-100 Y-2 F3000\n", t), "ok\r\n");
  const std::string out = run(g, t, t + 2.0);
  EXPECT_EQ(out, "ALARM:1\r\n[MSG:Reset to continue]\r\n");
  EXPECT_LT(g.x_mm(), -10.0);
  EXPECT_GT(g.x_mm(), -90.0);
}
