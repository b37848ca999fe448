// The measurement protocol (MeasurementDesk) and the sim sensor's failure knobs, with a simple
// signal source standing in for the plant.
#include <gtest/gtest.h>

#include <cmath>

#include "ipt/sensor/measurement_desk.hpp"
#include "ipt/sensor/sim_sensor.hpp"

using namespace ipt::sensor;

namespace {

constexpr std::int64_t kS = 1000000000;

struct ConeSource : SignalSource {
  // I_in falls with distance from a receiver at (0.5, 0.3).
  double input_current_a(double x, double y, std::mt19937_64&) const override {
    return 0.6 / (1.0 + 50.0 * (std::pow(x - 0.5, 2) + std::pow(y - 0.3, 2)));
  }
  double input_voltage_v() const override { return 40.0; }
};

Request req(std::uint64_t id, double window_s = 0.5) {
  Request r;
  r.vehicle_id = "vehicle-1";
  r.request_id = id;
  r.window_s = window_s;
  r.pose_x_m = 0.1;
  r.pose_y_m = 0.2;
  return r;
}

}  // namespace

TEST(SensorMeasurement, UsesOnlySamplesAfterTheRequest) {
  MeasurementDesk desk(DeskParams{});
  desk.on_sample(100.0, 1 * kS);  // taken during the move: must not count
  EXPECT_TRUE(desk.on_request(req(1), 2 * kS).empty());
  desk.on_sample(1.0, 2 * kS + kS / 10);
  desk.on_sample(3.0, 2 * kS + kS / 5);
  EXPECT_TRUE(desk.poll(2 * kS + kS / 4).empty());  // window still open
  const auto out = desk.poll(3 * kS);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].request_id, 1u);
  EXPECT_EQ(out[0].status, AnswerStatus::kOk);
  EXPECT_DOUBLE_EQ(out[0].value, 2.0);
  EXPECT_NEAR(out[0].stddev, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(out[0].sample_count, 2u);
  EXPECT_DOUBLE_EQ(out[0].pose_x_m, 0.1);
}

TEST(SensorMeasurement, DuplicatesAreHarmless) {
  MeasurementDesk desk(DeskParams{});
  desk.on_request(req(5), 0);
  EXPECT_TRUE(desk.on_request(req(5), kS / 10).empty());  // duplicate while collecting: absorbed
  EXPECT_EQ(desk.pending(), 1u);
  desk.on_sample(0.25, kS / 5);
  desk.on_sample(0.35, kS / 4);
  const auto first = desk.poll(kS);
  ASSERT_EQ(first.size(), 1u);
  const auto again = desk.on_request(req(5), 2 * kS);  // retry after a lost answer: same answer
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].request_id, 5u);
  EXPECT_DOUBLE_EQ(again[0].value, first[0].value);
  EXPECT_EQ(desk.pending(), 0u);
}

TEST(SensorMeasurement, NoFreshDataIsUnavailableWithTheReason) {
  MeasurementDesk desk(DeskParams{});
  desk.on_failure("sim sensor silent");
  desk.on_request(req(9), 0);
  const auto out = desk.poll(kS);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].status, AnswerStatus::kUnavailable);
  EXPECT_NE(out[0].error_text.find("sim sensor silent"), std::string::npos) << out[0].error_text;
  // Not cached: a retry measures again and succeeds once samples flow.
  EXPECT_TRUE(desk.on_request(req(9), 2 * kS).empty());
  desk.on_sample(1.0, 2 * kS + 1);
  desk.on_sample(1.0, 2 * kS + 2);
  const auto retry = desk.poll(3 * kS);
  ASSERT_EQ(retry.size(), 1u);
  EXPECT_EQ(retry[0].status, AnswerStatus::kOk);
}

TEST(SensorMeasurement, BadWindowIsRejected) {
  MeasurementDesk desk(DeskParams{});
  for (double w : {0.0, -1.0, 11.0}) {
    const auto out = desk.on_request(req(static_cast<std::uint64_t>(100 + w), w), 0);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].status, AnswerStatus::kRejected);
  }
}

TEST(SimSensor, ReadsTheSourceAtTheGantryPose) {
  auto source = std::make_shared<ConeSource>();
  std::optional<GantryPose> pose;
  SimSensor s(source, [&] { return pose; }, SimSensorParams{});
  EXPECT_FALSE(s.read(kS).ok);  // no pose yet
  pose = GantryPose{0.5, 0.3};
  Reading r = s.read(2 * kS);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.input_current_a, 0.6, 1e-12);
  EXPECT_DOUBLE_EQ(r.input_voltage_v, 40.0);
  pose = GantryPose{0.1, 0.1};
  EXPECT_LT(s.read(3 * kS).input_current_a, 0.1);
}

TEST(SimSensor, FailureKnobs) {
  auto source = std::make_shared<ConeSource>();
  std::optional<GantryPose> pose = GantryPose{0.5, 0.3};
  auto get = [&] { return pose; };
  {
    SimSensorParams p;
    p.offset_a = 0.05;
    SimSensor s(source, get, p);
    EXPECT_NEAR(s.read(kS).input_current_a, 0.65, 1e-12);
  }
  {
    SimSensorParams p;
    p.silent_after_s = 1.0;
    SimSensor s(source, get, p);
    EXPECT_TRUE(s.read(kS).ok);
    EXPECT_TRUE(s.read(kS + kS / 2).ok);
    const Reading r = s.read(3 * kS);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("silent"), std::string::npos) << r.error;
  }
  {
    SimSensorParams p;
    p.stuck_after_s = 0.0;
    SimSensor s(source, get, p);
    const double first = s.read(kS).input_current_a;
    pose = GantryPose{0.1, 0.1};
    EXPECT_DOUBLE_EQ(s.read(2 * kS).input_current_a, first);
    pose = GantryPose{0.5, 0.3};
  }
  {
    SimSensorParams p;
    p.dropout_probability = 0.3;
    p.seed = 7;
    auto count = [&](std::uint64_t seed) {
      SimSensorParams q = p;
      q.seed = seed;
      SimSensor s(source, get, q);
      int dropped = 0;
      for (int i = 0; i < 1000; ++i) dropped += s.read(kS + i).ok ? 0 : 1;
      return dropped;
    };
    const int d = count(7);
    EXPECT_EQ(d, count(7)) << "same seed, different result";
    EXPECT_NEAR(d, 300, 60);
  }
  {
    SimSensorParams p;
    p.noise_a = 0.01;
    p.seed = 3;
    SimSensor a(source, get, p), b(source, get, p);
    double sum = 0, sum2 = 0;
    for (int i = 0; i < 2000; ++i) {
      const double va = a.read(kS + i).input_current_a;
      EXPECT_DOUBLE_EQ(va, b.read(kS + i).input_current_a);
      sum += va - 0.6;
      sum2 += (va - 0.6) * (va - 0.6);
    }
    const double sd = std::sqrt(sum2 / 2000 - std::pow(sum / 2000, 2));
    EXPECT_NEAR(sd, 0.01, 0.001);
  }
}
