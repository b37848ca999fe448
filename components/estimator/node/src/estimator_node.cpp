#include "ipt/estimator_node/estimator_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "alignmentPubSubTypes.h"
#include "gantryPubSubTypes.h"
#include "ipt/common/event_queue.hpp"
#include "ipt/common/service.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/dds/gantry_msg.hpp"
#include "ipt/dds/sensing_msg.hpp"
#include "ipt/estimator_node/alignment_loop.hpp"
#include "ipt/estimator_node/node_config.hpp"
#include "sensingPubSubTypes.h"

namespace ipt::estimator::node {

namespace msg = ipt::msg;
namespace dds = ipt::dds;
using namespace std::chrono_literals;

namespace {

msg::AlignmentRunState to_msg(LoopState s) {
  switch (s) {
    case LoopState::kIdle: return msg::ALIGNMENT_IDLE;
    case LoopState::kConverged: return msg::ALIGNMENT_CONVERGED;
    case LoopState::kFailed: return msg::ALIGNMENT_FAILED;
    case LoopState::kCancelled: return msg::ALIGNMENT_CANCELLED;
    default: return msg::ALIGNMENT_RUNNING;
  }
}

class DdsOutbox : public Outbox {
 public:
  DdsOutbox(dds::Participant& p, std::string vehicle_id)
      : vehicle_id_(std::move(vehicle_id)),
        gantry_(p, dds::topics::kGantryCommand, dds::roles::kCommandWriter),
        request_(p, dds::topics::kMeasurementRequest, dds::roles::kCommandWriter),
        estimate_(p, dds::topics::kAlignmentEstimate, dds::roles::kStateWriter),
        cloud_(p, dds::topics::kParticleCloud, dds::roles::kStreamWriter) {}

  void gantry_command(std::uint64_t id, GantryCommandKind kind, const Pose2& target, const std::vector<Pose2>& via,
                      double speed_m_s) override {
    msg::GantryCommand c;
    c.vehicle_id(vehicle_id_);
    c.command_id(id);
    c.kind(dds::to_msg(kind));
    c.target().x_m(target.x_m);
    c.target().y_m(target.y_m);
    c.speed_m_s(speed_m_s);
    for (const Pose2& v : via) {
      msg::PlanarPose q;
      q.x_m(v.x_m);
      q.y_m(v.y_m);
      c.via().push_back(q);
    }
    c.issuer("estimator");
    if (!gantry_.write(c)) spdlog::warn("GantryCommand {} refused by DDS", id);
  }
  void measurement_request(std::uint64_t id, bool voltage, const std::string& node_id, const Pose2& pose,
                           double window_s, std::uint64_t gantry_command_id) override {
    msg::MeasurementRequest r =
        dds::measurement_request(vehicle_id_, id, voltage, node_id, pose.x_m, pose.y_m, window_s, gantry_command_id);
    if (!request_.write(r)) spdlog::warn("MeasurementRequest {} refused by DDS", id);
  }
  void estimate(const EstimateReport& e) override {
    msg::AlignmentEstimate m;
    m.vehicle_id(vehicle_id_);
    m.mission_id(e.mission_id);
    m.iteration(e.iteration);
    m.moves(e.moves);
    m.readings(e.readings);
    m.best_x_m(e.estimate.best.x_m);
    m.best_y_m(e.estimate.best.y_m);
    m.best_h_m(e.estimate.best_h_m);
    m.mode_x_m(e.estimate.mode.x_m);
    m.mode_y_m(e.estimate.mode.y_m);
    m.mode_h_m(e.estimate.mode_h_m);
    m.mode_mass(e.estimate.mode_mass);
    m.mean_x_m(e.estimate.mean.x_m);
    m.mean_y_m(e.estimate.mean.y_m);
    m.mean_h_m(e.estimate.mean_h_m);
    m.spread_m(e.estimate.spread_m);
    m.spread_h_m(e.estimate.spread_h_m);
    m.effective_sample_size(e.estimate.effective_sample_size);
    m.converged(e.converged);
    m.next_pose().x_m(e.next_pose.x_m);
    m.next_pose().y_m(e.next_pose.y_m);
    m.planner(e.planner.substr(0, 32));
    m.run_state(to_msg(e.state));
    m.fault_text(e.fault_text.substr(0, 127));
    estimate_.write(m);
  }
  void cloud(const CloudReport& c) override {
    msg::ParticleCloud m;
    m.vehicle_id(vehicle_id_);
    m.mission_id(c.mission_id);
    m.iteration(c.iteration);
    m.gantry_pose().x_m(c.gantry_pose.x_m);
    m.gantry_pose().y_m(c.gantry_pose.y_m);
    m.particles().reserve(c.points.size());
    for (const auto& p : c.points) {
      msg::Particle q;
      q.x_m(p.x_m);
      q.y_m(p.y_m);
      q.h_m(p.h_m);
      q.weight(p.weight);
      m.particles().push_back(q);
      if (m.particles().size() >= 2000) break;
    }
    cloud_.write(m);
  }

