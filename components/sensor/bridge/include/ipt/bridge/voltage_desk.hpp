// Answers MeasurementRequest(kind = SIGNAL_RECTIFIED_VOLTAGE) from the node's V_Rout reports, with
// no DDS: the mean and sample standard deviation of the reports that arrive AFTER the request
// (never a value measured before the gantry settled), over at least window_s and until at least
// min_samples reports came, but no longer than max_wait_s (the radio reports every few seconds;
// a silent node gives MEASUREMENT_UNAVAILABLE with the reason). A repeated request_id is answered
// again from the cache, so a requester's retry is harmless.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace ipt::bridge {

struct VoltageRequest {
  std::string vehicle_id;
  std::uint64_t request_id{0};
  std::string node_id;
  double pose_x_m{0.0}, pose_y_m{0.0};
  double window_s{0.0};
};

struct VoltageAnswer {
  VoltageRequest request;
  bool ok{false};
  double mean_v{0.0};
  double stddev_v{0.0};
  std::uint32_t count{0};
  std::string error_text;
};

class VoltageDesk {
 public:
  VoltageDesk(double max_wait_s, std::uint32_t min_samples) : max_wait_s_(max_wait_s), min_samples_(min_samples) {}

  // Returns a cached answer at once for a repeated request_id (true), else starts collecting.
  bool on_request(const VoltageRequest& r, double now_s, VoltageAnswer& cached);
  void on_report(const std::string& node_id, double rectified_voltage_v, double now_s);
  // Requests whose window closed: their answers (also cached).
  std::vector<VoltageAnswer> poll(double now_s);

 private:
  struct Pending {
    VoltageRequest request;
    double start_s{0.0};
    std::vector<double> values;
  };
  double max_wait_s_;
  std::uint32_t min_samples_;
  std::map<std::pair<std::string, std::uint64_t>, Pending> pending_;
  std::map<std::pair<std::string, std::uint64_t>, VoltageAnswer> cache_;
  std::vector<std::pair<std::string, std::uint64_t>> cache_order_;
};

}  // namespace ipt::bridge
