// The node's flash: soil readings not yet acknowledged, plus the counters that must survive a
// reboot (next record id, next frame sequence, battery charge). Persisted as a small text file,
// replaced atomically (write temp, fsync, rename, fsync dir) on every change that matters, so a
// kill at any instant leaves either the old or the new state, never a torn one.
//
// File format (one item a line): "ipt-node-store 1", then "key value" lines (node_id,
// next_record_id, next_sequence, state_of_charge, last_reading_s), then one
// "R <id> <taken_s> <vwc> <temperature> <conductivity>" line per stored reading.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>

#include "ipt/radio/frame.hpp"

namespace ipt::node_sim {

struct SeedParams {
  double history_days{90.0};    // months of readings on the node at first start
  double interval_s{21600.0};   // one reading every 6 h (also the live cadence)
  double initial_soc{0.3};
};

class NodeStore {
 public:
  // Loads `path`; when it does not exist, seeds `history_days` of readings ending at
  // `now_unix_s` from `rng` and saves. Throws std::runtime_error on an unreadable or foreign file
  // (node_id mismatch), naming the file and line.
  static NodeStore open(const std::string& path, std::uint32_t node_id, const SeedParams& seed,
                        std::uint32_t now_unix_s, std::mt19937_64& rng);

  const std::map<std::uint32_t, radio::StoredReading>& records() const { return records_; }
  std::uint32_t node_id() const { return node_id_; }
  std::uint32_t next_record_id() const { return next_record_id_; }
  std::uint32_t last_reading_s() const { return last_reading_s_; }

  // Takes a new reading at `unix_s` (rounded down to the minute) from the seasonal soil model.
  void take_reading(std::uint32_t unix_s, std::mt19937_64& rng);
  // Deletes readings in [first, last]; returns how many were deleted.
  std::size_t remove_range(std::uint32_t first, std::uint32_t last);

  // The 32-bit uplink counter (LoRaWAN fCnt); frames carry its low 16 bits.
  std::uint32_t next_sequence() const { return next_sequence_; }
  std::uint32_t take_sequence() { return next_sequence_++; }
  double state_of_charge() const { return soc_; }
  void set_state_of_charge(double soc) { soc_ = soc; }

  void save() const;
  const std::string& path() const { return path_; }

  // The twin's ledger (for tests and audits; a real node has none): every reading the node ever
  // created, appended as the store's own "R ..." line once the store holding it is on disk, so a
  // kill at any instant loses no line (a restart appends what the store has beyond the ledger's
  // last id). "" = off. Throws std::runtime_error when the file cannot be read or written.
  void set_ledger(const std::string& path);

 private:
  NodeStore() = default;
  std::string path_;
  std::uint32_t node_id_{0};
  std::uint32_t next_record_id_{1};
  std::uint32_t next_sequence_{0};
  std::uint32_t last_reading_s_{0};
  double soc_{0.3};
  double vwc_state_{0.25};  // random-walk state of the soil model (not persisted: cosmetic)
  std::map<std::uint32_t, radio::StoredReading> records_;
  std::string ledger_path_;
  mutable std::uint32_t ledger_last_id_{0};  // highest record id in the ledger
  void append_ledger() const;
};

}  // namespace ipt::node_sim
