// RAII ownership of Fast DDS entities, created by profile name from one XML profiles file.
//
//   ipt::dds::Participant p(ctx.options.profiles_path, ctx.options.domain_id, "ipt-actuator");
//   ipt::dds::Writer<ipt::msg::GantryStatePubSubType> w(p, ipt::dds::topics::kGantryState, "state_writer");
//   ipt::dds::Reader<ipt::msg::GantryCommandPubSubType> r(p, ipt::dds::topics::kGantryCommand,
//       "command_reader", [](const ipt::msg::GantryCommand& c, const ipt::dds::SampleContext&) {...});
//
// Writers and readers must be destroyed before their Participant (declare them after it).
// Creation failures throw EntityError naming the entity and the profile.
#pragma once

#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "common.h"  // generated from idl/common.idl: ipt::msg::kSchemaVersion
#include "ipt/common/config.hpp"
#include "ipt/common/time.hpp"

namespace ipt::dds {

namespace fdds = eprosima::fastdds::dds;

class EntityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Topic names, one place.
namespace topics {
inline constexpr const char* kTransmitterSample = "ipt/TransmitterSample";
inline constexpr const char* kReceiverSample = "ipt/ReceiverSample";
inline constexpr const char* kMeasurementRequest = "ipt/MeasurementRequest";
inline constexpr const char* kMeasurementAnswer = "ipt/MeasurementAnswer";
inline constexpr const char* kGantryCommand = "ipt/GantryCommand";
inline constexpr const char* kGantryState = "ipt/GantryState";
inline constexpr const char* kAlignmentControl = "ipt/AlignmentControl";
inline constexpr const char* kAlignmentEstimate = "ipt/AlignmentEstimate";
inline constexpr const char* kParticleCloud = "ipt/ParticleCloud";
inline constexpr const char* kMissionCommand = "ipt/MissionCommand";
inline constexpr const char* kMissionStatus = "ipt/MissionStatus";
// MissionStatus type again: the final status of each mission, once (role record).
inline constexpr const char* kMissionRecord = "ipt/MissionRecord";
inline constexpr const char* kNodeStatus = "ipt/NodeStatus";
inline constexpr const char* kNodeData = "ipt/NodeData";
inline constexpr const char* kNodeDataAck = "ipt/NodeDataAck";
}  // namespace topics

// Profile names of the QoS roles in deploy/qos/profiles.xml (of the default set; see Participant).
namespace roles {
inline constexpr const char* kStreamWriter = "stream_writer";
inline constexpr const char* kStreamReader = "stream_reader";
inline constexpr const char* kCommandWriter = "command_writer";
inline constexpr const char* kCommandReader = "command_reader";
inline constexpr const char* kStateWriter = "state_writer";
inline constexpr const char* kStateReader = "state_reader";
inline constexpr const char* kRecordWriter = "record_writer";
inline constexpr const char* kRecordReader = "record_reader";
inline constexpr const char* kFieldLinkWriter = "field_link_writer";
inline constexpr const char* kFieldLinkReader = "field_link_reader";
}  // namespace roles

// Loads an XML profiles file once per process (Fast DDS keeps profiles globally).
void load_profiles(const std::string& path);

// The profiles file holds one set of profiles per kind of site: the default set (one host,
// simple discovery: "ipt_participant", "command_writer", ...) and named sets whose profiles carry
// the set's name as a prefix ("field:ipt_participant", "field:command_writer", ...; the
// multi-host field deployment). `qos_set` picks one ("" = the default set) for the participant
// and for every writer and reader created on it.
inline std::string profile_name(const std::string& qos_set, const std::string& profile) {
  return qos_set.empty() ? profile : qos_set + ":" + profile;
}

class Participant {
 public:
  Participant(const std::string& profiles_path, int domain_id, const std::string& name,
              const std::string& qos_set = "");
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // Registers TopicDataType P once and returns the (shared) topic of that name.
  template <class P>
  fdds::Topic* topic(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    fdds::TypeSupport type(new P());
    const std::string type_name = type.get_type_name();
    if (participant_->find_type(type_name).empty() &&
        type.register_type(participant_) != ReturnCode::RETCODE_OK) {
      throw EntityError("cannot register type " + type_name);
    }
    fdds::Topic* t = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw EntityError("cannot create topic " + name + " of type " + type_name);
    topics_[name] = t;
    return t;
  }

