#include "ipt/node_sim/sim_node.hpp"

#include <spdlog/spdlog.h>

#include <cmath>

namespace ipt::node_sim {

SimNode::SimNode(RadioParams radio, UploadParams upload, BatteryParams battery,
                 double reading_interval_s, NodeStore& store)
    : radio_(radio),
      upload_(upload),
      battery_(battery, store.state_of_charge()),
      reading_interval_s_(reading_interval_s),
      store_(store),
      up_channel_(radio.uplink),
      down_channel_(radio.downlink) {}

bool SimNode::covered(std::uint32_t id) const {
  auto it = in_flight_.upper_bound(id);
  if (it == in_flight_.begin()) return false;
  --it;
  return id >= it->first && id <= it->second.last;
}

std::vector<radio::StoredReading> SimNode::next_chunk() const {
  std::vector<radio::StoredReading> out;
  for (const auto& [id, r] : store_.records()) {
    if (covered(id)) {
      if (!out.empty()) break;
      continue;
    }
    if (!out.empty() && !radio::can_follow(out.back(), r)) break;
    out.push_back(r);
    if (out.size() == radio::kMaxChunkRecords) break;
  }
  return out;
}

std::vector<radio::StoredReading> SimNode::chunk_at(std::uint32_t first, std::uint32_t last) const {
  std::vector<radio::StoredReading> out;
  const auto& recs = store_.records();
  for (auto it = recs.lower_bound(first); it != recs.end() && it->first <= last; ++it) {
    if (!out.empty() && !radio::can_follow(out.back(), it->second)) break;
    out.push_back(it->second);
  }
  return out;
}

std::vector<std::uint8_t> SimNode::status_frame(std::uint32_t f_cnt) {
  radio::StatusReport s;
  s.battery_mv = static_cast<std::uint16_t>(std::lround(battery_.voltage_v() * 1000.0));
  s.rectified_mv = static_cast<std::uint16_t>(std::lround(std::clamp(rect_v_, 0.0, 65.535) * 1000.0));
  s.soc_half_pct = static_cast<std::uint8_t>(std::lround(battery_.soc() * 200.0));
  s.charging = charge_w_ > 0.0;
  s.brownout = battery_.brownout();
  s.stored_records = static_cast<std::uint32_t>(store_.records().size());
  s.oldest_record_id = store_.records().empty() ? 0 : store_.records().begin()->first;
  return radio::encode(radio::Frame{store_.node_id(), static_cast<std::uint16_t>(f_cnt), s});
}

std::vector<SimNode::Uplink> SimNode::step(double now_s, std::uint32_t unix_s,
                                           double rectified_voltage_v, std::mt19937_64& rng) {
  std::vector<Uplink> out;
  const double dt = last_step_s_ < 0.0 ? 0.0 : std::max(0.0, now_s - last_step_s_);
  last_step_s_ = now_s;
  rect_v_ = rectified_voltage_v;
  charge_w_ = battery_.step(dt, rectified_voltage_v);

  bool dirty = false;
  while (store_.last_reading_s() + reading_interval_s_ <= unix_s) {
    store_.take_reading(static_cast<std::uint32_t>(store_.last_reading_s() + reading_interval_s_), rng);
    dirty = true;
  }
  if (now_s - last_soc_save_s_ > 30.0) dirty = true;

  if (!battery_.brownout() && now_s >= next_tx_s_) {
    std::vector<std::uint8_t> frame;
    const std::uint32_t f_cnt = store_.next_sequence();
    const auto seq16 = static_cast<std::uint16_t>(f_cnt);
    const bool upload_ok = rect_v_ >= upload_.min_rectified_voltage_v;
    if (now_s - last_status_s_ >= upload_.report_period_s) {
      frame = status_frame(f_cnt);
      last_status_s_ = now_s;
      ++stats_.status_sent;
    } else if (upload_ok) {
      // Retransmit the oldest timed-out chunk first, else open a new one within the window.
      for (auto& [first, f] : in_flight_) {
        if (now_s - f.sent_s < upload_.ack_timeout_s) continue;
        auto recs = chunk_at(first, f.last);
        if (recs.empty()) continue;
        f.sent_s = now_s;
        ++f.tries;
        ++stats_.chunk_retries;
        spdlog::debug("node {}: chunk {} unacknowledged after {:.1f} s, try {}", store_.node_id(), first,
                      upload_.ack_timeout_s, f.tries);
        radio::DataChunk c{std::move(recs)};
        frame = radio::encode(radio::Frame{store_.node_id(), seq16, c});
        break;
      }
      if (frame.empty() && in_flight_.size() < upload_.window_chunks) {
        auto recs = next_chunk();
        if (!recs.empty()) {
          in_flight_[recs.front().record_id] = InFlight{recs.back().record_id, now_s, 1};
          radio::DataChunk c{std::move(recs)};
          frame = radio::encode(radio::Frame{store_.node_id(), seq16, c});
        }
      }
      if (!frame.empty()) ++stats_.chunks_sent;
    }
    if (!frame.empty()) {
      const double airtime = radio::lora_time_on_air_s(frame.size() + radio_.phy_overhead_bytes, radio_.lora);
      // The regulatory off-time: airtime * (1/duty - 1) after the end of the transmission.
      next_tx_s_ = now_s + airtime / std::max(radio_.duty_cycle, 1e-6);
      battery_.spend_tx(airtime);
      stats_.airtime_s += airtime;
      ++stats_.frames_sent;
      store_.take_sequence();
      dirty = true;  // the sequence counter moved
      std::normal_distribution<double> n(0.0, 1.0);
      const bool lost = up_channel_.lose(rng);
      const double fade = up_channel_.bad() ? radio_.bad_state_fade_db : 0.0;
      Uplink u{frame, radio_.rssi_dbm - fade + 2.0 * n(rng), radio_.snr_db - fade + 1.0 * n(rng), f_cnt};
      std::uniform_real_distribution<double> uni(0.0, 1.0);
      const bool dup = uni(rng) < radio_.duplicate_probability;
      if (uni(rng) < radio_.corrupt_probability) {
        u.bytes[std::uniform_int_distribution<std::size_t>(0, u.bytes.size() - 1)(rng)] ^= 0x5A;
      }
      spdlog::debug("node {}: uplink {} ({} bytes, {:.3f} s on air){}", store_.node_id(), f_cnt, frame.size(),
                    airtime, lost ? " lost" : "");
      if (lost) {
        ++stats_.frames_lost;
      } else {
        out.push_back(u);
        if (dup) out.push_back(u);
      }
    }
  }
  if (dirty) {
    store_.set_state_of_charge(battery_.soc());
    store_.save();
    last_soc_save_s_ = now_s;
  }
  return out;
}

void SimNode::on_downlink(const std::vector<std::uint8_t>& bytes, std::mt19937_64& rng) {
  if (down_channel_.lose(rng)) {
    ++stats_.downlinks_lost;
    spdlog::debug("node {}: downlink lost on the radio", store_.node_id());
    return;
  }
  radio::Frame f;
  const auto r = radio::decode(bytes, f);
  if (!r.ok() || f.node_id != store_.node_id() || f.kind() != radio::PayloadKind::kAck) {
    ++stats_.downlinks_rejected;
    spdlog::warn("node {}: downlink rejected: {}", store_.node_id(),
                 r.ok() ? "not an ack for this node" : r.message);
    return;
  }
  ++stats_.downlinks_received;
  const auto& ack = std::get<radio::Ack>(f.payload);
  const std::size_t n = store_.remove_range(ack.first_record_id, ack.last_record_id);
  spdlog::debug("node {}: ack {}..{} removes {} readings", store_.node_id(), ack.first_record_id,
                ack.last_record_id, n);
  for (auto it = in_flight_.begin(); it != in_flight_.end();) {
    // Any overlap ends the chunk's flight: what is left of it is chunked again.
    const bool overlap = it->first <= ack.last_record_id && it->second.last >= ack.first_record_id;
    it = overlap ? in_flight_.erase(it) : std::next(it);
  }
  if (n > 0) {
    stats_.records_acked += n;
    store_.set_state_of_charge(battery_.soc());
    store_.save();  // deleted only now, and durably, before anything else happens
  }
}

}  // namespace ipt::node_sim
