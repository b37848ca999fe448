// DDS side of the fleet tools: IDL <-> record conversion, and readers/writers sized for a fleet.
//
// Fast DDS defaults to max_instances = 10 per reader/writer, and an operator's replacement
// profiles file may not bound its roles: a monitor of 50 vehicles and 500 nodes would silently
// keep only 10 of them. FleetReader/FleetWriter take the role profile of the participant's QoS
// set (Participant::profile) unchanged and only size the instance limits (max_instances, and
// max_samples to match), so the profiles file still decides reliability, durability, depth and
// timing.
#pragma once

#include <spdlog/spdlog.h>

#include "alignmentPubSubTypes.h"
#include "gantryPubSubTypes.h"
#include "ipt/dds/dds.hpp"
#include "ipt/fleet/records.hpp"
#include "missionPubSubTypes.h"
#include "nodePubSubTypes.h"

namespace ipt::fleet {

namespace fdds = eprosima::fastdds::dds;

MissionUpdate to_record(const ipt::msg::MissionStatus& s);
EstimateUpdate to_record(const ipt::msg::AlignmentEstimate& s);
CloudUpdate to_record(const ipt::msg::ParticleCloud& s);
GantryUpdate to_record(const ipt::msg::GantryState& s);
NodeStatusUpdate to_record(const ipt::msg::NodeStatus& s);
NodeDataUpdate to_record(const ipt::msg::NodeData& s);
NodeDataAckOut to_record(const ipt::msg::NodeDataAck& s);

void to_msg(const MissionUpdate& r, ipt::msg::MissionStatus& s);
void to_msg(const EstimateUpdate& r, ipt::msg::AlignmentEstimate& s);
void to_msg(const CloudUpdate& r, ipt::msg::ParticleCloud& s);
void to_msg(const GantryUpdate& r, ipt::msg::GantryState& s);
void to_msg(const NodeStatusUpdate& r, ipt::msg::NodeStatus& s);
void to_msg(const NodeDataUpdate& r, ipt::msg::NodeData& s);
void to_msg(const NodeDataAckOut& r, const std::string& acker_id, ipt::msg::NodeDataAck& s);

// Raises the instance limits of a history to `max_instances` keyed instances.
template <class Qos>
void size_for_fleet(Qos& qos, int max_instances) {
  const int depth = qos.history().kind == fdds::KEEP_LAST_HISTORY_QOS ? std::max(1, qos.history().depth)
                                                                      : 64;
  qos.resource_limits().max_instances = max_instances;
  qos.resource_limits().max_samples_per_instance = depth;
  qos.resource_limits().max_samples = max_instances * depth;
  qos.resource_limits().allocated_samples = std::min(100, max_instances * depth);
}

template <class P>
class FleetWriter {
 public:
  using Type = typename P::type;
  FleetWriter(ipt::dds::Participant& participant, const std::string& topic_name,
              const std::string& profile, int max_instances)
      : participant_(participant) {
    fdds::Topic* t = participant.template topic<P>(topic_name);
    fdds::DataWriterQos qos = ipt::dds::writer_qos(participant, profile, topic_name);
    size_for_fleet(qos, max_instances);
    writer_ = participant.publisher()->create_datawriter(t, qos, &listener_, fdds::StatusMask::all());
    if (writer_ == nullptr) {
      throw ipt::dds::EntityError("cannot create writer on " + topic_name + " with profile '" +
                                  participant.profile(profile) + "'");
    }
  }
  ~FleetWriter() { participant_.publisher()->delete_datawriter(writer_); }
  FleetWriter(const FleetWriter&) = delete;
  FleetWriter& operator=(const FleetWriter&) = delete;

  bool write(Type& sample, std::int64_t source_time_ns) {
    ipt::dds::stamp(sample.meta(), ++sequence_, source_time_ns, ipt::msg::kSchemaVersion);
    return writer_->write(&sample);
  }
  int matched() const { return listener_.matched.load(); }
  bool wait_acknowledged(std::chrono::milliseconds timeout) {
    eprosima::fastrtps::Duration_t d(static_cast<double>(timeout.count()) / 1000.0);
    return writer_->wait_for_acknowledgments(d) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

 private:
  struct Listener : fdds::DataWriterListener {
    void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
      matched.store(s.current_count);
    }
    std::atomic<int> matched{0};
  };
  ipt::dds::Participant& participant_;
  Listener listener_;
  fdds::DataWriter* writer_{nullptr};
  std::uint64_t sequence_{0};
};

template <class P>
class FleetReader {
 public:
  using Type = typename P::type;
  using Callback = std::function<void(const Type&, std::int64_t reception_ns)>;
  FleetReader(ipt::dds::Participant& participant, const std::string& topic_name,
              const std::string& profile, int max_instances, Callback cb)
      : participant_(participant), listener_(std::move(cb)) {
    fdds::Topic* t = participant.template topic<P>(topic_name);
    fdds::DataReaderQos qos = ipt::dds::reader_qos(participant, profile, topic_name);
    size_for_fleet(qos, max_instances);
    reader_ = participant.subscriber()->create_datareader(t, qos, &listener_, fdds::StatusMask::all());
    if (reader_ == nullptr) {
      throw ipt::dds::EntityError("cannot create reader on " + topic_name + " with profile '" +
                                  participant.profile(profile) + "'");
    }
  }
  ~FleetReader() {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  FleetReader(const FleetReader&) = delete;
  FleetReader& operator=(const FleetReader&) = delete;
  int matched() const { return listener_.matched.load(); }

 private:
  struct Listener : fdds::DataReaderListener {
    explicit Listener(Callback c) : cb(std::move(c)) {}
    void on_data_available(fdds::DataReader* reader) override {
      Type sample;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&sample, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) cb(sample, info.reception_timestamp.to_ns());
      }
    }
    void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
      matched.store(s.current_count);
    }
    Callback cb;
    std::atomic<int> matched{0};
  };
  ipt::dds::Participant& participant_;
  Listener listener_;
  fdds::DataReader* reader_{nullptr};
};

}  // namespace ipt::fleet
