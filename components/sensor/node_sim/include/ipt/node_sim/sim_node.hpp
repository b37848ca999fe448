// The simulated buried node: battery and charger, store of soil readings, radio with a duty-cycle
// limit and Gilbert-Elliott loss in each direction, and the upload protocol. No I/O, no DDS: time,
// the receiver coil's rectified voltage and the generator are given; frames come out and go in as
// bytes, so the same node runs behind a pty modem, an MQTT integration or a unit test.
//
// Radio states (what the node may do):
//   BROWNOUT  battery below brownout_soc: radio off, readings still stored.
//   WAITING   the duty-cycle off-time of the last frame has not elapsed: nothing may be sent.
//   FREE      the next frame may go: a status report when one is due, else a data chunk.
// Upload protocol: up to window_chunks chunks in flight, each of up to 5 consecutive readings;
// a chunk not acknowledged within ack_timeout_s is sent again (oldest first). Readings are deleted
// only when an ACK frame covering them arrives, and the store is saved before anything else.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <vector>

#include "ipt/node_sim/battery.hpp"
#include "ipt/node_sim/channel.hpp"
#include "ipt/node_sim/node_store.hpp"
#include "ipt/radio/lora_airtime.hpp"

namespace ipt::node_sim {

struct RadioParams {
  radio::LoraParams lora;
  std::size_t phy_overhead_bytes{13};  // LoRaWAN MHDR + FHDR + FPort + MIC
  double duty_cycle{0.01};             // fraction of time on air allowed (EU868 g1: 1 %)
  GilbertElliottParams uplink;
  GilbertElliottParams downlink;
  double duplicate_probability{0.0};   // a delivered uplink is delivered twice
  double corrupt_probability{0.0};     // a delivered uplink has one byte flipped (bad CRC at the bridge)
  double rssi_dbm{-115.0};
  double snr_db{-5.0};
  double bad_state_fade_db{10.0};      // RSSI/SNR drop while the channel is BAD
};

struct UploadParams {
  double report_period_s{10.0};
  std::size_t window_chunks{4};
  double ack_timeout_s{30.0};
  double min_rectified_voltage_v{0.0};  // 0: upload whenever the battery allows
};

struct NodeStats {
  std::uint64_t frames_sent{0};
  std::uint64_t frames_lost{0};
  std::uint64_t status_sent{0};
  std::uint64_t chunks_sent{0};
  std::uint64_t chunk_retries{0};
  std::uint64_t downlinks_received{0};
  std::uint64_t downlinks_lost{0};
  std::uint64_t downlinks_rejected{0};
  std::uint64_t records_acked{0};
  double airtime_s{0.0};
};

class SimNode {
 public:
  struct Uplink {
    std::vector<std::uint8_t> bytes;
    double rssi_dbm{0.0};
    double snr_db{0.0};
    std::uint32_t f_cnt{0};  // 32-bit uplink counter; the frame carries its low 16 bits
  };

  SimNode(RadioParams radio, UploadParams upload, BatteryParams battery, double reading_interval_s,
          NodeStore& store);

  // Advances to monotonic time `now_s` with the receiver at `rectified_voltage_v`; `unix_s` dates
  // new readings. Returns the frames that reached the gateway (0, 1, or 2 for a duplicate).
  std::vector<Uplink> step(double now_s, std::uint32_t unix_s, double rectified_voltage_v,
                           std::mt19937_64& rng);
  // A frame from the gateway; subject to downlink loss.
  void on_downlink(const std::vector<std::uint8_t>& bytes, std::mt19937_64& rng);

  const NodeStats& stats() const { return stats_; }
  const Battery& battery() const { return battery_; }
  std::size_t in_flight() const { return in_flight_.size(); }
  bool charging() const { return charge_w_ > 0.0; }
  double rectified_voltage_v() const { return rect_v_; }

 private:
  struct InFlight {
    std::uint32_t last{0};
    double sent_s{0.0};
    unsigned tries{0};
  };
  std::vector<radio::StoredReading> next_chunk() const;
  std::vector<radio::StoredReading> chunk_at(std::uint32_t first, std::uint32_t last) const;
  bool covered(std::uint32_t id) const;
  std::vector<std::uint8_t> status_frame(std::uint32_t f_cnt);

  RadioParams radio_;
  UploadParams upload_;
  Battery battery_;
  double reading_interval_s_;
  NodeStore& store_;
  GilbertElliott up_channel_;
  GilbertElliott down_channel_;
  std::map<std::uint32_t, InFlight> in_flight_;  // by first record id
  double last_step_s_{-1.0};
  double next_tx_s_{0.0};
  double last_status_s_{-1e9};
  double last_soc_save_s_{0.0};
  double charge_w_{0.0};
  double rect_v_{0.0};
  NodeStats stats_;
};

}  // namespace ipt::node_sim
