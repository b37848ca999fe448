// ipt-dds-probe: exercises one QoS role over real DDS, for smoke tests and for operators checking
// that two hosts see each other.
//   ipt-dds-probe pub --role state --instances 3 --count 5 --linger-s 10
//   ipt-dds-probe sub --role state --instances 3 --count 5 --timeout-s 10
// Roles map to topics: stream -> TransmitterSample, command -> GantryCommand, state -> GantryState,
// field_link -> NodeData (keyed by node_id).
// `sub` exits 0 once it has seen, for every instance, the sample with sequence number --count
// (and, for command/field_link, every sample 1..count; with --any-sample, any one sample); 1 on
// timeout.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "gantryPubSubTypes.h"
#include "ipt/common/cli.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/dds/dds.hpp"
#include "nodePubSubTypes.h"
#include "sensingPubSubTypes.h"

namespace {

using namespace std::chrono_literals;
using ipt::dds::Participant;

struct ProbeOptions {
  std::string role{"state"};
  int instances{1};
  int count{5};
  double period_s{0.05};
  double linger_s{0.0};
  double timeout_s{10.0};
  double wait_match_s{10.0};
  bool any_sample{false};  // sub: one sample of every instance is enough (best effort, many keys)
};

std::string instance_id(const ipt::config::Config& cfg, int i) {
  return cfg.get_string("id_prefix") + std::to_string(i);
}

bool wait_until(const std::function<bool()>& pred, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline || ipt::shutdown::requested()) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

template <class P, class Fill>
int publish(Participant& p, const char* topic, const char* profile, const ProbeOptions& o,
            const ipt::config::Config& cfg, Fill fill) {
  ipt::dds::Writer<P> writer(p, topic, profile);
  if (!wait_until([&] { return writer.matched() > 0 || o.wait_match_s <= 0; }, o.wait_match_s) &&
      o.wait_match_s > 0) {
    spdlog::error("no reader matched on {} within {} s", topic, o.wait_match_s);
    return 1;
  }
  for (int n = 1; n <= o.count; ++n) {
    for (int i = 0; i < o.instances; ++i) {
      typename P::type s;
      fill(s, instance_id(cfg, i), n);
      if (!writer.write(s)) spdlog::warn("write refused for {} #{}", instance_id(cfg, i), n);
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(o.period_s));
  }
  spdlog::info("published {} x {} samples on {}", o.instances, o.count, topic);
  if (o.linger_s > 0) ipt::shutdown::wait_for(std::chrono::milliseconds(int(o.linger_s * 1000)));
  writer.wait_acknowledged(2000ms);
  return 0;
}

template <class P, class Key, class Seq>
int subscribe(Participant& p, const char* topic, const char* profile, const ProbeOptions& o,
              const ipt::config::Config& cfg, bool need_every, Key key, Seq seq) {
  std::mutex m;
  std::map<std::string, std::set<std::uint64_t>> seen;
  ipt::dds::Reader<P> reader(p, topic, profile,
                             [&](const typename P::type& s, const ipt::dds::SampleContext&) {
                               std::lock_guard<std::mutex> lock(m);
                               seen[key(s)].insert(seq(s));
                               std::cout << "got " << key(s) << " #" << seq(s) << std::endl;
                             });
  auto done = [&] {
    std::lock_guard<std::mutex> lock(m);
    for (int i = 0; i < o.instances; ++i) {
      auto it = seen.find(instance_id(cfg, i));
      if (it == seen.end()) return false;
      if (o.any_sample) continue;
      if (it->second.count(o.count) == 0) return false;
      if (need_every && static_cast<int>(it->second.size()) < o.count) return false;
    }
    return true;
  };
  if (!wait_until(done, o.timeout_s)) {
    spdlog::error("timeout after {} s waiting for {} instances x {} samples on {}", o.timeout_s,
                  o.instances, o.count, topic);
    return 1;
  }
  std::lock_guard<std::mutex> lock(m);
  for (const auto& [id, seqs] : seen) {
    std::cout << "instance " << id << " samples " << seqs.size() << " last " << *seqs.rbegin()
              << std::endl;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ipt::config::Schema schema;
  schema.add_string("id_prefix", "probe-", "Prefix of the instance keys (vehicle_id) published");
  ipt::cli::Program prog("ipt-dds-probe", "Publish or subscribe one QoS role over DDS", &schema);
  ProbeOptions o;
  CLI::App& app = prog.app();
  app.require_subcommand(1, 1);
  for (const char* mode : {"pub", "sub"}) {
    CLI::App* sub = app.add_subcommand(mode, std::string(mode) == "pub" ? "publish" : "subscribe");
    sub->add_option("--role", o.role, "stream | command | state | field_link")
        ->check(CLI::IsMember({"stream", "command", "state", "field_link"}));
    sub->add_option("--instances", o.instances, "number of keyed instances")->check(CLI::Range(1, 5000));
    sub->add_option("--count", o.count, "samples per instance")->check(CLI::Range(1, 100000));
    sub->add_option("--period-s", o.period_s, "pause between rounds, s")->check(CLI::Range(0.0, 10.0));
    sub->add_option("--linger-s", o.linger_s, "pub: stay alive after publishing, s");
    sub->add_option("--timeout-s", o.timeout_s, "sub: give up after, s")->check(CLI::Range(0.1, 600.0));
    sub->add_option("--wait-match-s", o.wait_match_s, "pub: wait for a reader first (0 = no), s");
    sub->add_flag("--any-sample", o.any_sample, "sub: done once every instance delivered any sample");
  }
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::shutdown::install_handlers();
    const bool is_pub = app.got_subcommand("pub");
    Participant p(ctx.options.profiles_path, ctx.options.domain_id, "ipt-dds-probe", ctx.options.qos_set);
    using namespace ipt::msg;
    namespace roles = ipt::dds::roles;
    namespace topics = ipt::dds::topics;
    if (o.role == "stream") {
      if (is_pub) {
        return publish<TransmitterSamplePubSubType>(
            p, topics::kTransmitterSample, roles::kStreamWriter, o, ctx.config,
            [](TransmitterSample& s, const std::string& id, int n) {
              s.vehicle_id(id);
              s.input_current_a(0.1 * n);
              s.input_voltage_v(40.0);
            });
      }
      return subscribe<TransmitterSamplePubSubType>(
          p, topics::kTransmitterSample, roles::kStreamReader, o, ctx.config, false,
          [](const TransmitterSample& s) { return std::string(s.vehicle_id()); },
          [](const TransmitterSample& s) {
            return static_cast<std::uint64_t>(std::lround(s.input_current_a() * 10.0));
          });
    }
    if (o.role == "command") {
      if (is_pub) {
        return publish<GantryCommandPubSubType>(
            p, topics::kGantryCommand, roles::kCommandWriter, o, ctx.config,
            [](GantryCommand& s, const std::string& id, int n) {
              s.vehicle_id(id);
              s.command_id(n);
              s.kind(GANTRY_MOVE_TO);
            });
      }
      return subscribe<GantryCommandPubSubType>(
          p, topics::kGantryCommand, roles::kCommandReader, o, ctx.config, true,
          [](const GantryCommand& s) { return std::string(s.vehicle_id()); },
          [](const GantryCommand& s) { return s.command_id(); });
    }
    if (o.role == "field_link") {
      if (is_pub) {
        return publish<NodeDataPubSubType>(p, topics::kNodeData, roles::kFieldLinkWriter, o, ctx.config,
                                           [](NodeData& s, const std::string& id, int n) {
                                             s.node_id(id);
                                             s.chunk_id(n);
                                           });
      }
      return subscribe<NodeDataPubSubType>(
          p, topics::kNodeData, roles::kFieldLinkReader, o, ctx.config, true,
          [](const NodeData& s) { return std::string(s.node_id()); },
          [](const NodeData& s) { return std::uint64_t{s.chunk_id()}; });
    }
    if (is_pub) {
      return publish<GantryStatePubSubType>(
          p, topics::kGantryState, roles::kStateWriter, o, ctx.config,
          [](GantryState& s, const std::string& id, int n) {
            s.vehicle_id(id);
            s.command_id(n);
            s.phase(GANTRY_SETTLED);
          });
    }
    return subscribe<GantryStatePubSubType>(
        p, topics::kGantryState, roles::kStateReader, o, ctx.config, false,
        [](const GantryState& s) { return std::string(s.vehicle_id()); },
        [](const GantryState& s) { return s.command_id(); });
  });
}
