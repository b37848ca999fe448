#include "ipt/actuator/actuator_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <deque>

#include "gantryPubSubTypes.h"
#include "ipt/actuator/actuator_config.hpp"
#include "ipt/actuator/gantry_controller.hpp"
#include "ipt/common/event_queue.hpp"
#include "ipt/common/service.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/dds/gantry_msg.hpp"

namespace ipt::actuator {

namespace {

Command from_msg(const ipt::msg::GantryCommand& m) {
  Command c;
  c.id = m.command_id();
  c.kind = ipt::dds::from_msg(m.kind());
  c.x_m = m.target().x_m();
  c.y_m = m.target().y_m();
  c.speed_m_s = m.speed_m_s();
  for (const ipt::msg::PlanarPose& v : m.via()) c.via.push_back({v.x_m(), v.y_m()});
  return c;
}

}  // namespace

int run_actuator_node(const cli::StandardOptions& options, const config::Config& cfg) {
  using namespace std::chrono_literals;
  const std::string vehicle_id = cfg.get_string("vehicle_id");
  const ControllerParams cp = controller_params(cfg);
  std::unique_ptr<GantryDriver> driver = make_driver(cfg);
  GantryController controller(*driver, cp);
  const double moving_period_s = 1.0 / cfg.get_double("publish.moving_rate_hz");
  const double rest_period_s = 1.0 / cfg.get_double("publish.heartbeat_rate_hz");

  ipt::shutdown::install_handlers();
  ipt::dds::Participant participant(options.profiles_path, options.domain_id, "ipt-actuator", options.qos_set);
  ipt::dds::Writer<ipt::msg::GantryStatePubSubType> writer(participant, ipt::dds::topics::kGantryState,
                                                            ipt::dds::roles::kStateWriter);
  // Commands are handed to this thread, which wakes the moment one arrives (no polling); the
  // controller and the driver are touched by this thread only.
  ipt::EventQueue events;
  std::deque<Command> inbox;  // filled by the queue's handlers, on this thread
  ipt::dds::Reader<ipt::msg::GantryCommandPubSubType> reader(
      participant, ipt::dds::topics::kGantryCommand, ipt::dds::roles::kCommandReader,
      [&](const ipt::msg::GantryCommand& m, const ipt::dds::SampleContext&) {
        if (m.vehicle_id().to_string() != vehicle_id) return;
        events.post([&inbox, c = from_msg(m)] { inbox.push_back(c); });
      });

  auto publish = [&](const GantryStatus& s) {
    ipt::msg::GantryState m;
    m.vehicle_id(vehicle_id);
    m.phase(ipt::dds::to_msg(s.phase));
    m.pose().x_m(s.x_m);
    m.pose().y_m(s.y_m);
    m.speed_m_s(s.speed_m_s);
    m.command_id(s.command_id);
    m.command_result(ipt::dds::to_msg(s.result));
    m.workspace_max().x_m(cp.workspace_x_m);
    m.workspace_max().y_m(cp.workspace_y_m);
    m.fault_code(s.fault_code);
    m.fault_text(s.fault_text.substr(0, 128));
    m.driver(driver->name());
    m.ready(s.ready);
    if (!writer.write(m)) spdlog::warn("GantryState write refused by DDS");
  };

  spdlog::info("ipt-actuator: vehicle {} driver {} workspace {} x {} m, domain {}", vehicle_id,
               driver->name(), cp.workspace_x_m, cp.workspace_y_m, options.domain_id);
  controller.start(ipt::time::monotonic_s());
  publish(controller.status());
  double last_publish_s = ipt::time::monotonic_s();
  Phase last_phase = controller.status().phase;
  bool was_silent = false;
  ipt::service::Watchdog watchdog;
  ipt::service::notify_ready(std::string("driver ") + driver->name());
  while (!ipt::shutdown::requested()) {
    watchdog.kick();
    const double now = ipt::time::monotonic_s();
    std::deque<Command> batch;
    batch.swap(inbox);
    bool dirty = false;
    const bool silent = !controller.responsive();
    if (silent && !was_silent) spdlog::warn("ipt-actuator: going silent (sim failure knob silent_after_s)");
    was_silent = silent;
    for (const Command& c : batch) {
      if (silent) continue;
      const bool dup = controller.is_duplicate(c.id);
      dirty |= controller.handle(c, now);
      if (!dup) {
        spdlog::info("command {} -> {} {} {}", c.id, gantry::to_string(controller.status().phase),
                     gantry::to_string(controller.status().result), controller.status().fault_text);
      }
    }
    dirty |= controller.update(now);
    const GantryStatus& s = controller.status();
    if (s.phase != last_phase) {
      spdlog::info("gantry {} at ({:.4f}, {:.4f}) m {}", gantry::to_string(s.phase), s.x_m, s.y_m, s.fault_text);
      last_phase = s.phase;
    }
    const bool in_motion = s.phase == Phase::kMoving || s.phase == Phase::kHoming;
    const double period = in_motion ? moving_period_s : rest_period_s;
    if (!silent && (dirty || now - last_publish_s >= period)) {
      publish(s);
      last_publish_s = now;
    }
    events.run_for(10ms);  // the driver's tick (sim kinematics, GRBL serial); a command wakes it at once
  }
  ipt::service::notify_stopping();
  spdlog::info("ipt-actuator: shutting down");
  return 0;
}

}  // namespace ipt::actuator
