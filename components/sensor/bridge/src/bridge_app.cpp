#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <mutex>

#include "ipt/bridge/bridge_app.hpp"
#include "ipt/bridge/bridge_core.hpp"
#include "ipt/bridge/voltage_desk.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/radio/chirpstack.hpp"
#include "ipt/radio/modem_line.hpp"
#include "ipt/radio/frame.hpp"
#include "ipt/radio/mqtt.hpp"
#include "ipt/radio/mqtt_config.hpp"
#include "ipt/radio/serial.hpp"
#include "ipt/radio/service.hpp"
#include "nodePubSubTypes.h"
#include "sensingPubSubTypes.h"

namespace ipt::bridge {
namespace {

// A radio backend as the bridge sees it: poll for uplinks, send downlinks.
class Backend {
 public:
  virtual ~Backend() = default;
  // Waits up to timeout_ms for input and feeds every uplink to `core`.
  virtual void poll(BridgeCore& core, int timeout_ms) = 0;
  virtual bool send(const std::string& dev_eui, const std::vector<std::uint8_t>& frame) = 0;
};

class SerialBackend : public Backend {
 public:
  SerialBackend(std::string path, int baud) : path_(std::move(path)), baud_(baud) { reopen(); }
  ~SerialBackend() override {
    if (fd_ >= 0) ::close(fd_);
  }

  void poll(BridgeCore& core, int timeout_ms) override {
    if (fd_ < 0 && !reopen()) {
      ipt::shutdown::wait_for(std::chrono::milliseconds(timeout_ms));
      return;
    }
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return;
    char buf[1024];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
    if (n <= 0 || (p.revents & (POLLHUP | POLLERR)) != 0) {
      spdlog::warn("bridge: serial port {} closed ({}); reopening", path_, n < 0 ? std::strerror(errno) : "EOF");
      ::close(fd_);
      fd_ = -1;
      return;
    }
    splitter_.feed(buf, static_cast<std::size_t>(n), [&](std::string_view line) {
      radio::ModemLine m;
      std::string err;
      if (!radio::parse_modem_line(line, m, err)) {
        core.reject("bad modem line", err);
        return;
      }
      if (m.kind == radio::ModemLine::Kind::kRx) {
        core.on_uplink(m.frame.data(), m.frame.size(), RxMeta{m.rssi_dbm, m.snr_db, ""}, ipt::time::now_ns());
      } else if (m.kind == radio::ModemLine::Kind::kTxError) {
        spdlog::warn("bridge: modem refused a downlink: {}", m.text);
      }
    });
  }

  bool send(const std::string&, const std::vector<std::uint8_t>& frame) override {
    if (fd_ < 0) return false;
    return radio::write_all(fd_, radio::format_tx_line(frame), 500);
  }

 private:
  bool reopen() {
    try {
      fd_ = radio::open_serial(path_, baud_);
      spdlog::info("bridge: serial modem on {}", path_);
      return true;
    } catch (const std::runtime_error& e) {
      const double now = ipt::time::monotonic_s();
      if (now - last_warn_s_ > 10.0) {
        last_warn_s_ = now;
        spdlog::warn("bridge: {} (retrying)", e.what());
      }
      fd_ = -1;
      return false;
    }
  }
  std::string path_;
  int baud_;
  int fd_{-1};
  double last_warn_s_{-1e9};
  radio::LineSplitter splitter_;
};

class MqttBackend : public Backend {
 public:
  explicit MqttBackend(const config::Config& cfg)
      : app_(radio::chirpstack_application_id(cfg)),
        qos_(static_cast<int>(cfg.get_int("transport.mqtt_qos"))),
        client_(radio::make_mqtt_client(cfg, "ipt-bridge-" + std::to_string(::getpid()))) {
    client_->subscribe(radio::uplink_topic(app_, "+"), qos_);
    spdlog::info("bridge: ChirpStack application {} on {}", app_, client_->describe());
  }

