#include "ipt/bridge/bridge_store.hpp"

namespace ipt::bridge {

BridgeStore::BridgeStore(const std::string& path) : db_(path) {
  db_.exec(
      "CREATE TABLE IF NOT EXISTS records(node TEXT NOT NULL, record_id INTEGER NOT NULL, "
      "chunk_id INTEGER NOT NULL, taken_s INTEGER NOT NULL, vwc INTEGER NOT NULL, "
      "temperature INTEGER NOT NULL, conductivity INTEGER NOT NULL, received_ns INTEGER NOT NULL, "
      "acked_ns INTEGER NOT NULL DEFAULT 0, PRIMARY KEY(node, record_id))");
  db_.exec("CREATE INDEX IF NOT EXISTS records_pending ON records(acked_ns, node, chunk_id)");
  db_.exec("CREATE TABLE IF NOT EXISTS nodes(node TEXT PRIMARY KEY, radio_id INTEGER, dev_eui TEXT)");
}

std::vector<std::uint32_t> BridgeStore::insert(const std::string& node, std::uint32_t chunk_id,
                                               const std::vector<radio::StoredReading>& records,
                                               std::int64_t now_ns) {
  std::vector<std::uint32_t> fresh;
  Transaction tx(db_);
  Statement st(db_,
               "INSERT OR IGNORE INTO records(node, record_id, chunk_id, taken_s, vwc, temperature, "
               "conductivity, received_ns) VALUES(?,?,?,?,?,?,?,?)");
  for (const auto& r : records) {
    st.bind(1, node).bind(2, std::int64_t{r.record_id}).bind(3, std::int64_t{chunk_id});
    st.bind(4, std::int64_t{r.taken_time_s}).bind(5, std::int64_t{r.codes.vwc});
    st.bind(6, std::int64_t{r.codes.temperature}).bind(7, std::int64_t{r.codes.conductivity});
    st.bind(8, now_ns);
    if (st.run() > 0) fresh.push_back(r.record_id);
  }
  tx.commit();
  return fresh;
}

std::vector<std::uint32_t> BridgeStore::acked_in(const std::string& node, std::uint32_t first,
                                                 std::uint32_t last) {
  Statement st(db_,
               "SELECT record_id FROM records WHERE node=? AND record_id BETWEEN ? AND ? AND acked_ns>0 "
               "ORDER BY record_id");
  st.bind(1, node).bind(2, std::int64_t{first}).bind(3, std::int64_t{last});
  std::vector<std::uint32_t> ids;
  while (st.step()) ids.push_back(static_cast<std::uint32_t>(st.col_int(0)));
  return ids;
}

std::vector<std::uint32_t> BridgeStore::acknowledge(const std::string& node, std::uint32_t chunk_id,
                                                    std::uint32_t last_record_id, std::int64_t now_ns) {
  Transaction tx(db_);
  Statement up(db_,
               "UPDATE records SET acked_ns=? WHERE node=? AND chunk_id=? AND record_id<=? AND acked_ns=0");
  up.bind(1, now_ns).bind(2, node).bind(3, std::int64_t{chunk_id}).bind(4, std::int64_t{last_record_id});
  up.run();
  Statement sel(db_,
                "SELECT record_id FROM records WHERE node=? AND chunk_id=? AND record_id<=? AND acked_ns>0 "
                "ORDER BY record_id");
  sel.bind(1, node).bind(2, std::int64_t{chunk_id}).bind(3, std::int64_t{last_record_id});
  std::vector<std::uint32_t> ids;
  while (sel.step()) ids.push_back(static_cast<std::uint32_t>(sel.col_int(0)));
  tx.commit();
  return ids;
}

std::vector<PendingChunk> BridgeStore::pending(std::size_t limit) {
  Statement st(db_,
               "SELECT node, chunk_id, record_id, taken_s, vwc, temperature, conductivity FROM records "
               "WHERE acked_ns=0 ORDER BY node, chunk_id, record_id");
  std::vector<PendingChunk> out;
  while (st.step()) {
    const std::string node = st.col_text(0);
    const auto chunk = static_cast<std::uint32_t>(st.col_int(1));
    if (out.empty() || out.back().node != node || out.back().chunk_id != chunk) {
      if (out.size() == limit) {
        st.reset();
        break;
      }
      out.push_back({node, chunk, {}});
    }
    radio::StoredReading r;
    r.record_id = static_cast<std::uint32_t>(st.col_int(2));
    r.taken_time_s = static_cast<std::uint32_t>(st.col_int(3));
    r.codes = {static_cast<std::uint16_t>(st.col_int(4)), static_cast<std::uint16_t>(st.col_int(5)),
               static_cast<std::uint16_t>(st.col_int(6))};
    out.back().records.push_back(r);
  }
  return out;
}

std::size_t BridgeStore::unacked_count() {
  Statement st(db_, "SELECT COUNT(*) FROM records WHERE acked_ns=0");
  std::size_t n = 0;
  if (st.step()) {
    n = static_cast<std::size_t>(st.col_int(0));
    st.reset();
  }
  return n;
}

std::size_t BridgeStore::total_count() {
  Statement st(db_, "SELECT COUNT(*) FROM records");
  std::size_t n = 0;
  if (st.step()) {
    n = static_cast<std::size_t>(st.col_int(0));
    st.reset();
  }
  return n;
}

std::size_t BridgeStore::prune(std::int64_t acked_before_ns) {
  Statement st(db_, "DELETE FROM records WHERE acked_ns>0 AND acked_ns<?");
  st.bind(1, acked_before_ns);
  return static_cast<std::size_t>(st.run());
}

void BridgeStore::remember_node(const std::string& node, std::uint32_t radio_id, const std::string& dev_eui) {
  Statement st(db_,
               "INSERT INTO nodes(node, radio_id, dev_eui) VALUES(?,?,?) ON CONFLICT(node) DO UPDATE SET "
               "radio_id=excluded.radio_id, dev_eui=CASE WHEN excluded.dev_eui<>'' THEN excluded.dev_eui "
               "ELSE nodes.dev_eui END");
  st.bind(1, node).bind(2, std::int64_t{radio_id}).bind(3, dev_eui);
  st.run();
}

std::optional<std::string> BridgeStore::dev_eui(const std::string& node) {
  Statement st(db_, "SELECT dev_eui FROM nodes WHERE node=?");
  st.bind(1, node);
  if (!st.step()) return std::nullopt;
  std::string eui = st.col_text(0);
  st.reset();
  return eui;
}

}  // namespace ipt::bridge
