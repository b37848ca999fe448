#include "ipt/bridge/voltage_desk.hpp"

#include <cmath>
#include <cstdio>

namespace ipt::bridge {
namespace {
constexpr std::size_t kCacheSize = 256;
}

bool VoltageDesk::on_request(const VoltageRequest& r, double now_s, VoltageAnswer& cached) {
  const auto key = std::make_pair(r.vehicle_id, r.request_id);
  if (auto it = cache_.find(key); it != cache_.end()) {
    cached = it->second;
    return true;
  }
  if (pending_.count(key) == 0) pending_[key] = Pending{r, now_s, {}};
  return false;
}

void VoltageDesk::on_report(const std::string& node_id, double rectified_voltage_v, double) {
  for (auto& [key, p] : pending_) {
    if (p.request.node_id == node_id) p.values.push_back(rectified_voltage_v);
  }
}

std::vector<VoltageAnswer> VoltageDesk::poll(double now_s) {
  std::vector<VoltageAnswer> out;
  for (auto it = pending_.begin(); it != pending_.end();) {
    const Pending& p = it->second;
    const double age = now_s - p.start_s;
    const bool enough = age >= p.request.window_s && p.values.size() >= min_samples_;
    if (!enough && age < std::max(max_wait_s_, p.request.window_s)) {
      ++it;
      continue;
    }
    VoltageAnswer a;
    a.request = p.request;
    a.count = static_cast<std::uint32_t>(p.values.size());
    if (p.values.empty()) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "no V_Rout report from %s within %.1f s", p.request.node_id.c_str(),
                    std::max(max_wait_s_, p.request.window_s));
      a.error_text = buf;
    } else {
      double sum = 0.0;
      for (double v : p.values) sum += v;
      a.mean_v = sum / p.values.size();
      double ss = 0.0;
      for (double v : p.values) ss += (v - a.mean_v) * (v - a.mean_v);
      a.stddev_v = p.values.size() > 1 ? std::sqrt(ss / (p.values.size() - 1)) : 0.0;
      a.ok = true;
    }
    cache_[it->first] = a;
    cache_order_.push_back(it->first);
    if (cache_order_.size() > kCacheSize) {
      cache_.erase(cache_order_.front());
      cache_order_.erase(cache_order_.begin());
    }
    out.push_back(a);
    it = pending_.erase(it);
  }
  return out;
}

}  // namespace ipt::bridge
