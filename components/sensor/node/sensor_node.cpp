#include "ipt/sensor/sensor_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <mutex>
#include <thread>

#include "gantryPubSubTypes.h"
#include "ipt/common/event_queue.hpp"
#include "ipt/common/service.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/sensor/measurement_desk.hpp"
#include "ipt/sensor/sensor_config.hpp"
#include "sensingPubSubTypes.h"

namespace ipt::sensor {

namespace {

ipt::msg::MeasurementStatus to_msg(AnswerStatus s) {
  switch (s) {
    case AnswerStatus::kOk: return ipt::msg::MEASUREMENT_OK;
    case AnswerStatus::kUnavailable: return ipt::msg::MEASUREMENT_UNAVAILABLE;
    case AnswerStatus::kRejected: return ipt::msg::MEASUREMENT_REJECTED;
  }
  return ipt::msg::MEASUREMENT_UNAVAILABLE;
}

}  // namespace

int run_sensor_node(const cli::StandardOptions& options, const config::Config& cfg) {
  const std::string vehicle_id = cfg.get_string("vehicle_id");
  const std::string responder_id = cfg.get_string("responder_id");
  const double period_s = 1.0 / cfg.get_double("rate_hz");
  const double throttle_s = cfg.get_double("log_throttle_s");

  std::mutex mutex;
  // The last two GantryStates: while moving, the sim driver's pose is extrapolated to the read time
  // from their velocity, so stream samples do not lag the 10 Hz state by up to 0.1 s.
  struct Stamped {
    double x_m, y_m;
    std::int64_t t_ns;
    bool moving;
  };
  std::optional<Stamped> last_state, prev_state;
  constexpr double kMaxExtrapolation_s = 0.3;
  // Requests are handled on this thread the moment they arrive (the queue wakes it), between
  // samples; the desk is touched by this thread only.
  ipt::EventQueue events;
  std::unique_ptr<SensorDriver> driver = make_driver(cfg, [&]() -> std::optional<GantryPose> {
    std::lock_guard<std::mutex> lock(mutex);
    if (!last_state) return std::nullopt;
    GantryPose p{last_state->x_m, last_state->y_m};
    if (last_state->moving && prev_state && last_state->t_ns > prev_state->t_ns) {
      const double dt = static_cast<double>(last_state->t_ns - prev_state->t_ns) * 1e-9;
      const double ahead = std::min(kMaxExtrapolation_s, static_cast<double>(ipt::time::now_ns() - last_state->t_ns) * 1e-9);
      if (dt < 1.0 && ahead > 0) {
        p.x_m += (last_state->x_m - prev_state->x_m) / dt * ahead;
        p.y_m += (last_state->y_m - prev_state->y_m) / dt * ahead;
      }
    }
    return p;
  });
  MeasurementDesk desk(desk_params(cfg));

  ipt::shutdown::install_handlers();
  ipt::dds::Participant participant(options.profiles_path, options.domain_id, "ipt-sensor", options.qos_set);
  ipt::dds::Writer<ipt::msg::TransmitterSamplePubSubType> samples(
      participant, ipt::dds::topics::kTransmitterSample, ipt::dds::roles::kStreamWriter);
  ipt::dds::Writer<ipt::msg::MeasurementAnswerPubSubType> answers(
      participant, ipt::dds::topics::kMeasurementAnswer, ipt::dds::roles::kCommandWriter);
  auto send = [&](const Answer& a) {
    ipt::msg::MeasurementAnswer m;
    m.responder_id(responder_id);
    m.vehicle_id(a.vehicle_id);
    m.request_id(a.request_id);
    m.kind(ipt::msg::SIGNAL_INPUT_CURRENT);
    m.status(to_msg(a.status));
    m.value(a.value);
    m.stddev(a.stddev);
    m.sample_count(a.sample_count);
    m.pose().x_m(a.pose_x_m);
    m.pose().y_m(a.pose_y_m);
    m.error_text(a.error_text.substr(0, 128));
    if (!answers.write(m)) spdlog::warn("MeasurementAnswer {} write refused by DDS", a.request_id);
    spdlog::debug("answer {} status {} value {:.6f} A n={}", a.request_id, static_cast<int>(a.status), a.value,
                  a.sample_count);
  };

  ipt::dds::Reader<ipt::msg::MeasurementRequestPubSubType> requests(
      participant, ipt::dds::topics::kMeasurementRequest, ipt::dds::roles::kCommandReader,
      [&](const ipt::msg::MeasurementRequest& m, const ipt::dds::SampleContext&) {
        // Other vehicles' requests and the receiver voltage (the bridge's job) are not ours.
        if (m.vehicle_id().to_string() != vehicle_id || m.kind() != ipt::msg::SIGNAL_INPUT_CURRENT) return;
        Request r;
        r.vehicle_id = vehicle_id;
        r.request_id = m.request_id();
        r.window_s = m.window_s();
        r.pose_x_m = m.pose().x_m();
        r.pose_y_m = m.pose().y_m();
        const std::int64_t arrived_ns = ipt::time::now_ns();
        events.post([&, r, arrived_ns] {
          for (const Answer& a : desk.on_request(r, arrived_ns)) send(a);
        });
      });
  ipt::dds::Reader<ipt::msg::GantryStatePubSubType> gantry(
      participant, ipt::dds::topics::kGantryState, ipt::dds::roles::kStateReader,
      [&](const ipt::msg::GantryState& m, const ipt::dds::SampleContext&) {
        if (m.vehicle_id().to_string() != vehicle_id) return;
        std::lock_guard<std::mutex> lock(mutex);
        prev_state = last_state;
        last_state = Stamped{m.pose().x_m(), m.pose().y_m(), m.meta().source_time_ns(),
                             m.phase() == ipt::msg::GANTRY_MOVING && m.speed_m_s() > 0};
      });


  spdlog::info("ipt-sensor: vehicle {} driver {} at {} Hz, domain {}", vehicle_id, driver->name(),
               1.0 / period_s, options.domain_id);
  double last_error_log_s = -1e9;
  std::uint64_t suppressed = 0;
  bool failing = false;
  auto next = std::chrono::steady_clock::now();
  ipt::service::Watchdog watchdog;
  ipt::service::notify_ready(std::string("driver ") + driver->name());
  while (!ipt::shutdown::requested()) {
    watchdog.kick();
    if (std::chrono::steady_clock::now() >= next) {
      const std::int64_t now_ns = ipt::time::now_ns();
      const Reading r = driver->read(now_ns);
      if (r.ok) {
        if (failing) spdlog::info("sensor reading again after {} failed reads", suppressed);
        failing = false;
        suppressed = 0;
        ipt::msg::TransmitterSample s;
        s.vehicle_id(vehicle_id);
        s.input_current_a(r.input_current_a);
        s.input_voltage_v(r.input_voltage_v);
        s.input_power_w(r.input_current_a * r.input_voltage_v);
        s.inverter_state(ipt::msg::INVERTER_ON);
        s.driver(driver->name());
        samples.write(s, r.time_ns);
        desk.on_sample(r.input_current_a, r.time_ns);
      } else {
        desk.on_failure(r.error);
        failing = true;
        const double now_s = ipt::time::monotonic_s();
        if (now_s - last_error_log_s >= throttle_s) {
          spdlog::warn("sensor read failed: {}{}", r.error,
                       suppressed ? fmt::format(" ({} similar suppressed)", suppressed) : "");
          last_error_log_s = now_s;
          suppressed = 0;
        } else {
          ++suppressed;
        }
      }
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(period_s));
      const auto now = std::chrono::steady_clock::now();
      if (next < now) next = now;  // overrun: do not try to catch up with a burst
    }
    const std::int64_t now_ns = ipt::time::now_ns();
    for (const Answer& a : desk.poll(now_ns)) send(a);
    // Sleep until the next sample or the earliest window's end, whichever is first; a request
    // wakes the queue at once. At most 100 ms, so a shutdown is noticed.
    auto wait = std::min<std::chrono::steady_clock::duration>(next - std::chrono::steady_clock::now(),
                                                             std::chrono::milliseconds(100));
    if (const auto end_ns = desk.next_deadline_ns()) {
      wait = std::min<std::chrono::steady_clock::duration>(wait, std::chrono::nanoseconds(std::max<std::int64_t>(0, *end_ns - now_ns)));
    }
    events.run_for(std::max<std::chrono::steady_clock::duration>(wait, std::chrono::steady_clock::duration::zero()));
  }
  ipt::service::notify_stopping();
  spdlog::info("ipt-sensor: shutting down");
  return 0;
}

}  // namespace ipt::sensor
