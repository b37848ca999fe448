// ipt-fleet-bench: how far behind the fleet is the dashboard's data, and does the monitor's
// memory stay bounded? Starts ipt-fleet as a child process, runs the fleet simulator in-process
// (default 50 vehicles, 500 nodes), polls the monitor's JSON API like the dashboard does and, for
// every new sample that becomes visible, records lag = visible time - source time. Samples the
// monitor's RSS. Prints the figures and the seed; exit 0 when p95 lag <= target, 2 otherwise.
#include <fmt/format.h>
#include <httplib.h>
#include <signal.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "ipt/common/cli.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/fleet/metrics.hpp"
#include "ipt/fleet/sim_runner.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

ipt::config::Schema bench_schema() {
  ipt::config::Schema s;
  s.add_double("bench.duration_s", 300.0, 5.0, 86400.0, "s", "Measured run length (after warm-up)");
  s.add_double("bench.warmup_s", 20.0, 0.0, 3600.0, "s", "Discovery and history warm-up, not measured");
  s.add_double("bench.poll_period_s", 0.1, 0.01, 10.0, "s", "API poll period (adds up to this to each lag)");
  s.add_double("bench.node_poll_period_s", 0.25, 0.01, 60.0, "s",
               "/api/nodes poll period (500 nodes is a bigger answer; adds up to this to NodeStatus lags)");
  s.add_double("bench.rss_period_s", 5.0, 0.1, 3600.0, "s", "Monitor RSS sampling period");
  s.add_double("bench.target_lag_s", 1.0, 0.01, 60.0, "s", "p95 lag target");
  s.add_string("bench.workdir", "", "Directory for the monitor's config and history (default: a new temp dir)");
  s.add_string("bench.monitor", "", "ipt-fleet executable (default: next to this one)");
  s.include("sim", ipt::fleet::sim_schema());
  return s;
}

