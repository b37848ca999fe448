// Tier 4 (no root): command delivery latency over a link that drops 30 % of all datagrams, with
// the tuned field profile (field:command_* of deploy/qos/profiles.xml) and with Fast DDS's defaults
// (3 s heartbeat). Loss comes from Fast DDS's test_UDPv4Transport, whose filter drops each
// outgoing datagram (data, heartbeats, acknacks, discovery alike) from a seeded generator.
// Prints p50/p95 of both; asserts the tuned p95 <= 1 s and that every command arrives.
#include <gtest/gtest.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "gantryPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

constexpr double kDropProbability = 0.30;
constexpr int kCommands = 100;
constexpr auto kPeriod = std::chrono::milliseconds(250);

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int domain_id() {
  const char* env = std::getenv("IPT_DOMAIN_ID");
  return env != nullptr ? std::atoi(env) : 81;
}

struct LossyParticipant {
  LossyParticipant(int domain, std::uint64_t seed, const char* name) : rng(seed) {
    fdds::DomainParticipantQos pq;
    pq.name(name);
    auto t = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
    t->messages_filter_ = [this](eprosima::fastrtps::rtps::CDRMessage_t&) {
      std::lock_guard<std::mutex> lock(mutex);
      return std::uniform_real_distribution<double>(0.0, 1.0)(rng) < kDropProbability;
    };
    pq.transport().use_builtin_transports = false;
    pq.transport().user_transports.push_back(t);
    participant = fdds::DomainParticipantFactory::get_instance()->create_participant(domain, pq);
  }
  ~LossyParticipant() {
    if (participant != nullptr) {
      participant->delete_contained_entities();
      fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
  }
  std::mutex mutex;
  std::mt19937_64 rng;
  fdds::DomainParticipant* participant{nullptr};
};

struct Listener : fdds::DataReaderListener {
  void on_data_available(fdds::DataReader* r) override {
    ipt::msg::GantryCommand c;
    fdds::SampleInfo info;
    while (r->take_next_sample(&c, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(mutex);
      if (sent.count(c.command_id()) != 0 && latency.count(c.command_id()) == 0) {
        latency[c.command_id()] = now_s() - sent[c.command_id()];
      }
    }
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    matched = s.current_count;
  }
  std::mutex mutex;
  std::map<unsigned long long, double> sent;
  std::map<unsigned long long, double> latency;
  std::atomic<int> matched{0};
};

struct Result {
  double p50_s{0}, p95_s{0}, max_s{0};
  int received{0};
};

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::min<double>(v.size() - 1, std::ceil(q * v.size()) - 1));
  return v[i];
}

Result run(bool tuned, int domain, std::uint64_t seed) {
  LossyParticipant pub(domain, seed, "qos-latency-pub");
  LossyParticipant sub(domain, seed + 1, "qos-latency-sub");
  EXPECT_NE(pub.participant, nullptr);
  EXPECT_NE(sub.participant, nullptr);
  fdds::TypeSupport type(new ipt::msg::GantryCommandPubSubType());
  type.register_type(pub.participant);
  type.register_type(sub.participant);
  auto* tw = pub.participant->create_topic("ipt/QosLatency", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* tr = sub.participant->create_topic("ipt/QosLatency", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* publisher = pub.participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  auto* subscriber = sub.participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
  fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
  if (tuned) {
    EXPECT_EQ(publisher->get_datawriter_qos_from_profile("field:command_writer", wq), ReturnCode_t::RETCODE_OK);
    EXPECT_EQ(subscriber->get_datareader_qos_from_profile("field:command_reader", rq), ReturnCode_t::RETCODE_OK);
  } else {
    // Defaults (3 s heartbeat), with the same reliability, durability and depth as the role.
    wq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    wq.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    wq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    wq.history().depth = 32;
    rq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    rq.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    rq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    rq.history().depth = 32;
  }
  Listener listener;
  auto* reader = subscriber->create_datareader(tr, rq, &listener);
  auto* writer = publisher->create_datawriter(tw, wq);
  EXPECT_NE(reader, nullptr);
  EXPECT_NE(writer, nullptr);
  const double t0 = now_s();
  while (listener.matched.load() == 0 && now_s() - t0 < 30.0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_GT(listener.matched.load(), 0) << "no match within 30 s";
  std::this_thread::sleep_for(std::chrono::seconds(1));  // let the writer side match too
  for (int i = 1; i <= kCommands; ++i) {
    ipt::msg::GantryCommand c;
    c.vehicle_id("vehicle-1");
    c.command_id(i);
    c.kind(ipt::msg::GANTRY_MOVE_TO);
    {
      std::lock_guard<std::mutex> lock(listener.mutex);
      listener.sent[i] = now_s();
    }
    writer->write(&c);
    std::this_thread::sleep_for(kPeriod);
  }
  const double end = now_s() + 15.0;
  while (now_s() < end) {
    {
      std::lock_guard<std::mutex> lock(listener.mutex);
      if (static_cast<int>(listener.latency.size()) == kCommands) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  Result r;
  std::vector<double> v;
  {
    std::lock_guard<std::mutex> lock(listener.mutex);
    for (const auto& [id, l] : listener.latency) v.push_back(l);
  }
  r.received = static_cast<int>(v.size());
  if (!v.empty()) {
    r.p50_s = percentile(v, 0.50);
    r.p95_s = percentile(v, 0.95);
    r.max_s = *std::max_element(v.begin(), v.end());
  }
  subscriber->delete_datareader(reader);
  publisher->delete_datawriter(writer);
  return r;
}

}  // namespace

TEST(FieldQosLatency, TunedCommandProfileBeatsDefaultHeartbeatUnder30PercentLoss) {
  const char* env = std::getenv("IPT_FIELD_PROFILES");
  const char* profiles = env != nullptr ? env : IPT_FIELD_PROFILES_PATH;
  ASSERT_EQ(fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(profiles), ReturnCode_t::RETCODE_OK)
      << profiles;
  // Both participants live in this process: turn intraprocess delivery off so every sample really
  // crosses the (lossy) UDP transport, as between two hosts.
  eprosima::fastrtps::LibrarySettingsAttributes lib;
  lib.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(lib);
  const std::uint64_t seed = 20240601;
  const int domain = domain_id();
  const Result tuned = run(true, domain, seed);
  const Result def = run(false, domain, seed);
  std::printf("qos-latency seed=%llu drop=%.0f%% commands=%d period=%lld ms\n", static_cast<unsigned long long>(seed),
              kDropProbability * 100, kCommands, static_cast<long long>(kPeriod.count()));
  std::printf("qos-latency tuned   (field:command_*):          received %d/%d p50 %.3f s p95 %.3f s max %.3f s\n",
              tuned.received, kCommands, tuned.p50_s, tuned.p95_s, tuned.max_s);
  std::printf("qos-latency default (3 s heartbeat):            received %d/%d p50 %.3f s p95 %.3f s max %.3f s\n",
              def.received, kCommands, def.p50_s, def.p95_s, def.max_s);
  EXPECT_EQ(tuned.received, kCommands);
  EXPECT_LE(tuned.p95_s, 1.0) << "tuned p95 " << tuned.p95_s;
  EXPECT_GT(def.p95_s, tuned.p95_s) << "default " << def.p95_s << " tuned " << tuned.p95_s;
}
