#include "ipt/dds/dds_loop_bench.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "gantryPubSubTypes.h"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "sensingPubSubTypes.h"

extern char** environ;

namespace ipt::dds::bench {
namespace {

constexpr const char* kEchoVehicle = "bench-echo";
constexpr const char* kProjectVehicle = "bench-project";

// One child process, stopped (SIGTERM, then SIGKILL after 5 s) when this goes out of scope.
class Child {
 public:
  explicit Child(std::vector<std::string> argv) : name_(argv.at(0)) {
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], nullptr, nullptr, args.data(), environ) != 0) {
      throw std::runtime_error("cannot start " + name_);
    }
  }
  ~Child() {
    if (pid_ <= 0 || reaped_) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 500; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  // Reaps the child if it has exited (the destructor then has nothing to stop).
  bool alive() {
    if (pid_ <= 0 || reaped_) return false;
    if (::waitpid(pid_, nullptr, WNOHANG) == pid_) reaped_ = true;
    return !reaped_;
  }

 private:
  std::string name_;
  pid_t pid_{-1};
  bool reaped_{false};
};

// Answers arriving on DDS listener threads, waited for by request id.
class Answers {
 public:
  void arrived(const std::string& who, std::uint64_t id) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      got_[{who, id}] = ipt::time::now_ns();
    }
    cv_.notify_all();
  }
  std::optional<std::int64_t> wait(const std::string& who, std::uint64_t id, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool ok = cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                                 [&] { return got_.count({who, id}) != 0; });
    if (!ok) return std::nullopt;
    const std::int64_t t = got_[{who, id}];
    got_.erase({who, id});
    return t;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::pair<std::string, std::uint64_t>, std::int64_t> got_;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

}  // namespace

int run_echo(const std::string& profiles_path, const std::string& qos_set, int domain_id, const std::string& vehicle_id) {
  ipt::shutdown::install_handlers();
  Participant participant(profiles_path, domain_id, "ipt-bench-echo", qos_set);
  Writer<ipt::msg::MeasurementAnswerPubSubType> answers(participant, topics::kMeasurementAnswer, roles::kCommandWriter);
  Writer<ipt::msg::GantryStatePubSubType> states(participant, topics::kGantryState, roles::kStateWriter);
  // Raw: each answer is written from the DDS listener thread that delivered the request.
  Reader<ipt::msg::MeasurementRequestPubSubType> requests(
      participant, topics::kMeasurementRequest, roles::kCommandReader,
      [&](const ipt::msg::MeasurementRequest& m, const SampleContext&) {
        if (m.vehicle_id().to_string() != vehicle_id) return;
        ipt::msg::MeasurementAnswer a;
        a.responder_id("echo");
        a.vehicle_id(m.vehicle_id());
        a.request_id(m.request_id());
        a.kind(m.kind());
        a.status(ipt::msg::MEASUREMENT_REJECTED);
        a.pose(m.pose());
        a.error_text("echo");
        answers.write(a);
      });
  Reader<ipt::msg::GantryCommandPubSubType> commands(
      participant, topics::kGantryCommand, roles::kCommandReader,
      [&](const ipt::msg::GantryCommand& c, const SampleContext&) {
        if (c.vehicle_id().to_string() != vehicle_id) return;
        ipt::msg::GantryState s;
        s.vehicle_id(c.vehicle_id());
        s.phase(ipt::msg::GANTRY_SETTLED);
        s.command_id(c.command_id());
        s.command_result(ipt::msg::COMMAND_REFUSED);
        s.fault_text("echo");
        s.driver("echo");
        s.ready(true);
        states.write(s);
      });
  while (!ipt::shutdown::requested()) ipt::shutdown::wait_for(std::chrono::milliseconds(100));
  return 0;
}

