#include "ipt/sensor/measurement_desk.hpp"

#include <fmt/format.h>

#include <cmath>

namespace ipt::sensor {

MeasurementDesk::MeasurementDesk(DeskParams params) : p_(params) {}

void MeasurementDesk::cache(const Answer& a) {
  if (cache_.count(a.request_id) == 0) cache_order_.push_back(a.request_id);
  cache_[a.request_id] = a;
  while (cache_order_.size() > p_.cache_size) {
    cache_.erase(cache_order_.front());
    cache_order_.pop_front();
  }
}

std::vector<Answer> MeasurementDesk::on_request(const Request& req, std::int64_t now_ns) {
  std::vector<Answer> out;
  if (auto it = cache_.find(req.request_id); it != cache_.end()) {
    out.push_back(it->second);  // duplicate of an answered request: answer again
    return out;
  }
  for (const Pending& p : pending_) {
    if (p.req.request_id == req.request_id) return out;  // duplicate of one still collecting
  }
  if (!(req.window_s > 0.0) || req.window_s > p_.max_window_s) {
    Answer a;
    a.vehicle_id = req.vehicle_id;
    a.request_id = req.request_id;
    a.status = AnswerStatus::kRejected;
    a.pose_x_m = req.pose_x_m;
    a.pose_y_m = req.pose_y_m;
    a.error_text = fmt::format("window_s {} outside (0, {}] s", req.window_s, p_.max_window_s);
    cache(a);
    out.push_back(a);
    return out;
  }
  pending_.push_back({req, now_ns, now_ns + static_cast<std::int64_t>(req.window_s * 1e9), {}});
  return out;
}

std::optional<std::int64_t> MeasurementDesk::next_deadline_ns() const {
  std::optional<std::int64_t> t;
  for (const Pending& p : pending_) {
    if (!t || p.end_ns < *t) t = p.end_ns;
  }
  return t;
}

void MeasurementDesk::on_sample(double value, std::int64_t time_ns) {
  for (Pending& p : pending_) {
    if (time_ns >= p.start_ns && time_ns <= p.end_ns) p.values.push_back(value);
  }
}

std::vector<Answer> MeasurementDesk::poll(std::int64_t now_ns) {
  std::vector<Answer> out;
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (now_ns < it->end_ns) {
      ++it;
      continue;
    }
    Answer a;
    a.vehicle_id = it->req.vehicle_id;
    a.request_id = it->req.request_id;
    a.pose_x_m = it->req.pose_x_m;
    a.pose_y_m = it->req.pose_y_m;
    const std::vector<double>& v = it->values;
    a.sample_count = static_cast<std::uint32_t>(v.size());
    if (v.size() < p_.min_samples) {
      a.status = AnswerStatus::kUnavailable;
      a.error_text = fmt::format("{} fresh samples in {} s (need {}){}{}", v.size(), it->req.window_s,
                                 p_.min_samples, last_error_.empty() ? "" : ": ", last_error_);
    } else {
      double mean = 0;
      for (double x : v) mean += x;
      mean /= static_cast<double>(v.size());
      double ss = 0;
      for (double x : v) ss += (x - mean) * (x - mean);
      a.status = AnswerStatus::kOk;
      a.value = mean;
      a.stddev = std::sqrt(ss / static_cast<double>(v.size() - 1));
    }
    // UNAVAILABLE is not cached: a retry of the same id measures again (the source may be back).
    if (a.status == AnswerStatus::kOk) cache(a);
    out.push_back(a);
    it = pending_.erase(it);
  }
  return out;
}

}  // namespace ipt::sensor
