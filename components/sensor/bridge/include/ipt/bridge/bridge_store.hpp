// The bridge's custody store (SQLite): every reading received from a node stays here until the
// fleet side acknowledges it (NodeDataAck), so a bridge restart, a DDS outage or a lost sample
// loses nothing; (node, record_id) is the primary key, so a duplicate frame adds nothing.
// Acknowledged rows are kept for `retention` (to answer a node that resends a chunk whose ack it
// lost) and then pruned, so the file does not grow without bound.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ipt/bridge/sqlite.hpp"
#include "ipt/radio/frame.hpp"

namespace ipt::bridge {

struct PendingChunk {
  std::string node;
  std::uint32_t chunk_id{0};
  std::vector<radio::StoredReading> records;  // unacknowledged ones only
};

class BridgeStore {
 public:
  explicit BridgeStore(const std::string& path);

  // Inserts the readings not seen before under `chunk_id`; returns the ids that were new.
  std::vector<std::uint32_t> insert(const std::string& node, std::uint32_t chunk_id,
                                    const std::vector<radio::StoredReading>& records, std::int64_t now_ns);
  // Ids in [first, last] already acknowledged downstream.
  std::vector<std::uint32_t> acked_in(const std::string& node, std::uint32_t first, std::uint32_t last);
  // Marks the chunk's readings up to last_record_id acknowledged; returns every acknowledged id of
  // that chunk up to last_record_id (also those acknowledged before: a repeated ack re-sends).
  std::vector<std::uint32_t> acknowledge(const std::string& node, std::uint32_t chunk_id,
                                         std::uint32_t last_record_id, std::int64_t now_ns);
  // Chunks with unacknowledged readings, oldest first, at most `limit`.
  std::vector<PendingChunk> pending(std::size_t limit);
  std::size_t unacked_count();
  std::size_t total_count();
  std::size_t prune(std::int64_t acked_before_ns);

  void remember_node(const std::string& node, std::uint32_t radio_id, const std::string& dev_eui);
  std::optional<std::string> dev_eui(const std::string& node);
  // `PRAGMA name` on the store's connection (tests check synchronous = 2, FULL).
  std::int64_t pragma(const std::string& name) { return db_.pragma(name); }

 private:
  Database db_;
};

}  // namespace ipt::bridge