int run_loop(const LoopOptions& o) {
  const std::string domain = std::to_string(o.domain_id);
  std::vector<std::string> common = {"--profiles", o.profiles_path, "--domain", domain, "--log-level", "warn"};
  if (!o.qos_set.empty()) common.insert(common.end(), {"--qos-set", o.qos_set});
  auto argv = [&](const std::string& exe, std::vector<std::string> extra) {
    std::vector<std::string> v = {o.bin_dir + "/" + exe};
    v.insert(v.end(), extra.begin(), extra.end());
    v.insert(v.end(), common.begin(), common.end());
    return v;
  };

  Answers answers;
  Participant participant(o.profiles_path, o.domain_id, "ipt-bench-client", o.qos_set);
  Writer<ipt::msg::MeasurementRequestPubSubType> requests(participant, topics::kMeasurementRequest, roles::kCommandWriter);
  Writer<ipt::msg::GantryCommandPubSubType> commands(participant, topics::kGantryCommand, roles::kCommandWriter);
  Reader<ipt::msg::MeasurementAnswerPubSubType> answer_reader(
      participant, topics::kMeasurementAnswer, roles::kCommandReader,
      [&](const ipt::msg::MeasurementAnswer& a, const SampleContext&) {
        answers.arrived("m:" + a.vehicle_id().to_string(), a.request_id());
      });
  Reader<ipt::msg::GantryStatePubSubType> state_reader(
      participant, topics::kGantryState, roles::kStateReader,
      [&](const ipt::msg::GantryState& s, const SampleContext&) {
        if (s.command_id() != 0) answers.arrived("g:" + s.vehicle_id().to_string(), s.command_id());
      });

  Child echo(argv("ipt-bench", {"dds-echo", "--vehicle", kEchoVehicle}));
  Child sensor(argv("ipt-sensor", {"--set", std::string("vehicle_id=") + kProjectVehicle, "--set", "driver=sim"}));
  Child actuator(argv("ipt-actuator", {"--set", std::string("vehicle_id=") + kProjectVehicle, "--set", "driver=sim"}));

  std::uint64_t next_id = 1;
  auto measure = [&](const char* vehicle) -> std::optional<double> {
    ipt::msg::MeasurementRequest r;
    r.vehicle_id(vehicle);
    r.request_id(next_id++);
    r.kind(ipt::msg::SIGNAL_INPUT_CURRENT);
    r.window_s(0.0);  // REJECTED at once: the protocol's round trip without the averaging window
    const std::int64_t t0 = ipt::time::now_ns();
    requests.write(r);
    const auto t1 = answers.wait(std::string("m:") + vehicle, r.request_id(), o.timeout_s);
    if (!t1) return std::nullopt;
    return static_cast<double>(*t1 - t0) * 1e-6;
  };
  auto command = [&](const char* vehicle) -> std::optional<double> {
    ipt::msg::GantryCommand c;
    c.vehicle_id(vehicle);
    c.command_id(next_id++);
    c.kind(ipt::msg::GANTRY_MOVE_TO);
    c.target().x_m(-1.0);  // outside the workspace: REFUSED at once, nothing moves
    c.target().y_m(-1.0);
    c.issuer("bench");
    const std::int64_t t0 = ipt::time::now_ns();
    commands.write(c);
    const auto t1 = answers.wait(std::string("g:") + vehicle, c.command_id(), o.timeout_s);
    if (!t1) return std::nullopt;
    return static_cast<double>(*t1 - t0) * 1e-6;
  };

  // Warm-up: every responder answers (discovery, matching, the processes' start-up), up to 30 s.
  std::fprintf(stderr, "ipt-bench dds-loop: domain %d, %d rounds per path, no random input (seed: none)\n", o.domain_id,
               o.rounds);
  const double warm_until = ipt::time::monotonic_s() + 30.0;
  bool m_echo = false, m_proj = false, g_echo = false, g_proj = false;
  while (ipt::time::monotonic_s() < warm_until && !(m_echo && m_proj && g_echo && g_proj)) {
    m_echo = m_echo || measure(kEchoVehicle).has_value();
    m_proj = m_proj || measure(kProjectVehicle).has_value();
    g_echo = g_echo || command(kEchoVehicle).has_value();
    g_proj = g_proj || command(kProjectVehicle).has_value();
    if (!echo.alive() || !sensor.alive() || !actuator.alive()) break;
  }
  if (!(m_echo && m_proj && g_echo && g_proj)) {
    std::fprintf(stderr, "ipt-bench dds-loop: no answer within 30 s from:%s%s%s%s\n", m_echo ? "" : " echo (measurement)",
                 m_proj ? "" : " ipt-sensor", g_echo ? "" : " echo (gantry)", g_proj ? "" : " ipt-actuator");
    return 1;
  }
  for (int i = 0; i < 50; ++i) {  // settle caches and the allocators
    measure(kEchoVehicle), measure(kProjectVehicle), command(kEchoVehicle), command(kProjectVehicle);
  }

  struct Path {
    const char* name;
    std::vector<double> ms;
    int lost{0};
  };
  Path paths[4] = {{"measurement, raw echo", {}}, {"measurement, ipt-sensor", {}},
                   {"gantry command, raw echo", {}}, {"gantry command, ipt-actuator", {}}};
  for (int i = 0; i < o.rounds && !ipt::shutdown::requested(); ++i) {
    const std::optional<double> r[4] = {measure(kEchoVehicle), measure(kProjectVehicle), command(kEchoVehicle),
                                        command(kProjectVehicle)};
    for (int k = 0; k < 4; ++k) {
      if (r[k]) paths[k].ms.push_back(*r[k]);
      else ++paths[k].lost;
    }
    if ((i + 1) % 200 == 0) std::fprintf(stderr, "ipt-bench dds-loop: %d/%d rounds\n", i + 1, o.rounds);
  }
  std::printf("%-30s %8s %8s %8s %8s %6s\n", "round trip (ms)", "p50", "p95", "p99", "max", "lost");
  for (const Path& p : paths) {
    std::printf("%-30s %8.3f %8.3f %8.3f %8.3f %6d\n", p.name, percentile(p.ms, 0.5), percentile(p.ms, 0.95),
                percentile(p.ms, 0.99), p.ms.empty() ? 0.0 : *std::max_element(p.ms.begin(), p.ms.end()), p.lost);
  }
  const double m_ratio = percentile(paths[1].ms, 0.5) / percentile(paths[0].ms, 0.5);
  const double g_ratio = percentile(paths[3].ms, 0.5) / percentile(paths[2].ms, 0.5);
  std::printf("project / raw echo at p50: measurement %.2fx, gantry command %.2fx\n", m_ratio, g_ratio);
  return 0;
}

}  // namespace ipt::dds::bench
