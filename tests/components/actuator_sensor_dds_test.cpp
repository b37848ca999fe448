// ipt-actuator, ipt-sensor, ipt-fake-grbl and ipt-sysfs-feeder as separate processes over DDS,
// driven by this test's own participant: a move completes, an out-of-workspace move is REFUSED,
// a measurement request is answered with its request_id and a duplicate is harmless; the same
// with the grbl driver on a pty and the hwmon driver on a fed sysfs tree (config change only).
// Each test uses its own domain id (41..47).
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <optional>

#include "gantryPubSubTypes.h"
#include "ipt/dds/dds.hpp"
#include "process_util.hpp"
#include "sensingPubSubTypes.h"

using namespace ipt::msg;
using ipt::test::Child;
using ipt::test::TempDir;
using ipt::test::wait_until;

namespace {

const std::string kBin = IPT_BIN_DIR;
const std::string kProfiles = IPT_PROFILES;

std::vector<std::string> args(const std::string& exe, int domain, std::vector<std::string> extra) {
  std::vector<std::string> a = {kBin + "/" + exe, "--domain", std::to_string(domain), "--profiles", kProfiles};
  for (auto& e : extra) a.push_back(std::move(e));
  return a;
}

// The test's side of the bus: commands and requests out, states, answers and samples in.
struct Bus {
  ipt::dds::Participant participant;
  ipt::dds::Writer<GantryCommandPubSubType> commands;
  ipt::dds::Writer<MeasurementRequestPubSubType> requests;
  std::mutex m;
  std::optional<GantryState> state;
  std::vector<GantryState> states;
  std::vector<MeasurementAnswer> answers;
  std::map<std::string, int> samples_by_driver;
  ipt::dds::Reader<GantryStatePubSubType> state_reader;
  ipt::dds::Reader<MeasurementAnswerPubSubType> answer_reader;
  ipt::dds::Reader<TransmitterSamplePubSubType> sample_reader;

  explicit Bus(int domain)
      : participant(kProfiles, domain, "test-bus"),
        commands(participant, ipt::dds::topics::kGantryCommand, ipt::dds::roles::kCommandWriter),
        requests(participant, ipt::dds::topics::kMeasurementRequest, ipt::dds::roles::kCommandWriter),
        state_reader(participant, ipt::dds::topics::kGantryState, ipt::dds::roles::kStateReader,
                     [this](const GantryState& s, const ipt::dds::SampleContext&) {
                       std::lock_guard<std::mutex> l(m);
                       state = s;
                       states.push_back(s);
                     }),
        answer_reader(participant, ipt::dds::topics::kMeasurementAnswer, ipt::dds::roles::kCommandReader,
                      [this](const MeasurementAnswer& a, const ipt::dds::SampleContext&) {
                        std::lock_guard<std::mutex> l(m);
                        answers.push_back(a);
                      }),
        sample_reader(participant, ipt::dds::topics::kTransmitterSample, ipt::dds::roles::kStreamReader,
                      [this](const TransmitterSample& s, const ipt::dds::SampleContext&) {
                        std::lock_guard<std::mutex> l(m);
                        ++samples_by_driver[s.driver().to_string()];
                      }) {}