  void poll(BridgeCore& core, int timeout_ms) override {
    // Credentials the broker refuses will not start working by retrying: stop with the reason.
    if (const std::string auth = client_->auth_error(); !auth.empty()) {
      throw config::ConfigError(auth + " (check transport.mqtt_username / mqtt_password)");
    }
    client_->drain_oversized([&](const std::string& topic, std::size_t bytes) {
      core.reject("too large", std::to_string(bytes) + " B message on " + topic.substr(0, 120) + ", more than " +
                                   "transport.mqtt_max_message_bytes; not decoded");
    });
    const auto n = client_->poll([&](const std::string& topic, const std::string& payload) {
      std::string app, eui, err;
      if (!radio::parse_uplink_topic(topic, app, eui)) {
        core.reject("bad topic", "topic '" + topic.substr(0, 120) + "'");
        return;
      }
      radio::Uplink up;
      // No frame of ours is longer than kMaxFrameBytes: a longer base64 text is refused undecoded.
      if (!radio::parse_uplink(payload, up, err, radio::kMaxFrameBytes)) {
        core.reject("bad json", err + " (topic " + topic.substr(0, 120) + ")");
        return;
      }
      if (up.dev_eui != eui) {
        core.reject("bad json", "devEui " + up.dev_eui + " in the payload, " + eui + " in the topic");
        return;
      }
      if (up.f_port != radio::kFramePort) {
        core.reject("other fPort", "fPort " + std::to_string(up.f_port) + " from " + eui);
        return;
      }
      core.on_uplink(up.data.data(), up.data.size(), RxMeta{up.rssi_dbm, up.snr_db, eui}, ipt::time::now_ns());
    });
    if (n == 0) ipt::shutdown::wait_for(std::chrono::milliseconds(timeout_ms));
  }

  bool send(const std::string& dev_eui, const std::vector<std::uint8_t>& frame) override {
    if (!radio::valid_dev_eui(dev_eui)) return false;
    return client_->publish(radio::downlink_topic(app_, dev_eui),
                            radio::make_downlink_json({dev_eui, false, radio::kFramePort, frame}), qos_);
  }

 private:
  std::string app_;
  int qos_;
  std::unique_ptr<radio::MqttClient> client_;
};

// DDS side of the bridge's events.
class DdsOutputs : public BridgeOutputs {
 public:
  DdsOutputs(ipt::dds::Participant& p, Backend& backend, VoltageDesk& desk)
      : backend_(backend),
        desk_(desk),
        receiver_(p, ipt::dds::topics::kReceiverSample, ipt::dds::roles::kStreamWriter),
        status_(p, ipt::dds::topics::kNodeStatus, ipt::dds::roles::kStateWriter),
        data_(p, ipt::dds::topics::kNodeData, ipt::dds::roles::kFieldLinkWriter,
              {[](int n) { spdlog::info("bridge: NodeData readers matched: {}", n); }, {}}) {}

  void status(const StatusEvent& e) override {
    ipt::msg::ReceiverSample r;
    r.node_id(e.node);
    r.rectified_voltage_v(e.report.rectified_voltage_v());
    r.battery_voltage_v(e.report.battery_voltage_v());
    r.link_rssi_dbm(e.meta.rssi_dbm);
    r.link_snr_db(e.meta.snr_db);
    r.frame_sequence(e.sequence);
    receiver_.write(r, e.heard_ns);
    desk_.on_report(e.node, e.report.rectified_voltage_v(), ipt::time::monotonic_s());
    ipt::msg::NodeStatus s;
    s.node_id(e.node);
    s.battery_voltage_v(e.report.battery_voltage_v());
    s.state_of_charge(e.report.state_of_charge());
    s.rectified_voltage_v(e.report.rectified_voltage_v());
    s.stored_records(e.report.stored_records);
    s.last_charge_time_ns(e.last_charge_ns);
    s.link_rssi_dbm(e.meta.rssi_dbm);
    s.link_loss_ratio(e.loss_ratio);
    s.last_heard_ns(e.heard_ns);
    status_.write(s, e.heard_ns);
  }

  bool data(const DataEvent& e) override {
    ipt::msg::NodeData d;
    d.node_id(e.node);
    d.chunk_id(e.chunk_id);
    for (const auto& r : e.records) {
      ipt::msg::SoilReading s;
      s.record_id(r.record_id);
      s.taken_time_ns(static_cast<long long>(r.taken_time_s) * 1000000000LL);
      s.volumetric_water_content(r.codes.volumetric_water_content());
      s.soil_temperature_k(r.codes.soil_temperature_k());
      s.bulk_conductivity_s_m(r.codes.bulk_conductivity_s_m());
      d.records().push_back(s);
    }
    return data_.write(d);
  }