 private:
  std::string vehicle_id_;
  dds::Writer<msg::GantryCommandPubSubType> gantry_;
  dds::Writer<msg::MeasurementRequestPubSubType> request_;
  dds::Writer<msg::AlignmentEstimatePubSubType> estimate_;
  dds::Writer<msg::ParticleCloudPubSubType> cloud_;
};

}  // namespace

int run_estimator_node(const cli::StandardOptions& options, const config::Config& cfg) {
  const SessionConfig session = session_config_from(cfg);
  const ProtocolConfig protocol = protocol_config_from(cfg);
  const std::string vehicle = cfg.get_string("vehicle_id");
  auto model = load_model(cfg);
  spdlog::info("model {}, planner {}, {} particles, signal {}, on-move fusion {}", model->name(),
               session.planner.kind, session.filter.particles, to_string(session.signal),
               session.fuse_on_move ? "on" : "off");

  ipt::shutdown::install_handlers();
  dds::Participant participant(options.profiles_path, options.domain_id, "ipt-estimator", options.qos_set);
  DdsOutbox outbox(participant, vehicle);
  const auto first_id = static_cast<std::uint64_t>(ipt::time::now_ns() / 1000);
  AlignmentLoop loop(model, session, protocol, outbox, first_id);
  EventQueue events;
  auto now = [] { return ipt::time::monotonic_s(); };

  dds::Reader<msg::AlignmentControlPubSubType> control(
      participant, dds::topics::kAlignmentControl, dds::roles::kCommandReader,
      [&](const msg::AlignmentControl& c, const dds::SampleContext&) {
        if (c.vehicle_id().to_string() != vehicle) return;
        if (c.kind() == msg::ALIGNMENT_START) {
          StartRequest s{c.mission_id(), c.node_id().to_string(), c.distal_min_m(), c.distal_max_m(), c.seed()};
          events.post([&loop, s, now] { loop.on_start(s, now()); });
        } else {
          const auto id = c.mission_id();
          events.post([&loop, id, now] { loop.on_cancel(id, now()); });
        }
      });
  dds::Reader<msg::GantryStatePubSubType> gantry(
      participant, dds::topics::kGantryState, dds::roles::kStateReader,
      [&](const msg::GantryState& g, const dds::SampleContext&) {
        if (g.vehicle_id().to_string() != vehicle) return;
        GantryObservation o;
        o.phase = dds::from_msg(g.phase());
        o.pose = Pose2{g.pose().x_m(), g.pose().y_m()};
        o.command_id = g.command_id();
        o.result = dds::from_msg(g.command_result());
        o.fault_code = g.fault_code();
        o.fault_text = g.fault_text().to_string();
        o.source_time_ns = g.meta().source_time_ns();
        o.ready = g.ready();
        o.incarnation_ns = g.meta().incarnation_ns();
        events.post([&loop, o, now] { loop.on_gantry_state(o, now()); });
      });
  dds::Reader<msg::MeasurementAnswerPubSubType> answers(
      participant, dds::topics::kMeasurementAnswer, dds::roles::kCommandReader,
      [&](const msg::MeasurementAnswer& a, const dds::SampleContext&) {
        if (a.vehicle_id().to_string() != vehicle) return;
        AnswerObservation o;
        o.request_id = a.request_id();
        o.voltage = a.kind() == msg::SIGNAL_RECTIFIED_VOLTAGE;
        o.status = a.status() == msg::MEASUREMENT_OK ? AnswerStatus::kOk
                   : a.status() == msg::MEASUREMENT_REJECTED ? AnswerStatus::kRejected
                                                            : AnswerStatus::kUnavailable;
        o.value = a.value();
        o.stddev = a.stddev();
        o.sample_count = a.sample_count();
        o.error_text = a.error_text().to_string();
        events.post([&loop, o, now] { loop.on_answer(o, now()); });
      });
  std::unique_ptr<dds::Reader<msg::TransmitterSamplePubSubType>> stream;
  if (session.fuse_on_move) {
    stream = std::make_unique<dds::Reader<msg::TransmitterSamplePubSubType>>(
        participant, dds::topics::kTransmitterSample, dds::roles::kStreamReader,
        [&](const msg::TransmitterSample& t, const dds::SampleContext&) {
          if (t.vehicle_id().to_string() != vehicle || t.inverter_state() != msg::INVERTER_ON) return;
          const double i = t.input_current_a();
          const auto ts = t.meta().source_time_ns();
          events.post([&loop, i, ts, now] { loop.on_transmitter_sample(i, ts, now()); });
        });
  }
  events.post([&loop, now] { loop.on_tick(now()); });  // publishes the IDLE state at once
  spdlog::info("ipt-estimator ready for vehicle {} on domain {}", vehicle, options.domain_id);
  ipt::service::Watchdog watchdog;
  ipt::service::notify_ready("vehicle " + vehicle);
  while (!ipt::shutdown::requested()) {
    watchdog.kick();
    events.run_for(50ms);
    loop.on_tick(now());
  }
  ipt::service::notify_stopping();
  spdlog::info("ipt-estimator stopping");
  return 0;
}

}  // namespace ipt::estimator::node
