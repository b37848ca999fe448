// ipt-missionctl: operator tool. Sends one MissionCommand to ipt-mission and follows MissionStatus
// until a final phase (DONE, FAILED, ABORTED) or a timeout, printing progress and a summary.
//   ipt-missionctl [--domain N] [--wait-peer-s S] recharge [--energy J] [--truth X,Y] [--count N] [--timeout S]
//   ipt-missionctl align | charge | characterize --output FILE | abort | status
// The summary ends with one machine-readable line per mission: RESULT {json}.
// Every option is range-checked before anything is sent (ipt/mission/command_check.hpp; ids and
// paths against their IDL bounds): a bad one is a usage error naming the option and the bound.
// ipt-mission is waited for up to --wait-peer-s (config wait_peer_s), with a log line every 5 s.
// Exit: 0 every mission DONE; 1 a mission FAILED or ABORTED (or refused by ipt-mission); 2 timed
// out; 64 bad option; 69 ipt-mission not found within --wait-peer-s; 78 bad config.
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

#include "ipt/common/cli.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"
#include "ipt/dds/dds.hpp"
#include "ipt/mission/command_check.hpp"
#include "missionPubSubTypes.h"

namespace {

namespace msg = ipt::msg;
namespace dds = ipt::dds;
using namespace std::chrono_literals;

const char* phase_name(msg::MissionPhase p) {
  switch (p) {
    case msg::MISSION_IDLE: return "IDLE";
    case msg::MISSION_ALIGNING: return "ALIGNING";
    case msg::MISSION_CHARGING: return "CHARGING";
    case msg::MISSION_COLLECTING: return "COLLECTING";
    case msg::MISSION_CHARACTERIZING: return "CHARACTERIZING";
    case msg::MISSION_DONE: return "DONE";
    case msg::MISSION_FAILED: return "FAILED";
    case msg::MISSION_ABORTED: return "ABORTED";
  }
  return "?";
}

bool final_phase(msg::MissionPhase p) {
  return p == msg::MISSION_DONE || p == msg::MISSION_FAILED || p == msg::MISSION_ABORTED;
}

struct Options {
  std::string node;
  double energy_j{0.0};
  std::vector<double> distal;
  std::string output;
  double timeout_s{0.0};
  std::vector<double> truth;
  int count{1};
  double sim_speed_m_s{0.0};
  double real_speed_m_s{0.03};
  bool quiet{false};
};

class Follower {
 public:
  Follower(dds::Participant& p, const std::string& vehicle)
      : vehicle_(vehicle),
        writer_(p, dds::topics::kMissionCommand, dds::roles::kCommandWriter),
        reader_(p, dds::topics::kMissionStatus, dds::roles::kStateReader,
                [this](const msg::MissionStatus& s, const dds::SampleContext&) {
                  if (s.vehicle_id().to_string() != vehicle_) return;
                  std::lock_guard<std::mutex> lock(mutex_);
                  latest_ = s;
                }) {}

  std::optional<msg::MissionStatus> latest() {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_;
  }
  dds::Writer<msg::MissionCommandPubSubType>& writer() { return writer_; }

 private:
  std::string vehicle_;
  dds::Writer<msg::MissionCommandPubSubType> writer_;
  std::mutex mutex_;
  std::optional<msg::MissionStatus> latest_;
  dds::Reader<msg::MissionStatusPubSubType> reader_;
};

// The IDL bounds of MissionCommand's strings (idl/mission.idl), from the generated type.
template <class F>
using BoundOf = std::decay_t<F>;
constexpr std::size_t kIdBound = BoundOf<decltype(std::declval<msg::MissionCommand&>().node_id())>::max_size;
constexpr std::size_t kVehicleIdBound =
    BoundOf<decltype(std::declval<msg::MissionCommand&>().vehicle_id())>::max_size;
constexpr std::size_t kOutputPathBound =
    BoundOf<decltype(std::declval<msg::MissionCommand&>().output_path())>::max_size;

// A number as CLI11 would read it, or nullopt when the text is not one number.
std::optional<double> number_of(const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

// CLI11 validators: CLI11's own Range lets NaN through (every comparison with it is false).
CLI::Validator finite_in(double lo, double hi, const std::string& unit, bool lo_open = false,
                         const std::string& note = "") {
  const std::string range = std::string(lo_open ? "(" : "[") + ipt::mission::number_text(lo) + ", " +
                            ipt::mission::number_text(hi) + "] " + unit + note;
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::optional<double> v = number_of(text);
        if (v && std::isfinite(*v) && (lo_open ? *v > lo : *v >= lo) && *v <= hi) return "";
        return "'" + text + "': expected a finite number in " + range;
      },
      "NUM in " + range);
}

