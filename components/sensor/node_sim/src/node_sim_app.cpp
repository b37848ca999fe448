#include "ipt/node_sim/node_sim_app.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <mutex>

#include "gantryPubSubTypes.h"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/node_sim/voltage_source.hpp"
#include "ipt/radio/chirpstack.hpp"
#include "ipt/radio/modem_line.hpp"
#include "ipt/radio/frame.hpp"
#include "ipt/radio/mqtt.hpp"
#include "ipt/radio/mqtt_config.hpp"
#include "ipt/radio/serial.hpp"
#include "ipt/radio/service.hpp"
#include "sensingPubSubTypes.h"

namespace ipt::node_sim {
namespace {

// The node's side of a radio backend: frames up, frames down.
class NodeLink {
 public:
  virtual ~NodeLink() = default;
  virtual void send(const SimNode::Uplink& up) = 0;
  virtual void poll(const std::function<void(const std::vector<std::uint8_t>&)>& on_downlink) = 0;
};

// A serial LoRa modem on a pty: uplinks become "RX <hex> <rssi> <snr>" lines for the host.
class SerialLink : public NodeLink {
 public:
  explicit SerialLink(const std::string& link_path) : pty_(link_path) {
    spdlog::info("node-sim: modem pty {} -> {}", link_path, pty_.slave_path());
  }
  void send(const SimNode::Uplink& up) override {
    if (!radio::write_all(pty_.fd(), radio::format_rx_line(up.bytes, up.rssi_dbm, up.snr_db), 200)) {
      spdlog::warn("node-sim: modem line write failed (host not reading?)");
    }
  }
  void poll(const std::function<void(const std::vector<std::uint8_t>&)>& on_downlink) override {
    char buf[512];
    for (;;) {
      const ssize_t n = ::read(pty_.fd(), buf, sizeof buf);
      if (n <= 0) break;
      splitter_.feed(buf, static_cast<std::size_t>(n), [&](std::string_view line) {
        radio::ModemLine m;
        std::string err;
        if (!radio::parse_modem_line(line, m, err) || m.kind != radio::ModemLine::Kind::kTx) {
          spdlog::warn("node-sim: modem ignored host line: {}", err.empty() ? "not a TX line" : err);
          radio::write_all(pty_.fd(), "TXERR bad command\n", 100);
          return;
        }
        radio::write_all(pty_.fd(), "TXOK\n", 100);
        on_downlink(m.frame);
      });
    }
  }

 private:
  radio::PtyModem pty_;
  radio::LineSplitter splitter_;
};

// ChirpStack's MQTT integration as seen by the application: the node sim plays device, gateway
// and network server at once.
class MqttLink : public NodeLink {
 public:
  MqttLink(const config::Config& cfg, std::uint32_t node_id)
      : app_(radio::chirpstack_application_id(cfg)),
        eui_(radio::dev_eui_for_node(node_id)),
        name_("node-" + std::to_string(node_id)),
        qos_(static_cast<int>(cfg.get_int("transport.mqtt_qos"))),
        client_(radio::make_mqtt_client(cfg, "ipt-node-sim-" + std::to_string(node_id) + "-" + std::to_string(::getpid()))) {
    client_->subscribe(radio::downlink_topic(app_, eui_), qos_);
    spdlog::info("node-sim: MQTT devEui {} on application {}", eui_, app_);
  }
  void send(const SimNode::Uplink& up) override {
    radio::Uplink u;
    u.application_id = app_;
    u.dev_eui = eui_;
    u.device_name = name_;
    u.deduplication_id = eui_ + "-" + std::to_string(up.f_cnt);
    u.f_cnt = up.f_cnt;
    u.f_port = radio::kFramePort;
    u.data = up.bytes;
    u.has_rx_info = true;
    u.rssi_dbm = up.rssi_dbm;
    u.snr_db = up.snr_db;
    u.gateway_id = "0016c001ff1e5a7e";
    u.time = std::to_string(ipt::time::now_ns() / 1000000000);
    if (!client_->publish(radio::uplink_topic(app_, eui_), radio::make_uplink_json(u), qos_)) {
      spdlog::debug("node-sim: uplink not published (broker down): lost like a frame");
    }
  }
  void poll(const std::function<void(const std::vector<std::uint8_t>&)>& on_downlink) override {
    if (const std::string auth = client_->auth_error(); !auth.empty()) {
      throw config::ConfigError(auth + " (check transport.mqtt_username / mqtt_password)");
    }
    client_->drain_oversized([](const std::string& topic, std::size_t bytes) {
      spdlog::warn("node-sim: downlink ignored: {} B message on {} is over transport.mqtt_max_message_bytes", bytes, topic);
    });
    client_->poll([&](const std::string&, const std::string& payload) {
      radio::Downlink d;
      std::string err;
      if (!radio::parse_downlink(payload, d, err, radio::kMaxFrameBytes) || d.f_port != radio::kFramePort) {
        spdlog::warn("node-sim: downlink ignored: {}", err.empty() ? "wrong fPort" : err);
        return;
      }
      on_downlink(d.data);
    });
  }

