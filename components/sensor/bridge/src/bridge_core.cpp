#include "ipt/bridge/bridge_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace ipt::bridge {
namespace {
constexpr std::int64_t kNsPerS = 1000000000;
constexpr std::size_t kRecentFrames = 32;
constexpr double kLossAlpha = 0.05;  // EWMA weight per expected frame (~20-frame memory)
}  // namespace

BridgeCore::BridgeCore(BridgeParams params, BridgeStore& store, BridgeOutputs& out)
    : params_(std::move(params)), store_(store), out_(out) {}

std::string BridgeCore::node_name(std::uint32_t radio_id) const {
  return params_.node_prefix + std::to_string(radio_id);
}

bool BridgeCore::radio_id_of(const std::string& node, std::uint32_t& radio_id) const {
  if (node.size() <= params_.node_prefix.size() || node.compare(0, params_.node_prefix.size(), params_.node_prefix) != 0) {
    return false;
  }
  const std::string digits = node.substr(params_.node_prefix.size());
  if (digits.size() > 10 || digits.find_first_not_of("0123456789") != std::string::npos) return false;
  const unsigned long long v = std::stoull(digits);
  if (v > 0xFFFFFFFFull) return false;
  radio_id = static_cast<std::uint32_t>(v);
  return true;
}

void BridgeCore::count_bad(const std::string& reason, const std::string& detail) {
  ++counters_.frames_bad;
  const auto n = ++counters_.bad_by_reason[reason];
  // Throttled: a noisy modem or a wrong integration repeats at radio rate.
  const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now().time_since_epoch()).count();
  auto& last = last_log_ns_[reason];
  if (now - last > kNsPerS) {
    last = now;
    spdlog::warn("bridge: rejected input ({}, {} so far): {}", reason, n, detail);
  }
}

void BridgeCore::reject(const std::string& reason, const std::string& detail) { count_bad(reason, detail); }

bool BridgeCore::with_store(const char* what, bool write, const std::function<void()>& step) {
  try {
    step();
  } catch (const std::runtime_error& e) {
    ++counters_.store_failures;
    const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::steady_clock::now().time_since_epoch()).count();
    auto& warned = store_warned_ns_[what];
    if (!store_failing_ || warned == 0 || now - warned > 10 * kNsPerS) {
      warned = now;
      spdlog::error("bridge: store failing ({} so far) while {}: {}; nothing of it was kept or acknowledged (the node "
                    "sends it again)", counters_.store_failures, what, e.what());
    }
    store_failing_ = true;
    return false;
  }
  if (store_failing_ && write) {
    store_failing_ = false;
    store_warned_ns_.clear();
    spdlog::info("bridge: store works again ({} failed steps before)", counters_.store_failures);
  }
  return true;
}

void BridgeCore::on_uplink(const std::uint8_t* data, std::size_t size, const RxMeta& meta, std::int64_t now_ns) {
  radio::Frame f;
  const auto r = radio::decode(data, size, f);
  if (!r.ok()) {
    count_bad(radio::to_string(r.error), r.message);
    return;
  }
  if (f.kind() == radio::PayloadKind::kAck) {
    count_bad("ack on uplink", "node " + std::to_string(f.node_id) + " sent an ack frame");
    return;
  }
  const std::string node = node_name(f.node_id);
  NodeLink& link = links_[f.node_id];
  const std::uint16_t crc = static_cast<std::uint16_t>((data[size - 2] << 8) | data[size - 1]);
  for (const auto& [seq, c] : link.recent) {
    if (seq == f.sequence && c == crc) {
      ++counters_.frames_duplicate;  // same frame again (two gateways, modem retry): harmless
      return;
    }
  }
  link.recent.emplace_back(f.sequence, crc);
  if (link.recent.size() > kRecentFrames) link.recent.pop_front();
  // Loss estimate from sequence gaps; a jump back or a huge gap is a node reboot, not loss.
  if (link.seen) {
    const std::uint16_t gap = static_cast<std::uint16_t>(f.sequence - link.last_seq);
    if (gap >= 1 && gap < 1000) {
      for (std::uint16_t i = 1; i < gap; ++i) link.loss_ratio += kLossAlpha * (1.0 - link.loss_ratio);
      link.loss_ratio += kLossAlpha * (0.0 - link.loss_ratio);
      link.last_seq = f.sequence;
    } else if (gap >= 1000) {
      link.last_seq = f.sequence;
    }
  } else {
    link.seen = true;
    link.last_seq = f.sequence;
  }
  if (link.dev_eui.empty() || (!meta.dev_eui.empty() && meta.dev_eui != link.dev_eui)) {
    if (with_store("remembering the node", true, [&] { store_.remember_node(node, f.node_id, meta.dev_eui); })) {
      link.dev_eui = meta.dev_eui.empty() ? "-" : meta.dev_eui;
    }
  }
  ++counters_.frames_ok;

  if (const auto* s = std::get_if<radio::StatusReport>(&f.payload)) {
    if (s->charging) link.last_charge_ns = now_ns;
    StatusEvent e{node, f.node_id, f.sequence, *s, meta, link.loss_ratio, now_ns, link.last_charge_ns};
    out_.status(e);
    return;
  }
  const auto& chunk = std::get<radio::DataChunk>(f.payload);
  const std::uint32_t chunk_id = chunk.first_record_id();
  std::vector<std::uint32_t> fresh, acked;
  if (!with_store("storing a data chunk", true, [&] {
        fresh = store_.insert(node, chunk_id, chunk.records, now_ns);
        // The fleet may already hold some of these (the node lost our ack): ack them again now.
        acked = store_.acked_in(node, chunk.first_record_id(), chunk.last_record_id());
      })) {
    return;
  }
  counters_.records_new += fresh.size();
  counters_.records_duplicate += chunk.records.size() - fresh.size();
  spdlog::debug("bridge: {} chunk {} with {} readings, {} new", node, chunk_id, chunk.records.size(), fresh.size());
  if (!acked.empty()) send_acks(node, f.node_id, acked);
  if (!fresh.empty()) {
    std::vector<radio::StoredReading> recs;
    for (const auto& rec : chunk.records) {
      if (std::find(fresh.begin(), fresh.end(), rec.record_id) != fresh.end()) recs.push_back(rec);
    }
    if (publish(node, chunk_id, recs, now_ns)) ++counters_.data_published;
  }
}