  void downlink(const std::string& node, std::uint32_t, const std::string& dev_eui,
                const std::vector<std::uint8_t>& frame) override {
    if (!backend_.send(dev_eui, frame)) {
      spdlog::debug("bridge: downlink to {} not sent now (the node will resend and be re-acked)", node);
    }
  }

 private:
  Backend& backend_;
  VoltageDesk& desk_;
  ipt::dds::Writer<ipt::msg::ReceiverSamplePubSubType> receiver_;
  ipt::dds::Writer<ipt::msg::NodeStatusPubSubType> status_;
  ipt::dds::Writer<ipt::msg::NodeDataPubSubType> data_;
};

}  // namespace

config::Schema bridge_schema() {
  config::Schema s;
  // Grouped by section: --print-config (and the shipped YAML made from it) gives each section once.
  s.add_string("bridge.node_prefix", "node-", "DDS node_id = prefix + radio id");
  s.add_string("bridge.responder_id", "bridge-1", "responder_id of this bridge's MeasurementAnswers");
  s.add_string("store.path", "/var/lib/ipt/bridge.sqlite", "custody store of received, unacknowledged readings");
  s.add_double("store.retention_s", 7 * 86400.0, 60.0, 365 * 86400.0, "s",
               "keep acknowledged readings this long to re-ack a node that lost the ack");
  s.add_string("transport.backend", "serial", "where node frames come from", {"serial", "mqtt"});
  s.add_string("transport.serial_port", "/dev/ttyUSB0", "serial: the LoRa modem's tty (or the node sim's pty link)");
  s.add_int("transport.baud", 115200, 9600, 230400, "Bd", "serial: line speed");
  radio::add_mqtt_keys(s);
  s.add_int("transport.mqtt_qos", 1, 0, 2, "", "mqtt: subscription and downlink QoS");
  s.add_double("dds.republish_s", 5.0, 0.2, 3600.0, "s",
               "republish NodeData not acknowledged within this (lost sample, reader away, restart)");
  s.add_int("dds.republish_batch", 64, 1, 10000, "", "chunks republished per round at most").advanced();
  s.add_string("dds.required_acker", "",
               "only a NodeDataAck from this acker_id releases data (empty: any acker)");
  s.add_double("measurement.max_wait_s", 5.0, 0.1, 600.0, "s",
               "V_Rout measurement: wait this long for node reports before answering UNAVAILABLE");
  s.add_int("measurement.min_samples", 1, 1, 100, "", "V_Rout measurement: reports needed after the request");
  return s;
}

int run_bridge(const cli::Context& ctx) {
  const auto& cfg = ctx.config;
  BridgeParams params;
  params.node_prefix = cfg.get_string("bridge.node_prefix");
  params.republish_s = cfg.get_double("dds.republish_s");
  params.republish_batch = static_cast<std::size_t>(cfg.get_int("dds.republish_batch"));
  params.required_acker = cfg.get_string("dds.required_acker");
  params.retention_s = cfg.get_double("store.retention_s");
  if (params.node_prefix.empty()) throw config::ConfigError("bridge.node_prefix: '' must not be empty");

  ipt::shutdown::install_handlers();
  BridgeStore store(cfg.get_string("store.path"));
  spdlog::info("bridge: store {} holds {} readings, {} not yet acknowledged", cfg.get_string("store.path"),
               store.total_count(), store.unacked_count());
  std::unique_ptr<Backend> backend;
  if (cfg.get_string("transport.backend") == "mqtt") {
    backend = std::make_unique<MqttBackend>(cfg);
  } else {
    backend = std::make_unique<SerialBackend>(cfg.get_string("transport.serial_port"),
                                              static_cast<int>(cfg.get_int("transport.baud")));
  }
  ipt::dds::Participant participant(ctx.options.profiles_path, ctx.options.domain_id, "ipt-bridge", ctx.options.qos_set);
  VoltageDesk desk(cfg.get_double("measurement.max_wait_s"), static_cast<std::uint32_t>(cfg.get_int("measurement.min_samples")));
  DdsOutputs outputs(participant, *backend, desk);
  BridgeCore core(params, store, outputs);
  const std::string responder = cfg.get_string("bridge.responder_id");

  // MeasurementRequest(SIGNAL_RECTIFIED_VOLTAGE) for our nodes -> MeasurementAnswer.
  ipt::dds::Writer<ipt::msg::MeasurementAnswerPubSubType> answer_writer(
      participant, ipt::dds::topics::kMeasurementAnswer, ipt::dds::roles::kCommandWriter);
  std::mutex request_mutex;
  std::deque<VoltageRequest> requests;
  ipt::dds::Reader<ipt::msg::MeasurementRequestPubSubType> request_reader(
      participant, ipt::dds::topics::kMeasurementRequest, ipt::dds::roles::kCommandReader,
      [&](const ipt::msg::MeasurementRequest& r, const ipt::dds::SampleContext&) {
        if (r.kind() != ipt::msg::SIGNAL_RECTIFIED_VOLTAGE) return;
        std::lock_guard<std::mutex> lock(request_mutex);
        if (requests.size() < 1000) {
          requests.push_back({r.vehicle_id().to_string(), r.request_id(), r.node_id().to_string(), r.pose().x_m(),
                              r.pose().y_m(), r.window_s()});
        }
      });
  auto publish_answer = [&](const VoltageAnswer& a) {
    ipt::msg::MeasurementAnswer m;
    m.responder_id(responder);
    m.vehicle_id(a.request.vehicle_id);
    m.request_id(a.request.request_id);
    m.kind(ipt::msg::SIGNAL_RECTIFIED_VOLTAGE);
    m.status(a.ok ? ipt::msg::MEASUREMENT_OK : ipt::msg::MEASUREMENT_UNAVAILABLE);
    m.value(a.mean_v);
    m.stddev(a.stddev_v);
    m.sample_count(a.count);
    m.pose().x_m(a.request.pose_x_m);
    m.pose().y_m(a.request.pose_y_m);
    m.error_text(a.error_text.substr(0, 128));
    answer_writer.write(m);
  };

  struct AckIn {
    std::string node, acker;
    std::uint32_t chunk_id, last;
  };
  std::mutex ack_mutex;
  std::deque<AckIn> acks;
  ipt::dds::Reader<ipt::msg::NodeDataAckPubSubType> ack_reader(
      participant, ipt::dds::topics::kNodeDataAck, ipt::dds::roles::kCommandReader,
      [&](const ipt::msg::NodeDataAck& a, const ipt::dds::SampleContext&) {
        std::lock_guard<std::mutex> lock(ack_mutex);
        if (acks.size() < 100000) acks.push_back({a.node_id().to_string(), a.acker_id().to_string(), a.chunk_id(), a.last_record_id()});
      },
      {[](int n) { spdlog::info("bridge: NodeDataAck writers matched: {}", n); }, {}, {}});

  ipt::service::Watchdog watchdog;
  ipt::service::notify_ready("bridging " + cfg.get_string("transport.backend"));
  double last_log_s = ipt::time::monotonic_s();
  while (!ipt::shutdown::requested()) {
    backend->poll(core, 50);
    std::deque<AckIn> batch;
    {
      std::lock_guard<std::mutex> lock(ack_mutex);
      batch.swap(acks);
    }
    for (const auto& a : batch) core.on_ack(a.node, a.chunk_id, a.last, a.acker, ipt::time::now_ns());
    std::deque<VoltageRequest> reqs;
    {
      std::lock_guard<std::mutex> lock(request_mutex);
      reqs.swap(requests);
    }
    for (const auto& r : reqs) {
      std::uint32_t radio_id = 0;
      if (!core.radio_id_of(r.node_id, radio_id)) continue;  // another bridge's node
      VoltageAnswer cached;
      if (desk.on_request(r, ipt::time::monotonic_s(), cached)) publish_answer(cached);
    }
    for (const auto& a : desk.poll(ipt::time::monotonic_s())) publish_answer(a);
    core.tick(ipt::time::now_ns());
    watchdog.kick();
    const double now = ipt::time::monotonic_s();
    if (now - last_log_s > 10.0) {
      last_log_s = now;
      const auto& c = core.counters();
      spdlog::info("bridge: frames ok={} bad={} dup={} records new={} dup={} published={} republished={} "
                   "acks={} downlinks={} unacked={}",
                   c.frames_ok, c.frames_bad, c.frames_duplicate, c.records_new, c.records_duplicate,
                   c.data_published, c.data_republished, c.acks_received, c.downlinks_sent, store.unacked_count());
    }
  }
  ipt::service::notify_stopping();
  const auto& c = core.counters();
  spdlog::info("bridge: stopped; frames ok={} bad={} records new={} unacked={}", c.frames_ok, c.frames_bad,
               c.records_new, store.unacked_count());
  return 0;
}

}  // namespace ipt::bridge