struct Child {
  pid_t pid{-1};
  void stop() {
    if (pid <= 0) return;
    kill(pid, SIGTERM);
    for (int i = 0; i < 100; ++i) {
      int st = 0;
      if (waitpid(pid, &st, WNOHANG) == pid) {
        pid = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    pid = -1;
  }
  ~Child() { stop(); }
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  const ipt::config::Schema schema = bench_schema();
  ipt::cli::Program prog("ipt-fleet-bench", "Measure the fleet dashboard's data lag and the monitor's memory", &schema);
  double duration_override = -1;
  prog.app().add_option("--duration-s", duration_override, "Overrides bench.duration_s")->check(CLI::Range(1.0, 86400.0));
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    const auto& c = ctx.config;
    const double duration_s = duration_override > 0 ? duration_override : c.get_double("bench.duration_s");
    const double warmup_s = c.get_double("bench.warmup_s");
    const double poll_s = c.get_double("bench.poll_period_s");
    const double rss_s = c.get_double("bench.rss_period_s");
    const double node_poll_s = c.get_double("bench.node_poll_period_s");
    const double target_s = c.get_double("bench.target_lag_s");
    ipt::fleet::SimRunOptions sim;
    sim.params = ipt::fleet::SimParams{};
    {
      // The sim.* keys, read through the simulator's own schema.
      // Config keeps a pointer to its schema: the schema must outlive it.
      const ipt::config::Schema sim_s = ipt::fleet::sim_schema();
      ipt::config::Config sc = ipt::config::Config::defaults(sim_s);
      for (const auto& spec : sim_s.params()) {
        const std::string key = "sim." + spec.key;
        if (!c.is_set(key)) continue;
        switch (spec.type) {
          case ipt::config::ParamType::kDouble: sc.set_from_text(spec.key, fmt::format("{:.17g}", c.get_double(key))); break;
          case ipt::config::ParamType::kInt: sc.set_from_text(spec.key, std::to_string(c.get_int(key))); break;
          case ipt::config::ParamType::kString:
            // An empty string reads back as YAML null: leave the default (also empty).
            if (!c.get_string(key).empty()) sc.set_from_text(spec.key, c.get_string(key));
            break;
          default: break;
        }
      }
      if (!c.is_set("sim.fleet.vehicles")) sc.set_from_text("fleet.vehicles", "50");
      if (!c.is_set("sim.fleet.nodes")) sc.set_from_text("fleet.nodes", "500");
      sim = ipt::fleet::sim_run_options(sc);
    }

    fs::path work = c.get_string("bench.workdir");
    if (work.empty()) {
      char tmpl[] = "/tmp/ipt-fleet-bench-XXXXXX";
      if (mkdtemp(tmpl) == nullptr) throw std::runtime_error("cannot create a temp dir");
      work = tmpl;
    }
    fs::create_directories(work);
    std::string monitor = c.get_string("bench.monitor");
    if (monitor.empty()) monitor = (fs::read_symlink("/proc/self/exe").parent_path() / "ipt-fleet").string();
    const fs::path port_file = work / "port";
    fs::remove(port_file);
    {
      std::ofstream cfg(work / "fleet.yaml");
      cfg << "history:\n  path: " << (work / "history.sqlite").string() << "\nhttp:\n  port: 0\n  port_file: "
          << port_file.string() << "\n";
    }
    const std::string domain = std::to_string(ctx.options.domain_id);
    std::vector<std::string> args{monitor, "--config", (work / "fleet.yaml").string(), "--domain", domain,
                                  "--log-level", "warn"};
    if (!ctx.options.profiles_path.empty()) {
      args.push_back("--profiles");
      args.push_back(ctx.options.profiles_path);
    }
    if (!ctx.options.qos_set.empty()) {
      args.push_back("--qos-set");
      args.push_back(ctx.options.qos_set);
    }
    std::vector<char*> argvv;
    for (std::string& a : args) argvv.push_back(a.data());
    argvv.push_back(nullptr);
    Child child;
    if (posix_spawn(&child.pid, monitor.c_str(), nullptr, nullptr, argvv.data(), environ) != 0) {
      throw std::runtime_error("cannot start " + monitor);
    }
    ipt::shutdown::install_handlers();
    int port = 0;
    for (int i = 0; i < 200 && port == 0; ++i) {
      std::ifstream f(port_file);
      f >> port;
      if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (port == 0) throw std::runtime_error("the monitor did not start (no port file after 20 s)");

    std::cout << "ipt-fleet-bench: seed " << sim.seed << ", " << sim.params.vehicles << " vehicles, "
              << sim.params.nodes << " nodes, warm-up " << warmup_s << " s, measured " << duration_s
              << " s, poll " << poll_s << " s, monitor pid " << child.pid << " port " << port << std::endl;

    ipt::dds::Participant participant(ctx.options.profiles_path, ctx.options.domain_id, "ipt-fleet-bench-sim", ctx.options.qos_set);
    std::atomic<bool> stop_sim{false};
    ipt::fleet::SimRunStats sim_stats;
    std::thread sim_thread([&] { sim_stats = ipt::fleet::run_sim(sim, participant, stop_sim); });

    httplib::Client client("127.0.0.1", port);
    client.set_read_timeout(5, 0);
    std::map<std::string, std::int64_t> seen;  // "kind/id" -> last source time
    std::map<std::string, std::vector<double>> lags;
    std::vector<double> request_s;
    std::vector<std::pair<double, double>> rss;  // (t_s, bytes)
    const double t0 = ipt::time::monotonic_s();
    double next_poll = t0, next_nodes = t0, next_rss = t0;
    std::uint64_t errors = 0;
    auto track = [&](const std::string& key, const json& obj, const char* kind, std::int64_t now, bool measure) {
      if (!obj.is_object() || !obj.contains("source_time_ns")) return;
      const std::int64_t src = obj["source_time_ns"].get<std::int64_t>();
      auto [it, fresh] = seen.emplace(key, src);
      if (!fresh && src <= it->second) return;
      const bool first = fresh;
      it->second = src;
      // The first sight of an instance is a late-joiner backlog, not live lag.
      if (measure && !first) lags[kind].push_back(static_cast<double>(now - src) * 1e-9);
    };
    while (!ipt::shutdown::requested()) {
      const double t = ipt::time::monotonic_s() - t0;
      if (t >= warmup_s + duration_s) break;
      const bool measure = t >= warmup_s;
      if (ipt::time::monotonic_s() >= next_poll) {
        next_poll += poll_s;
        const double r0 = ipt::time::monotonic_s();
        auto res = client.Get("/api/vehicles");
        const std::int64_t now = ipt::time::now_ns();
        if (res && res->status == 200) {
          if (measure) request_s.push_back(ipt::time::monotonic_s() - r0);
          const json j = json::parse(res->body);
          for (const json& v : j["vehicles"]) {
            const std::string id = v["vehicle_id"];
            track("m/" + id, v["mission"], "MissionStatus", now, measure);
            track("g/" + id, v["gantry"], "GantryState", now, measure);
            track("e/" + id, v["estimate"], "AlignmentEstimate", now, measure);
          }
        } else {
          ++errors;
        }
      }
      if (ipt::time::monotonic_s() >= next_nodes) {
        next_nodes += node_poll_s;
        auto res = client.Get("/api/nodes");
        const std::int64_t now = ipt::time::now_ns();
        if (res && res->status == 200) {
          const json j = json::parse(res->body);
          for (const json& n : j["nodes"]) track("n/" + n["node_id"].get<std::string>(), n, "NodeStatus", now, measure);
        } else {
          ++errors;
        }
      }
      if (ipt::time::monotonic_s() >= next_rss) {
        next_rss += rss_s;
        rss.emplace_back(t, ipt::fleet::resident_memory_bytes(child.pid));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::string metrics_text;
    if (auto res = client.Get("/metrics"); res && res->status == 200) metrics_text = res->body;
    stop_sim = true;
    sim_thread.join();
    child.stop();

    std::vector<double> all;
    for (const auto& [k, v] : lags) all.insert(all.end(), v.begin(), v.end());
    std::printf("\nlag = time a new sample is visible in the monitor's API - its source time (includes up to %.2f s of\n"
                "polling, %.2f s for NodeStatus)\n", poll_s, node_poll_s);
    std::printf("%-18s %8s %8s %8s %8s\n", "topic", "samples", "p50_s", "p95_s", "max_s");
    for (const auto& [k, v] : lags) {
      std::printf("%-18s %8zu %8.3f %8.3f %8.3f\n", k.c_str(), v.size(), quantile(v, 0.5), quantile(v, 0.95),
                  v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()));
    }
    const double p95 = quantile(all, 0.95);
    std::printf("%-18s %8zu %8.3f %8.3f %8.3f\n", "all", all.size(), quantile(all, 0.5), p95,
                all.empty() ? 0.0 : *std::max_element(all.begin(), all.end()));
    std::printf("API /api/vehicles request time: p50 %.4f s, p95 %.4f s; failed requests %llu\n",
                quantile(request_s, 0.5), quantile(request_s, 0.95), static_cast<unsigned long long>(errors));
    // Memory: compare the first and the last third of the measured run.
    std::vector<double> early, last_third;
    double peak = 0;
    for (const auto& [t, b] : rss) {
      if (t < warmup_s) continue;
      peak = std::max(peak, b);
      if (t < warmup_s + duration_s / 3) early.push_back(b);
      if (t >= warmup_s + 2 * duration_s / 3) last_third.push_back(b);
    }
    const double mb = 1.0 / (1024.0 * 1024.0);
    const double early_mb = early.empty() ? 0 : quantile(early, 0.5) * mb;
    const double late_mb = last_third.empty() ? 0 : quantile(last_third, 0.5) * mb;
    std::printf("monitor RSS: median first third %.1f MiB, median last third %.1f MiB, peak %.1f MiB (%zu samples)\n",
                early_mb, late_mb, peak * mb, rss.size());
    std::printf("simulator: %llu samples written, %llu refused, %zu missions finished, %llu acks received\n",
                static_cast<unsigned long long>(sim_stats.samples_written),
                static_cast<unsigned long long>(sim_stats.writes_refused), sim_stats.missions_finished,
                static_cast<unsigned long long>(sim_stats.acks_received));
    std::error_code ec;
    std::printf("history file: %.1f MiB\n", static_cast<double>(fs::file_size(work / "history.sqlite", ec)) * mb);
    for (const char* key : {"ipt_fleet_events_dropped_total", "ipt_fleet_missions_total"}) {
      std::istringstream in(metrics_text);
      for (std::string line; std::getline(in, line);) {
        if (line.rfind(key, 0) == 0) std::printf("monitor metric: %s\n", line.c_str());
      }
    }
    const bool ok = !all.empty() && p95 <= target_s;
    std::printf("seed %llu: p95 lag %.3f s %s target %.3f s\n", static_cast<unsigned long long>(sim.seed), p95,
                ok ? "<=" : ">", target_s);
    return ok ? 0 : 2;
  });
}