CLI::Validator energy_check() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::optional<double> v = number_of(text);
        if (v && ipt::mission::target_energy_ok(*v)) return "";
        return "'" + text + "': " + ipt::mission::target_energy_expected();
      },
      "J");
}

CLI::Validator length_check(std::size_t bound, const std::string& what) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        if (!text.empty() && text.size() <= bound) return "";
        return "'" + text + "' has " + std::to_string(text.size()) + " characters: expected 1.." +
               std::to_string(bound) + " (the IDL bound of MissionCommand." + what + ")";
      },
      "1.." + std::to_string(bound) + " chars");
}

bool wait_until(const std::function<bool()>& pred, double timeout_s) {
  const double end = ipt::time::monotonic_s() + timeout_s;
  while (!pred()) {
    if (ipt::time::monotonic_s() > end || ipt::shutdown::requested()) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

void print_status_line(const msg::MissionStatus& s, double t_s) {
  std::printf("[%6.1f s] %-14s moves %2u readings %2u  estimate (%.4f, %.4f) h %.4f m  spread %.4f m  gantry (%.4f, %.4f)",
              t_s, phase_name(s.phase()), s.moves(), s.readings(), s.estimate().x_m(), s.estimate().y_m(),
              s.estimate_h_m(), s.estimate_spread_m(), s.gantry_pose().x_m(), s.gantry_pose().y_m());
  if (s.phase() == msg::MISSION_CHARGING || s.energy_delivered_j() > 0) {
    std::printf("  energy %.1f/%.1f J  P_out %.2f W  eff %.3f", s.energy_delivered_j(), s.target_energy_j(),
                s.received_power_w(), s.efficiency());
  }
  std::printf("\n");
  std::fflush(stdout);
}

nlohmann::json summarize(const msg::MissionStatus& s, const Options& o, double wall_s) {
  nlohmann::json j;
  j["mission_id"] = s.mission_id();
  j["command_id"] = s.command_id();
  j["node_id"] = s.node_id().to_string();
  j["phase"] = phase_name(s.phase());
  j["result"] = s.result().to_string();
  j["error_text"] = s.error_text().to_string();
  j["moves"] = s.moves();
  j["readings"] = s.readings();
  j["estimate_x_m"] = s.estimate().x_m();
  j["estimate_y_m"] = s.estimate().y_m();
  j["estimate_h_m"] = s.estimate_h_m();
  j["estimate_spread_m"] = s.estimate_spread_m();
  j["gantry_x_m"] = s.gantry_pose().x_m();
  j["gantry_y_m"] = s.gantry_pose().y_m();
  j["energy_delivered_j"] = s.energy_delivered_j();
  j["target_energy_j"] = s.target_energy_j();
  j["efficiency"] = s.efficiency();
  j["received_power_w"] = s.received_power_w();
  j["records_collected"] = s.records_collected();
  j["duration_s"] = s.duration_s();
  j["path_m"] = s.path_m();
  j["wall_s"] = wall_s;
  if (o.truth.size() == 2) {
    j["truth_x_m"] = o.truth[0];
    j["truth_y_m"] = o.truth[1];
    j["estimate_error_m"] = std::hypot(s.estimate().x_m() - o.truth[0], s.estimate().y_m() - o.truth[1]);
    j["gantry_error_m"] = std::hypot(s.gantry_pose().x_m() - o.truth[0], s.gantry_pose().y_m() - o.truth[1]);
  }
  if (o.sim_speed_m_s > 0 && o.real_speed_m_s > 0) {
    // Travel time rescaled to the real gantry; dwell, measurement and charging time kept as is.
    j["duration_at_real_speed_s"] = s.duration_s() + s.path_m() / o.real_speed_m_s - s.path_m() / o.sim_speed_m_s;
    j["travel_at_real_speed_s"] = s.path_m() / o.real_speed_m_s;
  }
  return j;
}

void print_summary(const nlohmann::json& j) {
  std::printf("---- mission %s: %s ----\n", j["phase"].get<std::string>().c_str(), j["result"].get<std::string>().c_str());
  if (!j["error_text"].get<std::string>().empty()) std::printf("  error:            %s\n", j["error_text"].get<std::string>().c_str());
  std::printf("  moves / readings: %d / %d\n", j["moves"].get<int>(), j["readings"].get<int>());
  std::printf("  estimate:         (%.4f, %.4f) m, h %.4f m, spread %.4f m\n", j["estimate_x_m"].get<double>(),
              j["estimate_y_m"].get<double>(), j["estimate_h_m"].get<double>(), j["estimate_spread_m"].get<double>());
  if (j.contains("estimate_error_m")) {
    std::printf("  final error:      %.2f mm (estimate), %.2f mm (gantry) vs hidden receiver (%.4f, %.4f)\n",
                1000 * j["estimate_error_m"].get<double>(), 1000 * j["gantry_error_m"].get<double>(),
                j["truth_x_m"].get<double>(), j["truth_y_m"].get<double>());
  }
  std::printf("  energy delivered: %.2f J of %.2f J\n", j["energy_delivered_j"].get<double>(), j["target_energy_j"].get<double>());
  std::printf("  efficiency:       %.1f %%  (P_out %.2f W)\n", 100 * j["efficiency"].get<double>(), j["received_power_w"].get<double>());
  std::printf("  path:             %.3f m\n", j["path_m"].get<double>());
  std::printf("  duration:         %.1f s", j["duration_s"].get<double>());
  if (j.contains("duration_at_real_speed_s")) {
    std::printf("  (at the real 3 cm/s: %.1f s, of which travel %.1f s)", j["duration_at_real_speed_s"].get<double>(),
                j["travel_at_real_speed_s"].get<double>());
  }
  std::printf("\nRESULT %s\n", j.dump().c_str());
  std::fflush(stdout);
}

int run_one(Follower& f, const ipt::config::Config& cfg, msg::MissionCommandKind kind, const Options& o,
            std::uint64_t command_id) {
  const double timeout_s = o.timeout_s > 0 ? o.timeout_s : cfg.get_double("timeout_s");
  msg::MissionCommand c;
  c.vehicle_id(cfg.get_string("vehicle_id"));
  c.command_id(command_id);
  c.kind(kind);
  c.node_id(o.node.empty() ? cfg.get_string("node_id") : o.node);
  c.target_energy_j(o.energy_j);
  if (o.distal.size() == 2) {
    c.distal_min_m(o.distal[0]);
    c.distal_max_m(o.distal[1]);
  }
  c.output_path(o.output);
  c.issuer("missionctl");
  const double t0 = ipt::time::monotonic_s();
  auto ours = [&] {
    auto s = f.latest();
    return s && s->command_id() == command_id;
  };
  // Commands are volatile: re-send the same id until the mission's status names it.
  int tries = 0;
  while (!ours()) {
    if (tries >= 5 || ipt::shutdown::requested()) {
      auto s = f.latest();
      std::fprintf(stderr, "ipt-missionctl: ipt-mission did not take command %llu%s\n",
                   static_cast<unsigned long long>(command_id),
                   s ? (std::string(" (it is ") + phase_name(s->phase()) + " with mission " +
                        std::to_string(s->mission_id()) + ")").c_str()
                     : "");
      return 2;
    }
    f.writer().write(c);
    ++tries;
    wait_until(ours, 2.0);
  }
  if (kind == msg::MISSION_ABORT) return 0;
  std::optional<msg::MissionStatus> last;
  double last_print = -1;
  for (;;) {
    auto s = f.latest();
    const double t = ipt::time::monotonic_s() - t0;
    if (s && s->command_id() == command_id) {
      const bool change = !last || last->phase() != s->phase() || last->moves() != s->moves() || last->readings() != s->readings();
      if (!o.quiet && (change || t - last_print >= 2.0 || final_phase(s->phase()))) {
        print_status_line(*s, t);
        last_print = t;
      }
      last = s;
      if (final_phase(s->phase())) {
        print_summary(summarize(*s, o, t));
        return s->phase() == msg::MISSION_DONE ? 0 : 1;
      }
    }
    if (t > timeout_s) {
      std::fprintf(stderr, "ipt-missionctl: no final phase within %.0f s (last phase %s): sending ABORT\n", timeout_s,
                   last ? phase_name(last->phase()) : "none");
      msg::MissionCommand a = c;
      a.command_id(command_id + 1);
      a.kind(msg::MISSION_ABORT);
      f.writer().write(a);
      f.writer().wait_acknowledged(2000ms);
      return 2;
    }
    if (ipt::shutdown::requested()) return 2;
    std::this_thread::sleep_for(50ms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  ipt::config::Schema schema;
  schema.add_string("vehicle_id", "vehicle-1", "Vehicle whose ipt-mission receives the command");
  schema.add_string("node_id", "node-1", "Node to recharge when --node is not given");
  schema.add_double("timeout_s", 180.0, 1.0, 86400.0, "s", "Give up (and send ABORT) when no final phase arrives within this");
  schema.add_double("wait_peer_s", 60.0, 0.5, 3600.0, "s",
                    "Wait this long for ipt-mission to appear (a log line every 5 s), then exit 69; --wait-peer-s overrides");
  ipt::cli::Program prog("ipt-missionctl", "Send a MissionCommand and follow MissionStatus until a final phase", &schema);
  auto& app = prog.app();
  app.require_subcommand(1);
  Options o;
  double wait_peer_s = 0.0;  // 0: config wait_peer_s
  app.add_option("--wait-peer-s", wait_peer_s, "Seconds to wait for ipt-mission (default: config wait_peer_s, 60 s)")
      ->check(finite_in(0.5, 3600.0, "s"));
  std::map<std::string, msg::MissionCommandKind> kinds{{"recharge", msg::MISSION_RECHARGE},
                                                       {"align", msg::MISSION_ALIGN},
                                                       {"charge", msg::MISSION_CHARGE},
                                                       {"characterize", msg::MISSION_CHARACTERIZE},
                                                       {"abort", msg::MISSION_ABORT}};
  for (const char* name : {"recharge", "align", "charge", "characterize", "abort"}) {
    auto* sub = app.add_subcommand(name, std::string("Send MISSION_") + name + " and follow it");
    sub->add_option("--node", o.node, "Node id (default: config node_id)")->check(length_check(kIdBound, "node_id"));
    sub->add_option("--timeout", o.timeout_s, "Seconds to wait for a final phase (default: config timeout_s)")
        ->check(finite_in(1.0, 86400.0, "s"));
    if (std::string(name) == "abort") continue;
    sub->add_option("--energy", o.energy_j, "Target energy, J (0 = the mission's default)")->check(energy_check());
    sub->add_option("--distal", o.distal, "h prior MIN,MAX in m (equal = known h)")
        ->delimiter(',')
        ->expected(2)
        ->check(finite_in(0.0, ipt::mission::kMaxDistalM, "m"));
    sub->add_option("--truth", o.truth, "Hidden receiver X,Y in m (sim): the summary reports the final error")
        ->delimiter(',')
        ->expected(2)
        ->check(finite_in(-10.0, 10.0, "m"));
    sub->add_option("--count", o.count, "Missions in a row")->check(CLI::Range(1, 1000));
    sub->add_option("--sim-speed", o.sim_speed_m_s, "Simulated gantry speed, m/s: the summary rescales travel to --real-speed")
        ->check(finite_in(0.0, 10.0, "m/s", false, " (0 = no rescaling)"));
    sub->add_option("--real-speed", o.real_speed_m_s, "Real gantry speed, m/s (default 0.03)")
        ->check(finite_in(0.0, 10.0, "m/s", true));
    sub->add_flag("--quiet", o.quiet, "Only the summary");
    if (std::string(name) == "characterize") {
      sub->add_option("--output", o.output, "Model file ipt-mission writes")
          ->check(length_check(kOutputPathBound, "output_path"));
    }
  }
  app.add_subcommand("status", "Print the current MissionStatus and exit");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    // The config's ids go into the same bounded strings: too long is a config error (78).
    for (const auto& [key, bound] : {std::pair<const char*, std::size_t>{"vehicle_id", kVehicleIdBound},
                                     std::pair<const char*, std::size_t>{"node_id", kIdBound}}) {
      const std::string& v = ctx.config.get_string(key);
      if (v.empty() || v.size() > bound) {
        throw ipt::config::ConfigError(ctx.config.origin() + ": key '" + key + "' = '" + v + "': expected 1.." +
                                       std::to_string(bound) + " characters (the IDL bound of MissionCommand." +
                                       key + ")");
      }
    }
    if (o.distal.size() == 2) {
      if (const std::string e = ipt::mission::distal_error(o.distal[0], o.distal[1], "--distal"); !e.empty()) {
        std::fprintf(stderr, "ipt-missionctl: %s\nRun with --help for usage.\n", e.c_str());
        return ipt::cli::kExitUsage;
      }
    }
    ipt::shutdown::install_handlers();
    ipt::dds::Participant participant(ctx.options.profiles_path, ctx.options.domain_id, "ipt-missionctl", ctx.options.qos_set);
    const std::string vehicle = ctx.config.get_string("vehicle_id");
    Follower f(participant, vehicle);
    // Discovery on a loaded machine can take tens of seconds: wait up to the bound, saying so
    // every 5 s, and only then give up.
    const double wait_s = wait_peer_s > 0 ? wait_peer_s : ctx.config.get_double("wait_peer_s");
    const double log_every_s = 5.0;
    const double w0 = ipt::time::monotonic_s();
    auto found = [&] { return f.latest().has_value() && f.writer().matched() > 0; };
    for (int attempt = 1; !found(); ++attempt) {
      const double waited = ipt::time::monotonic_s() - w0;
      if (waited >= wait_s || ipt::shutdown::requested()) {
        std::fprintf(stderr,
                     "ipt-missionctl: no ipt-mission for vehicle %s on domain %d within %.0f s (%d attempts; "
                     "--wait-peer-s / wait_peer_s): is it running, on this domain and QoS set?\n",
                     vehicle.c_str(), ctx.options.domain_id, wait_s, attempt - 1);
        return 69;
      }
      if (attempt > 1) {
        spdlog::warn("waiting for ipt-mission (vehicle {}) on domain {} (attempt {}, {:.0f} s of {:.0f} s): {}", vehicle,
                     ctx.options.domain_id, attempt, waited, wait_s,
                     f.writer().matched() > 0 ? "its command reader matched, no MissionStatus yet"
                                              : "no MissionCommand reader matched yet");
      }
      wait_until(found, std::min(log_every_s, wait_s - waited));
    }
    if (ipt::time::monotonic_s() - w0 > log_every_s) {
      spdlog::warn("ipt-mission found after {:.1f} s", ipt::time::monotonic_s() - w0);
    }
    const std::string sub = app.get_subcommands().front()->get_name();
    if (sub == "status") {
      print_summary(summarize(*f.latest(), o, 0.0));
      return 0;
    }
    int worst = 0;
    std::uint64_t id = static_cast<std::uint64_t>(ipt::time::now_ns() / 1000);
    for (int k = 0; k < o.count; ++k) {
      if (o.count > 1) std::printf("==== mission %d of %d ====\n", k + 1, o.count);
      const int rc = run_one(f, ctx.config, kinds.at(sub), o, id);
      id += 10;
      worst = std::max(worst, rc);
      if (rc == 2 || ipt::shutdown::requested()) break;
    }
    f.writer().wait_acknowledged(1000ms);
    return worst;
  });
}