  fdds::Publisher* publisher() { return publisher_; }
  fdds::Subscriber* subscriber() { return subscriber_; }
  fdds::DomainParticipant* get() { return participant_; }
  const std::string& name() const { return name_; }
  // The full profile name of a role in this participant's QoS set.
  std::string profile(const std::string& role) const { return profile_name(qos_set_, role); }
  const std::string& profiles_path() const { return profiles_path_; }

 private:
  using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
  std::string name_;
  std::string profiles_path_;
  std::string qos_set_;
  fdds::DomainParticipant* participant_{nullptr};
  fdds::Publisher* publisher_{nullptr};
  fdds::Subscriber* subscriber_{nullptr};
  std::map<std::string, fdds::Topic*> topics_;
  std::mutex mutex_;
};

// The QoS of a role in the participant's set. A profile the file does not hold is a configuration
// error (the component exits 78 naming it), not an internal one.
inline fdds::DataWriterQos writer_qos(Participant& participant, const std::string& role, const std::string& topic) {
  fdds::DataWriterQos qos;
  if (participant.publisher()->get_datawriter_qos_from_profile(participant.profile(role), qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw config::ConfigError("QoS profile '" + participant.profile(role) + "' (writer on " + topic +
                              ") is not in the profiles file " + participant.profiles_path());
  }
  return qos;
}
inline fdds::DataReaderQos reader_qos(Participant& participant, const std::string& role, const std::string& topic) {
  fdds::DataReaderQos qos;
  if (participant.subscriber()->get_datareader_qos_from_profile(participant.profile(role), qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw config::ConfigError("QoS profile '" + participant.profile(role) + "' (reader on " + topic +
                              ") is not in the profiles file " + participant.profiles_path());
  }
  return qos;
}

// This process's incarnation: its start time (the first call), ns since Unix epoch. Every sample
// it writes carries it, so a reader tells a restarted peer from one that just went quiet.
std::int64_t incarnation_ns();

// Fills the SampleMeta of an outgoing sample: version, per-writer sequence, publish time,
// incarnation.
template <class Meta>
void stamp(Meta& meta, std::uint64_t sequence_number, std::int64_t source_time_ns,
           std::uint16_t version) {
  meta.version(version);
  meta.sequence_number(sequence_number);
  meta.source_time_ns(source_time_ns);
  meta.publish_time_ns(ipt::time::now_ns());
  meta.incarnation_ns(incarnation_ns());
}

struct WriterEvents {
  std::function<void(int current_count)> on_matched;         // readers matched changed
  std::function<void()> on_offered_deadline_missed;
};

template <class P>
class Writer {
 public:
  using Type = typename P::type;

  Writer(Participant& participant, const std::string& topic_name, const std::string& profile,
         WriterEvents events = {})
      : participant_(participant), listener_(std::move(events)) {
    fdds::Topic* t = participant.template topic<P>(topic_name);
    const std::string full = participant.profile(profile);
    writer_ = participant.publisher()->create_datawriter(t, writer_qos(participant, profile, topic_name),
                                                         &listener_, fdds::StatusMask::all());
    if (writer_ == nullptr) {
      throw EntityError("cannot create writer on " + topic_name + " with profile '" + full +
                        "' (is it in the profiles file?)");
    }
  }
  ~Writer() {
    if (writer_ != nullptr) participant_.publisher()->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Writes `sample`, first stamping its meta with the next sequence number. Returns false when
  // DDS refused it (e.g. resource limits); the caller decides whether that is an error.
  bool write(Type& sample, std::int64_t source_time_ns = 0) {
    const std::int64_t t = source_time_ns != 0 ? source_time_ns : ipt::time::now_ns();
    stamp(sample.meta(), ++sequence_, t, ipt::msg::kSchemaVersion);
    return writer_->write(&sample);
  }

  int matched() const { return listener_.matched.load(); }
  fdds::DataWriter* get() { return writer_; }

  // Blocks up to `timeout` until every reliable reader acknowledged what was written.
  bool wait_acknowledged(std::chrono::milliseconds timeout) {
    eprosima::fastrtps::Duration_t d(static_cast<double>(timeout.count()) / 1000.0);
    return writer_->wait_for_acknowledgments(d) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

 private:
  struct Listener : fdds::DataWriterListener {
    explicit Listener(WriterEvents e) : events(std::move(e)) {}
    void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
      matched.store(s.current_count);
      if (events.on_matched) events.on_matched(s.current_count);
    }
    void on_offered_deadline_missed(fdds::DataWriter*,
                                    const fdds::OfferedDeadlineMissedStatus&) override {
      if (events.on_offered_deadline_missed) events.on_offered_deadline_missed();
    }
    WriterEvents events;
    std::atomic<int> matched{0};
  };

  Participant& participant_;
  Listener listener_;
  fdds::DataWriter* writer_{nullptr};
  std::uint64_t sequence_{0};
};

struct SampleContext {
  std::int64_t source_timestamp_ns;  // DDS source timestamp
  std::int64_t reception_timestamp_ns;
};

struct ReaderEvents {
  std::function<void(int current_count)> on_matched;  // writers matched changed
  std::function<void()> on_deadline_missed;           // a stream/state source went silent
  std::function<void(int alive_count)> on_liveliness_changed;
};

// Calls `on_sample` from a Fast DDS thread for each valid sample. Keep the callback short and
// thread-safe (hand off to the component's own thread when work is heavy).
template <class P>
class Reader {
 public:
  using Type = typename P::type;
  using Callback = std::function<void(const Type&, const SampleContext&)>;

  Reader(Participant& participant, const std::string& topic_name, const std::string& profile,
         Callback on_sample, ReaderEvents events = {})
      : participant_(participant), listener_(std::move(on_sample), std::move(events)) {
    fdds::Topic* t = participant.template topic<P>(topic_name);
    const std::string full = participant.profile(profile);
    reader_ = participant.subscriber()->create_datareader(t, reader_qos(participant, profile, topic_name),
                                                          &listener_, fdds::StatusMask::all());
    if (reader_ == nullptr) {
      throw EntityError("cannot create reader on " + topic_name + " with profile '" + full +
                        "' (is it in the profiles file?)");
    }
  }
  ~Reader() {
    if (reader_ != nullptr) {
      reader_->set_listener(nullptr);
      participant_.subscriber()->delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  int matched() const { return listener_.matched.load(); }
  fdds::DataReader* get() { return reader_; }

 private:
  struct Listener : fdds::DataReaderListener {
    Listener(Callback cb, ReaderEvents e) : on_sample(std::move(cb)), events(std::move(e)) {}
    void on_data_available(fdds::DataReader* reader) override {
      Type sample;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&sample, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        SampleContext ctx{info.source_timestamp.to_ns(), info.reception_timestamp.to_ns()};
        on_sample(sample, ctx);
      }
    }
    void on_subscription_matched(fdds::DataReader*,
                                 const fdds::SubscriptionMatchedStatus& s) override {
      matched.store(s.current_count);
      if (events.on_matched) events.on_matched(s.current_count);
    }
    void on_requested_deadline_missed(fdds::DataReader*,
                                      const fdds::RequestedDeadlineMissedStatus&) override {
      if (events.on_deadline_missed) events.on_deadline_missed();
    }
    void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
      if (events.on_liveliness_changed) events.on_liveliness_changed(s.alive_count);
    }
    Callback on_sample;
    ReaderEvents events;
    std::atomic<int> matched{0};
  };

  Participant& participant_;
  Listener listener_;
  fdds::DataReader* reader_{nullptr};
};

}  // namespace ipt::dds