bool BridgeCore::publish(const std::string& node, std::uint32_t chunk_id,
                         const std::vector<radio::StoredReading>& r, std::int64_t now_ns) {
  published_ns_[{node, chunk_id}] = now_ns;
  return out_.data(DataEvent{node, chunk_id, r});
}

void BridgeCore::send_acks(const std::string& node, std::uint32_t radio_id, const std::vector<std::uint32_t>& ids) {
  const auto eui = store_.dev_eui(node).value_or("");
  std::size_t i = 0;
  while (i < ids.size()) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    radio::Frame f{radio_id, downlink_seq_++, radio::Ack{ids[i], ids[j]}};
    out_.downlink(node, radio_id, eui, radio::encode(f));
    ++counters_.downlinks_sent;
    i = j + 1;
  }
}

void BridgeCore::on_ack(const std::string& node, std::uint32_t chunk_id, std::uint32_t last_record_id,
                        const std::string& acker_id, std::int64_t now_ns) {
  std::uint32_t radio_id = 0;
  if (!radio_id_of(node, radio_id)) {
    ++counters_.acks_ignored;
    return;  // another bridge's node
  }
  if (!params_.required_acker.empty() && acker_id != params_.required_acker) {
    ++counters_.acks_ignored;
    spdlog::debug("bridge: ack for {} chunk {} from '{}' ignored (waiting for '{}')", node, chunk_id,
                  acker_id, params_.required_acker);
    return;
  }
  ++counters_.acks_received;
  std::vector<std::uint32_t> ids;
  if (!with_store("recording the fleet's ack", true, [&] { ids = store_.acknowledge(node, chunk_id, last_record_id, now_ns); })) {
    return;  // not acked down: the next republish brings the fleet's ack again
  }
  if (ids.empty()) {
    ++counters_.acks_ignored;
    return;
  }
  published_ns_.erase({node, chunk_id});
  spdlog::debug("bridge: {} chunk {} acknowledged by '{}': {} readings acked down", node, chunk_id, acker_id,
                ids.size());
  send_acks(node, radio_id, ids);
}

void BridgeCore::tick(std::int64_t now_ns) {
  const auto period_ns = static_cast<std::int64_t>(params_.republish_s * kNsPerS);
  if (now_ns - last_republish_ns_ >= period_ns / 2) {
    last_republish_ns_ = now_ns;
    std::size_t sent = 0;
    std::vector<PendingChunk> pending;
    with_store("reading the unacknowledged chunks", false, [&] { pending = store_.pending(params_.republish_batch * 4); });
    for (const auto& p : pending) {
      auto it = published_ns_.find({p.node, p.chunk_id});
      if (it != published_ns_.end() && now_ns - it->second < period_ns) continue;
      if (publish(p.node, p.chunk_id, p.records, now_ns)) ++counters_.data_republished;
      if (++sent >= params_.republish_batch) break;
    }
  }
  if (now_ns - last_prune_ns_ > 3600 * kNsPerS) {
    last_prune_ns_ = now_ns;
    std::size_t n = 0;
    with_store("pruning", true, [&] { n = store_.prune(now_ns - static_cast<std::int64_t>(params_.retention_s * kNsPerS)); });
    if (n > 0) spdlog::info("bridge: pruned {} acknowledged readings older than {} s", n, params_.retention_s);
    for (auto it = published_ns_.begin(); it != published_ns_.end();) {
      it = now_ns - it->second > 10 * period_ns ? published_ns_.erase(it) : std::next(it);
    }
  }
}

}  // namespace ipt::bridge