  std::optional<GantryState> last() {
    std::lock_guard<std::mutex> l(m);
    return state;
  }
  bool wait_state(const std::function<bool(const GantryState&)>& pred, double timeout_s) {
    return wait_until([&] {
      auto s = last();
      return s && pred(*s);
    }, timeout_s);
  }
  void move(std::uint64_t id, double x, double y, GantryCommandKind kind = GANTRY_MOVE_TO) {
    GantryCommand c;
    c.vehicle_id("vehicle-1");
    c.command_id(id);
    c.kind(kind);
    c.target().x_m(x);
    c.target().y_m(y);
    c.speed_m_s(0.0);
    c.issuer("test");
    commands.write(c);
  }
  void request(std::uint64_t id, double window_s = 0.3) {
    MeasurementRequest r;
    r.vehicle_id("vehicle-1");
    r.request_id(id);
    r.kind(SIGNAL_INPUT_CURRENT);
    r.window_s(window_s);
    auto s = last();
    if (s) {
      r.pose(s->pose());
      r.gantry_command_id(s->command_id());
    }
    requests.write(r);
  }
  std::vector<MeasurementAnswer> answers_for(std::uint64_t id) {
    std::lock_guard<std::mutex> l(m);
    std::vector<MeasurementAnswer> out;
    for (const auto& a : answers) {
      if (a.request_id() == id) out.push_back(a);
    }
    return out;
  }
  int samples(const std::string& driver) {
    std::lock_guard<std::mutex> l(m);
    return samples_by_driver[driver];
  }
};

std::string describe(const std::optional<GantryState>& s) {
  if (!s) return "no GantryState received";
  return "phase " + std::to_string(s->phase()) + " cmd " + std::to_string(s->command_id()) + " result " +
         std::to_string(s->command_result()) + " pose (" + std::to_string(s->pose().x_m()) + ", " +
         std::to_string(s->pose().y_m()) + ") driver " + s->driver().to_string() + " fault '" +
         s->fault_text().to_string() + "'";
}

// The common scenario: move, refused move, duplicate command, measurement + duplicate request.
void exercise_move_and_refusal(Bus& bus, Child& actuator, const std::string& driver) {
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.phase() == GANTRY_SETTLED; }, 15.0))
      << describe(bus.last()) << "\nactuator log:\n" << actuator.log();
  EXPECT_EQ(bus.last()->driver().to_string(), driver);
  ASSERT_TRUE(wait_until([&] { return bus.commands.matched() > 0; }, 10.0));
  bus.move(1, 0.5, 0.3);
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) {
    return s.command_id() == 1 && s.command_result() == COMMAND_COMPLETED && s.phase() == GANTRY_SETTLED;
  }, 20.0)) << describe(bus.last()) << "\nactuator log:\n" << actuator.log();
  EXPECT_NEAR(bus.last()->pose().x_m(), 0.5, 1e-3);
  EXPECT_NEAR(bus.last()->pose().y_m(), 0.3, 1e-3);
  {
    // Moving states were published on the way (>= 5 Hz while moving).
    std::lock_guard<std::mutex> l(bus.m);
    int moving = 0;
    for (const auto& s : bus.states) moving += s.phase() == GANTRY_MOVING ? 1 : 0;
    EXPECT_GE(moving, 2);
  }
  bus.move(2, 0.95, 0.3);
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.command_id() == 2; }, 5.0)) << describe(bus.last());
  EXPECT_EQ(bus.last()->command_result(), COMMAND_REFUSED) << describe(bus.last());
  EXPECT_NE(bus.last()->fault_text().to_string().find("outside workspace"), std::string::npos) << describe(bus.last());
  // A duplicate of command 1 (a retry) is ignored: no motion, state re-published.
  const std::size_t before = [&] { std::lock_guard<std::mutex> l(bus.m); return bus.states.size(); }();
  bus.move(1, 0.1, 0.1);
  ASSERT_TRUE(wait_until([&] { std::lock_guard<std::mutex> l(bus.m); return bus.states.size() > before; }, 3.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_NEAR(bus.last()->pose().x_m(), 0.5, 1e-3) << describe(bus.last());
  EXPECT_EQ(bus.last()->command_id(), 2u);
}

}  // namespace