 private:
  std::string app_, eui_, name_;
  int qos_;
  std::unique_ptr<radio::MqttClient> client_;
};

}  // namespace

config::Schema node_sim_schema() {
  config::Schema s;
  s.add_int("node.radio_id", 1, 1, 0xFFFFFFF, "", "radio id in every frame; the bridge names the node node-<id>");
  s.add_string("vehicle.id", "vehicle-1", "vehicle whose GantryState/TransmitterSample power this node");
  s.add_double("vehicle.state_timeout_s", 3.0, 0.5, 60.0, "s",
               "no GantryState for this long = the vehicle is gone: no charging power");
  s.add_bool("vehicle.require_inverter_on", false,
             "only take power while a TransmitterSample says INVERTER_ON (else any fresh GantryState)");
  s.add_string("store.path", "/var/lib/ipt/node-1.store", "the node's persistent flash (readings, counters)");
  s.add_string("store.ledger_path", "",
               "twin only: append every reading the node creates to this file (\"R id taken_s codes\" lines), "
               "so a test compares the archive with what the node made; \"\" = off");
  s.add_double("store.history_days", 90.0, 0.0, 3650.0, "d", "readings already stored at first start");
  s.add_double("store.interval_s", 21600.0, 60.0, 86400.0, "s", "one soil reading per interval (whole minutes)");
  s.add_double("battery.initial_soc", 0.3, 0.0, 1.0, "", "state of charge at first start");
  s.add_double("battery.capacity_j", 3000.0, 1.0, 1e7, "J", "usable energy of the cell");
  s.add_double("battery.empty_v", 3.0, 1.0, 5.0, "V", "terminal voltage at 0 % charge");
  s.add_double("battery.full_v", 4.2, 1.0, 5.0, "V", "terminal voltage at 100 % charge");
  s.add_double("battery.brownout_soc", 0.02, 0.0, 0.5, "", "radio off below this charge");
  s.add_double("battery.sleep_power_w", 1e-4, 0.0, 1.0, "W", "draw between transmissions");
  s.add_double("battery.tx_power_w", 0.4, 0.0, 5.0, "W", "draw while on air");
  s.add_double("battery.load_resistance_ohm", 50.0, 0.1, 1e5, "ohm", "charger input seen by the rectifier (R_out)");
  s.add_double("battery.charge_efficiency", 0.8, 0.01, 1.0, "", "fraction of rectified power stored");
  s.add_double("battery.min_charge_voltage_v", 3.5, 0.0, 100.0, "V", "charger starts at this V_Rout");
  s.add_double("battery.max_charge_power_w", 5.0, 0.0, 100.0, "W", "charger input limit");
  s.add_int("radio.spreading_factor", 7, 7, 12, "", "LoRa SF (airtime and so the duty-cycle off-time)");
  s.add_double("radio.bandwidth_hz", 125e3, 7.8e3, 500e3, "Hz", "LoRa bandwidth");
  s.add_int("radio.coding_rate_denominator", 5, 5, 8, "", "coding rate 4/x");
  s.add_int("radio.phy_overhead_bytes", 13, 0, 64, "B", "bytes added by the MAC (LoRaWAN: 13)").advanced();
  s.add_double("radio.duty_cycle", 0.01, 1e-4, 1.0, "", "max fraction of time on air (EU868: 0.01; tests speed it up)");
  s.add_double("radio.rssi_dbm", -115.0, -150.0, 0.0, "dBm", "mean RSSI at the gateway");
  s.add_double("radio.snr_db", -5.0, -30.0, 30.0, "dB", "mean SNR at the gateway");
  s.add_double("radio.bad_state_fade_db", 10.0, 0.0, 40.0, "dB", "RSSI/SNR drop in the BAD channel state").advanced();
  s.add_double("radio.duplicate_probability", 0.0, 0.0, 1.0, "", "a delivered uplink arrives twice (multi-gateway, retries)");
  s.add_double("radio.corrupt_probability", 0.0, 0.0, 1.0, "",
               "failure knob: a delivered uplink has a byte flipped (the bridge must reject it by CRC)");
  for (const char* dir : {"uplink", "downlink"}) {
    const std::string p = std::string("radio.") + dir + ".";
    s.add_double(p + "p_good_to_bad", 0.05, 0.0, 1.0, "", std::string(dir) + " Gilbert-Elliott: GOOD->BAD per frame");
    s.add_double(p + "p_bad_to_good", 0.3, 0.0, 1.0, "", std::string(dir) + " Gilbert-Elliott: BAD->GOOD per frame (1/mean burst)");
    s.add_double(p + "loss_good", 0.02, 0.0, 1.0, "", std::string(dir) + " frame loss in GOOD");
    s.add_double(p + "loss_bad", 0.6, 0.0, 1.0, "", std::string(dir) + " frame loss in BAD");
  }
  s.add_double("upload.report_period_s", 10.0, 0.1, 3600.0, "s", "status report (V_Rout, battery) period");
  s.add_int("upload.window_chunks", 4, 1, 64, "", "data chunks in flight before waiting for acks");
  s.add_double("upload.ack_timeout_s", 30.0, 0.1, 86400.0, "s", "resend a chunk not acked within this");
  s.add_double("upload.min_rectified_voltage_v", 0.0, 0.0, 100.0, "V",
               "upload only while V_Rout >= this (a vehicle is visiting); 0 = always");
  s.add_string("transport.backend", "serial", "radio backend the bridge listens on", {"serial", "mqtt"});
  s.add_string("transport.serial_link", "/tmp/ipt-lora-modem", "serial: symlink to the modem pty's slave");
  radio::add_mqtt_keys(s);
  s.add_int("transport.mqtt_qos", 0, 0, 2, "", "mqtt: QoS of uplinks (ChirpStack default 0)");
  s.add_int("sim.seed", 1, 0, 0x7FFFFFFF, "", "seed of the node's generator (store, channel, noise)");
  s.add_double("sim.tick_s", 0.02, 0.001, 1.0, "s", "main loop period").advanced();
  add_voltage_source_params(s);
  return s;
}

RadioParams radio_params(const config::Config& c) {
  RadioParams r;
  r.lora.spreading_factor = static_cast<int>(c.get_int("radio.spreading_factor"));
  r.lora.bandwidth_hz = c.get_double("radio.bandwidth_hz");
  r.lora.coding_rate_denominator = static_cast<int>(c.get_int("radio.coding_rate_denominator"));
  r.phy_overhead_bytes = static_cast<std::size_t>(c.get_int("radio.phy_overhead_bytes"));
  r.duty_cycle = c.get_double("radio.duty_cycle");
  r.rssi_dbm = c.get_double("radio.rssi_dbm");
  r.snr_db = c.get_double("radio.snr_db");
  r.bad_state_fade_db = c.get_double("radio.bad_state_fade_db");
  r.duplicate_probability = c.get_double("radio.duplicate_probability");
  r.corrupt_probability = c.get_double("radio.corrupt_probability");
  for (auto [dir, ge] : {std::pair{"uplink", &r.uplink}, std::pair{"downlink", &r.downlink}}) {
    const std::string p = std::string("radio.") + dir + ".";
    ge->p_good_to_bad = c.get_double(p + "p_good_to_bad");
    ge->p_bad_to_good = c.get_double(p + "p_bad_to_good");
    ge->loss_good = c.get_double(p + "loss_good");
    ge->loss_bad = c.get_double(p + "loss_bad");
  }
  return r;
}

UploadParams upload_params(const config::Config& c) {
  UploadParams u;
  u.report_period_s = c.get_double("upload.report_period_s");
  u.window_chunks = static_cast<std::size_t>(c.get_int("upload.window_chunks"));
  u.ack_timeout_s = c.get_double("upload.ack_timeout_s");
  u.min_rectified_voltage_v = c.get_double("upload.min_rectified_voltage_v");
  return u;
}

BatteryParams battery_params(const config::Config& c) {
  BatteryParams b;
  b.capacity_j = c.get_double("battery.capacity_j");
  b.empty_v = c.get_double("battery.empty_v");
  b.full_v = c.get_double("battery.full_v");
  b.brownout_soc = c.get_double("battery.brownout_soc");
  b.sleep_power_w = c.get_double("battery.sleep_power_w");
  b.tx_power_w = c.get_double("battery.tx_power_w");
  b.load_resistance_ohm = c.get_double("battery.load_resistance_ohm");
  b.charge_efficiency = c.get_double("battery.charge_efficiency");
  b.min_charge_voltage_v = c.get_double("battery.min_charge_voltage_v");
  b.max_charge_power_w = c.get_double("battery.max_charge_power_w");
  if (b.full_v <= b.empty_v) {
    throw config::ConfigError("battery.full_v: " + std::to_string(b.full_v) +
                              " must be above battery.empty_v " + std::to_string(b.empty_v));
  }
  return b;
}

SeedParams seed_params(const config::Config& c) {
  SeedParams s;
  s.history_days = c.get_double("store.history_days");
  s.interval_s = c.get_double("store.interval_s");
  s.initial_soc = c.get_double("battery.initial_soc");
  if (static_cast<long>(s.interval_s) % 60 != 0) {
    throw config::ConfigError("store.interval_s: " + std::to_string(s.interval_s) +
                              " must be a whole number of minutes");
  }
  return s;
}

int run_node_sim(const cli::Context& ctx) {
  const auto& cfg = ctx.config;
  // Validate everything before touching files or the network.
  const auto radio = radio_params(cfg);
  const auto upload = upload_params(cfg);
  const auto battery = battery_params(cfg);
  const auto seed = seed_params(cfg);
  auto source = make_voltage_source(cfg);
  const auto node_id = static_cast<std::uint32_t>(cfg.get_int("node.radio_id"));
  const std::string vehicle = cfg.get_string("vehicle.id");
  const double state_timeout_s = cfg.get_double("vehicle.state_timeout_s");
  const bool require_inverter = cfg.get_bool("vehicle.require_inverter_on");
  const auto tick = std::chrono::milliseconds(static_cast<int>(cfg.get_double("sim.tick_s") * 1000.0));

  ipt::shutdown::install_handlers();
  std::mt19937_64 rng(static_cast<std::uint64_t>(cfg.get_int("sim.seed")));
  NodeStore store = NodeStore::open(cfg.get_string("store.path"), node_id, seed,
                                    static_cast<std::uint32_t>(ipt::time::now_ns() / 1000000000), rng);
  store.set_ledger(cfg.get_string("store.ledger_path"));
  spdlog::info("node-sim: node {} with {} stored readings (next record id {})", node_id,
               store.records().size(), store.next_record_id());
  SimNode node(radio, upload, battery, seed.interval_s, store);

  struct Pose {
    std::mutex mutex;
    double x_m{0.0}, y_m{0.0};
    double heard_s{-1e9};
    int inverter{-1};  // -1 unknown, 0 off, 1 on
    double inverter_heard_s{-1e9};
  } pose;
  ipt::dds::Participant participant(ctx.options.profiles_path, ctx.options.domain_id, "ipt-node-sim-" + std::to_string(node_id), ctx.options.qos_set);
  ipt::dds::Reader<ipt::msg::GantryStatePubSubType> gantry(
      participant, ipt::dds::topics::kGantryState, ipt::dds::roles::kStateReader,
      [&](const ipt::msg::GantryState& s, const ipt::dds::SampleContext&) {
        if (s.vehicle_id() != vehicle) return;
        std::lock_guard<std::mutex> lock(pose.mutex);
        pose.x_m = s.pose().x_m();
        pose.y_m = s.pose().y_m();
        pose.heard_s = ipt::time::monotonic_s();
      });
  ipt::dds::Reader<ipt::msg::TransmitterSamplePubSubType> transmitter(
      participant, ipt::dds::topics::kTransmitterSample, ipt::dds::roles::kStreamReader,
      [&](const ipt::msg::TransmitterSample& s, const ipt::dds::SampleContext&) {
        if (s.vehicle_id() != vehicle) return;
        std::lock_guard<std::mutex> lock(pose.mutex);
        pose.inverter = s.inverter_state() == ipt::msg::INVERTER_ON ? 1 : 0;
        pose.inverter_heard_s = ipt::time::monotonic_s();
      });

  std::unique_ptr<NodeLink> link;
  if (cfg.get_string("transport.backend") == "mqtt") {
    link = std::make_unique<MqttLink>(cfg, node_id);
  } else {
    link = std::make_unique<SerialLink>(cfg.get_string("transport.serial_link"));
  }
  ipt::service::Watchdog watchdog;
  ipt::service::notify_ready("node " + std::to_string(node_id) + " up");
  double last_log_s = ipt::time::monotonic_s();
  bool gantry_heard = false;  // logged on change: discovery over a lossy link can take seconds
  while (!ipt::shutdown::requested()) {
    const double now = ipt::time::monotonic_s();
    double rect_v = 0.0;
    {
      std::lock_guard<std::mutex> lock(pose.mutex);
      const bool near = now - pose.heard_s < state_timeout_s;
      if (near != gantry_heard) {
        gantry_heard = near;
        if (near) {
          spdlog::info("node-sim: GantryState of {} received: gantry at ({:.4f}, {:.4f}) m", vehicle, pose.x_m,
                       pose.y_m);
        } else {
          spdlog::warn("node-sim: no GantryState of {} for {:.1f} s: the plant sees no transmitter", vehicle,
                       state_timeout_s);
        }
      }
      const bool inverter_known = now - pose.inverter_heard_s < state_timeout_s;
      const bool on = inverter_known ? pose.inverter == 1 : !require_inverter;
      if (near && on) rect_v = source->rectified_voltage_v(pose.x_m, pose.y_m);
    }
    const auto unix_s = static_cast<std::uint32_t>(ipt::time::now_ns() / 1000000000);
    for (const auto& up : node.step(now, unix_s, rect_v, rng)) link->send(up);
    link->poll([&](const std::vector<std::uint8_t>& frame) { node.on_downlink(frame, rng); });
    watchdog.kick();
    if (now - last_log_s > 10.0) {
      last_log_s = now;
      const auto& st = node.stats();
      spdlog::info("node-sim: stored={} in_flight={} sent={} lost={} retries={} acked={} soc={:.3f} v_rout={:.2f}",
                   store.records().size(), node.in_flight(), st.frames_sent, st.frames_lost,
                   st.chunk_retries, st.records_acked, node.battery().soc(), rect_v);
    }
    ipt::shutdown::wait_for(tick);
  }
  ipt::service::notify_stopping();
  store.set_state_of_charge(node.battery().soc());
  store.save();
  spdlog::info("node-sim: stopped with {} stored readings", store.records().size());
  return 0;
}

}  // namespace ipt::node_sim
