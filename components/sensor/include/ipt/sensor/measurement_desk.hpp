// Answers MeasurementRequests with no DDS: the reading of a request is the mean and standard
// deviation of the samples taken AFTER the request arrived (so never during the move that
// preceded it) over its window_s. Answers are cached by request_id, so a retried (duplicate)
// request is answered again from the cache and a duplicate of a request still collecting is
// simply absorbed. No sample in the window (silent or failing driver) -> UNAVAILABLE with the
// driver's last error; UNAVAILABLE answers are not cached, so a retry with the same id measures
// again.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ipt::sensor {

enum class AnswerStatus { kOk, kUnavailable, kRejected };

struct Request {
  std::string vehicle_id;
  std::uint64_t request_id{0};
  double window_s{0.5};
  double pose_x_m{0.0};
  double pose_y_m{0.0};
};

struct Answer {
  std::string vehicle_id;
  std::uint64_t request_id{0};
  AnswerStatus status{AnswerStatus::kUnavailable};
  double value{0.0};   // mean, A
  double stddev{0.0};  // sample standard deviation, A
  std::uint32_t sample_count{0};
  double pose_x_m{0.0};
  double pose_y_m{0.0};
  std::string error_text;
};

struct DeskParams {
  double max_window_s{10.0};     // longer windows are REJECTED
  std::uint32_t min_samples{2};  // fewer good samples in the window -> UNAVAILABLE
  std::size_t cache_size{256};   // answers remembered for duplicates
};

class MeasurementDesk {
 public:
  explicit MeasurementDesk(DeskParams params);

  // A request arrived at now_ns. Returns answers to send right away (duplicates, rejections).
  std::vector<Answer> on_request(const Request& req, std::int64_t now_ns);
  // One good sample taken at time_ns.
  void on_sample(double value, std::int64_t time_ns);
  // The driver failed (kept for the UNAVAILABLE text).
  void on_failure(const std::string& error) { last_error_ = error; }
  // Answers whose window closed by now_ns.
  std::vector<Answer> poll(std::int64_t now_ns);
  // When the earliest pending window closes (ns), so the caller can sleep until then.
  std::optional<std::int64_t> next_deadline_ns() const;

  std::size_t pending() const { return pending_.size(); }

 private:
  struct Pending {
    Request req;
    std::int64_t start_ns;
    std::int64_t end_ns;
    std::vector<double> values;
  };
  void cache(const Answer& a);

  DeskParams p_;
  std::vector<Pending> pending_;
  std::map<std::uint64_t, Answer> cache_;
  std::deque<std::uint64_t> cache_order_;
  std::string last_error_;
};

}  // namespace ipt::sensor