TEST(ComponentsDds, SimActuatorAndSimSensor) {
  TempDir dir;
  Bus bus(41);
  Child actuator(args("ipt-actuator", 41, {"--driver", "sim", "--set", "sim.speed_up=20", "--set", "motion.settle_dwell_s=0.1"}),
                 dir / "actuator.log");
  Child sensor(args("ipt-sensor", 41, {"--driver", "sim"}), dir / "sensor.log");
  exercise_move_and_refusal(bus, actuator, "sim");
  ASSERT_TRUE(wait_until([&] { return bus.samples("sim") > 5; }, 10.0)) << sensor.log();
  ASSERT_TRUE(wait_until([&] { return bus.requests.matched() > 0; }, 10.0));
  bus.request(100);
  ASSERT_TRUE(wait_until([&] { return !bus.answers_for(100).empty(); }, 5.0)) << sensor.log();
  const MeasurementAnswer a = bus.answers_for(100).front();
  EXPECT_EQ(a.status(), MEASUREMENT_OK) << a.error_text().to_string();
  EXPECT_EQ(a.vehicle_id().to_string(), "vehicle-1");
  EXPECT_GE(a.sample_count(), 3u);
  EXPECT_GT(a.value(), 0.0);
  EXPECT_NEAR(a.pose().x_m(), 0.5, 1e-3);
  // Duplicate request: answered again, same reading, no new measurement.
  bus.request(100);
  ASSERT_TRUE(wait_until([&] { return bus.answers_for(100).size() >= 2; }, 5.0));
  EXPECT_DOUBLE_EQ(bus.answers_for(100)[1].value(), a.value());
  EXPECT_EQ(bus.answers_for(100)[1].sample_count(), a.sample_count());
  EXPECT_TRUE(actuator.running());
  EXPECT_TRUE(sensor.running());
}

TEST(ComponentsDds, GrblActuatorOnFakeGrblPty) {
  TempDir dir;
  Bus bus(42);
  Child fake({kBin + "/ipt-fake-grbl", "--link", dir / "grbl", "--set", "time_scale=20"}, dir / "fake.log");
  ASSERT_TRUE(wait_until([&] { return std::filesystem::exists(dir / "grbl"); }, 5.0)) << fake.log();
  Child actuator(args("ipt-actuator", 42, {"--driver", "grbl", "--set", "grbl.port=" + (dir / "grbl"),
                                            "--set", "motion.settle_dwell_s=0.1"}),
                 dir / "actuator.log");
  exercise_move_and_refusal(bus, actuator, "grbl");
  EXPECT_TRUE(fake.running());
}

TEST(ComponentsDds, GrblAlarmBecomesFaultState) {
  TempDir dir;
  Bus bus(43);
  Child fake({kBin + "/ipt-fake-grbl", "--link", dir / "grbl", "--set", "time_scale=20", "--set", "faults.alarm_on_jog=1"},
             dir / "fake.log");
  ASSERT_TRUE(wait_until([&] { return std::filesystem::exists(dir / "grbl"); }, 5.0)) << fake.log();
  Child actuator(args("ipt-actuator", 43, {"--driver", "grbl", "--set", "grbl.port=" + (dir / "grbl")}), dir / "actuator.log");
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.phase() == GANTRY_SETTLED; }, 15.0)) << actuator.log();
  ASSERT_TRUE(wait_until([&] { return bus.commands.matched() > 0; }, 10.0));
  bus.move(1, 0.7, 0.7);
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.phase() == GANTRY_FAULT; }, 15.0))
      << describe(bus.last()) << actuator.log();
  EXPECT_EQ(bus.last()->command_result(), COMMAND_FAILED);
  EXPECT_EQ(bus.last()->fault_code(), 1);
  EXPECT_NE(bus.last()->fault_text().to_string().find("ALARM:1"), std::string::npos) << describe(bus.last());
}

