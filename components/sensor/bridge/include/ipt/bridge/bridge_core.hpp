// The telemetry bridge's logic, with no DDS and no I/O: frames in, events out.
//
//   uplink frame --decode--> STATUS  -> status event (ReceiverSample + NodeStatus on DDS)
//                            CHUNK   -> readings into the custody store, then a data event per
//                                       chunk with new readings (NodeData on DDS); readings the
//                                       fleet already acknowledged are re-acked to the node at once
//                            ACK     -> rejected (acks only travel gateway -> node)
//   fleet ack (NodeDataAck) -> mark acknowledged in the store -> ACK frame(s) down to the node,
//                              one per run of consecutive acknowledged ids (never a range that
//                              would delete a reading the fleet does not hold)
//   tick                    -> republish chunks still unacknowledged after republish_s (a lost
//                              DDS sample, a reader that was away, a bridge restart), prune
//
// Everything bad that arrives is counted by kind and logged (throttled); nothing throws out of
// on_uplink/on_ack except a store failure (disk full), which the caller turns into an exit.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "ipt/bridge/bridge_store.hpp"
#include "ipt/radio/frame.hpp"

namespace ipt::bridge {

struct RxMeta {
  double rssi_dbm{0.0};
  double snr_db{0.0};
  std::string dev_eui;  // MQTT backend: the devEui of the topic/payload; serial: empty
};

struct StatusEvent {
  std::string node;
  std::uint32_t radio_id{0};
  std::uint16_t sequence{0};
  radio::StatusReport report;
  RxMeta meta;
  double loss_ratio{0.0};
  std::int64_t heard_ns{0};
  std::int64_t last_charge_ns{0};
};

struct DataEvent {
  std::string node;
  std::uint32_t chunk_id{0};
  std::vector<radio::StoredReading> records;
};

class BridgeOutputs {
 public:
  virtual ~BridgeOutputs() = default;
  virtual void status(const StatusEvent& e) = 0;
  // Returns false when the event could not be handed on (it will be republished later).
  virtual bool data(const DataEvent& e) = 0;
  virtual void downlink(const std::string& node, std::uint32_t radio_id, const std::string& dev_eui,
                        const std::vector<std::uint8_t>& frame) = 0;
};

struct BridgeParams {
  std::string node_prefix{"node-"};
  double republish_s{5.0};
  std::size_t republish_batch{64};
  std::string required_acker;  // empty: any acker
  double retention_s{7 * 86400.0};
};

struct BridgeCounters {
  std::uint64_t frames_ok{0};
  std::uint64_t frames_bad{0};
  std::map<std::string, std::uint64_t> bad_by_reason;  // decode error name, "bad json", ...
  std::uint64_t frames_duplicate{0};
  std::uint64_t records_new{0};
  std::uint64_t records_duplicate{0};
  std::uint64_t data_published{0};
  std::uint64_t data_republished{0};
  std::uint64_t acks_received{0};
  std::uint64_t acks_ignored{0};
  std::uint64_t downlinks_sent{0};
  std::uint64_t store_failures{0};  // store reads/commits that failed (disk full, read-only): nothing kept or acked
};

class BridgeCore {
 public:
  BridgeCore(BridgeParams params, BridgeStore& store, BridgeOutputs& out);

  void on_uplink(const std::uint8_t* data, std::size_t size, const RxMeta& meta, std::int64_t now_ns);
  void on_ack(const std::string& node, std::uint32_t chunk_id, std::uint32_t last_record_id,
              const std::string& acker_id, std::int64_t now_ns);
  // Something arrived that was not even a frame (bad JSON, bad modem line): counted and logged.
  void reject(const std::string& reason, const std::string& detail);
  void tick(std::int64_t now_ns);

  const BridgeCounters& counters() const { return counters_; }
  std::string node_name(std::uint32_t radio_id) const;
  // Inverse of node_name; false for a name not of this bridge's form.
  bool radio_id_of(const std::string& node, std::uint32_t& radio_id) const;

 private:
  struct NodeLink {
    bool seen{false};
    std::uint16_t last_seq{0};
    double loss_ratio{0.0};
    std::int64_t last_charge_ns{0};
    std::deque<std::pair<std::uint16_t, std::uint16_t>> recent;  // (seq, crc) of recent frames
    std::string dev_eui;
  };
  void send_acks(const std::string& node, std::uint32_t radio_id, const std::vector<std::uint32_t>& ids);
  bool publish(const std::string& node, std::uint32_t chunk_id, const std::vector<radio::StoredReading>& r,
               std::int64_t now_ns);
  void count_bad(const std::string& reason, const std::string& detail);
  // Runs one store step; a failure (the commit rolled back) is counted and logged, and the caller
  // drops the frame or ack: unacknowledged, the node sends the data again, and the fleet's ack
  // comes again with the next republish.
  // Only a write that succeeds ends a failing spell (reads still work on a full disk).
  bool with_store(const char* what, bool write, const std::function<void()>& step);
  bool store_failing_{false};
  std::map<std::string, std::int64_t> store_warned_ns_;  // per step, for the throttle

  BridgeParams params_;
  BridgeStore& store_;
  BridgeOutputs& out_;
  BridgeCounters counters_;
  std::map<std::uint32_t, NodeLink> links_;
  std::map<std::pair<std::string, std::uint32_t>, std::int64_t> published_ns_;
  std::map<std::string, std::int64_t> last_log_ns_;
  std::int64_t last_republish_ns_{0};
  std::int64_t last_prune_ns_{0};
  std::uint16_t downlink_seq_{0};
};

}  // namespace ipt::bridge