TEST(ComponentsDds, HwmonSensorOnFedSysfsMatchesSimSensor) {
  TempDir dir;
  Bus bus(44);
  Child actuator(args("ipt-actuator", 44, {"--set", "sim.speed_up=20", "--set", "motion.settle_dwell_s=0.1"}), dir / "actuator.log");
  Child feeder(args("ipt-sysfs-feeder", 44, {"--set", "root=" + (dir / "hwmon")}), dir / "feeder.log");
  // The same executable, swapped by configuration only.
  Child hwmon(args("ipt-sensor", 44, {"--driver", "hwmon", "--set", "hwmon.root=" + (dir / "hwmon"), "--set",
                                      "responder_id=sensor-hwmon"}),
              dir / "sensor-hwmon.log");
  Child sim(args("ipt-sensor", 44, {"--driver", "sim", "--set", "responder_id=sensor-sim"}), dir / "sensor-sim.log");
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.phase() == GANTRY_SETTLED; }, 15.0)) << actuator.log();
  ASSERT_TRUE(wait_until([&] { return bus.commands.matched() > 0; }, 10.0));
  bus.move(1, 0.52, 0.31);
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.command_id() == 1 && s.phase() == GANTRY_SETTLED; }, 20.0))
      << describe(bus.last());
  ASSERT_TRUE(wait_until([&] { return bus.samples("hwmon") > 5 && bus.samples("sim") > 5; }, 10.0))
      << hwmon.log() << feeder.log();
  ASSERT_TRUE(wait_until([&] { return bus.requests.matched() >= 2; }, 10.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // feeder has written the new pose
  bus.request(7, 0.5);
  ASSERT_TRUE(wait_until([&] { return bus.answers_for(7).size() >= 2; }, 5.0)) << hwmon.log();
  std::map<std::string, MeasurementAnswer> by;
  for (const auto& a : bus.answers_for(7)) by[a.responder_id().to_string()] = a;
  ASSERT_EQ(by.count("sensor-hwmon"), 1u);
  ASSERT_EQ(by.count("sensor-sim"), 1u);
  const auto& h = by["sensor-hwmon"];
  const auto& s = by["sensor-sim"];
  EXPECT_EQ(h.status(), MEASUREMENT_OK) << h.error_text().to_string();
  EXPECT_EQ(s.status(), MEASUREMENT_OK) << s.error_text().to_string();
  // Same plant, same pose: equal within the 1 mA sysfs resolution and the plant's noise.
  EXPECT_NEAR(h.value(), s.value(), 0.002 + 3.0 * (h.stddev() + s.stddev())) << "hwmon " << h.value() << " sim " << s.value();
  EXPECT_GT(h.value(), 0.0);
}

TEST(ComponentsDds, HwmonGarbageGivesUnavailableNotACrash) {
  TempDir dir;
  Bus bus(45);
  std::filesystem::create_directories(dir / "hwmon/hwmon0");
  ipt::test::write_file(dir / "hwmon/hwmon0/name", "ina226\n");
  ipt::test::write_file(dir / "hwmon/hwmon0/curr1_input", "garbage\n");
  ipt::test::write_file(dir / "hwmon/hwmon0/in1_input", "40000\n");
  Child sensor(args("ipt-sensor", 45, {"--driver", "hwmon", "--set", "hwmon.root=" + (dir / "hwmon")}), dir / "sensor.log");
  ASSERT_TRUE(wait_until([&] { return bus.requests.matched() > 0; }, 10.0)) << sensor.log();
  bus.request(1, 0.3);
  ASSERT_TRUE(wait_until([&] { return !bus.answers_for(1).empty(); }, 5.0)) << sensor.log();
  const auto a = bus.answers_for(1).front();
  EXPECT_EQ(a.status(), MEASUREMENT_UNAVAILABLE);
  EXPECT_NE(a.error_text().to_string().find("curr1_input"), std::string::npos) << a.error_text().to_string();
  EXPECT_EQ(bus.samples("hwmon"), 0);
  // The data becomes good: samples flow and a new request is answered OK.
  ipt::test::write_file(dir / "hwmon/hwmon0/curr1_input", "321\n");
  ASSERT_TRUE(wait_until([&] { return bus.samples("hwmon") > 3; }, 5.0)) << sensor.log();
  bus.request(2, 0.3);
  ASSERT_TRUE(wait_until([&] { return !bus.answers_for(2).empty(); }, 5.0));
  EXPECT_EQ(bus.answers_for(2).front().status(), MEASUREMENT_OK);
  EXPECT_NEAR(bus.answers_for(2).front().value(), 0.321, 1e-9);
  EXPECT_TRUE(sensor.running());
  // The repeated error was throttled, not logged at 20 Hz.
  const std::string log = sensor.log();
  int lines = 0;
  for (std::size_t p = log.find("sensor read failed"); p != std::string::npos; p = log.find("sensor read failed", p + 1)) ++lines;
  EXPECT_LE(lines, 2) << log;
}

TEST(ComponentsDds, SilentKnobsStopStateHeartbeatAndSamples) {
  TempDir dir;
  Bus bus(46);
  Child actuator(args("ipt-actuator", 46, {"--set", "sim.failure.silent_after_s=6"}), dir / "actuator.log");
  Child sensor(args("ipt-sensor", 46, {"--set", "sim.silent_after_s=6"}), dir / "sensor.log");
  auto count_states = [&] { std::lock_guard<std::mutex> l(bus.m); return bus.states.size(); };
  ASSERT_TRUE(wait_until([&] { return count_states() >= 2; }, 10.0)) << actuator.log();
  // At rest the actuator still heartbeats (>= 1 Hz) so that silence is detectable.
  const std::size_t s0 = count_states();
  std::this_thread::sleep_for(std::chrono::milliseconds(2200));
  EXPECT_GE(count_states(), s0 + 2) << "no 1 Hz heartbeat at rest";
  ASSERT_TRUE(wait_until([&] { return bus.samples("sim") > 3; }, 5.0)) << sensor.log();
  // Wait (bounded) until both went quiet: nothing new for 1.5 s.
  std::size_t seen = count_states();
  int seen_samples = bus.samples("sim");
  auto quiet_since = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_until([&] {
    if (count_states() != seen || bus.samples("sim") != seen_samples) {
      seen = count_states();
      seen_samples = bus.samples("sim");
      quiet_since = std::chrono::steady_clock::now();
    }
    return std::chrono::steady_clock::now() - quiet_since > std::chrono::milliseconds(1500);
  }, 15.0, 50)) << "never went silent";
  const std::size_t s1 = count_states();
  const int n1 = bus.samples("sim");
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  EXPECT_EQ(count_states(), s1) << "GantryState still published after silent_after_s";
  EXPECT_EQ(bus.samples("sim"), n1) << "TransmitterSample still published after silent_after_s";
  ASSERT_TRUE(wait_until([&] { return bus.requests.matched() > 0; }, 5.0));
  bus.request(3, 0.3);
  ASSERT_TRUE(wait_until([&] { return !bus.answers_for(3).empty(); }, 5.0)) << sensor.log();
  EXPECT_EQ(bus.answers_for(3).front().status(), MEASUREMENT_UNAVAILABLE);
  EXPECT_NE(bus.answers_for(3).front().error_text().to_string().find("silent"), std::string::npos)
      << bus.answers_for(3).front().error_text().to_string();
  EXPECT_TRUE(actuator.running());
  EXPECT_TRUE(sensor.running());
}

TEST(ComponentsDds, RestartedActuatorIsSeenAgain) {
  TempDir dir;
  Bus bus(47);
  const auto argv = args("ipt-actuator", 47, {"--set", "sim.speed_up=20", "--set", "motion.settle_dwell_s=0.1"});
  {
    Child first(argv, dir / "actuator1.log");
    ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.phase() == GANTRY_SETTLED; }, 15.0)) << first.log();
    ASSERT_TRUE(wait_until([&] { return bus.commands.matched() > 0; }, 10.0));
    bus.move(1, 0.5, 0.5);
    ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.command_id() == 1 && s.command_result() == COMMAND_COMPLETED; }, 15.0))
        << describe(bus.last());
    EXPECT_EQ(first.stop(), 0) << "actuator did not exit cleanly on SIGTERM";
  }
  {
    std::lock_guard<std::mutex> l(bus.m);
    bus.state.reset();
  }
  Child second(argv, dir / "actuator2.log");
  // A new process: its state reappears (sequence restarts) and it takes commands again.
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.phase() == GANTRY_SETTLED; }, 15.0)) << second.log();
  ASSERT_TRUE(wait_until([&] { return bus.commands.matched() > 0; }, 10.0));
  bus.move(2, 0.3, 0.6);
  ASSERT_TRUE(bus.wait_state([](const GantryState& s) { return s.command_id() == 2 && s.command_result() == COMMAND_COMPLETED; }, 15.0))
      << describe(bus.last()) << second.log();
}
