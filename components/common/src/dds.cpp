#include "ipt/dds/dds.hpp"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <set>

#include <fastrtps/utils/IPLocator.h>

#include "ipt/common/site.hpp"

namespace ipt::dds {

using eprosima::fastrtps::types::ReturnCode_t;

namespace {
// Expands ${NAME} from the environment in the participant profile's property values (the security
// plugins' file paths of the `secure` set: one profiles file, one identity per process). Fast DDS
// does this itself for every XML text from 2.12 on (eProsima/Fast-DDS#3841); 2.9.1 takes the text
// literally. An unset or empty variable is a configuration error naming it and the property.
void expand_property_env(fdds::DomainParticipantQos& qos, const std::string& profile) {
  for (auto& property : qos.properties().properties()) {
    std::string& value = property.value();
    std::string::size_type from = 0;
    while ((from = value.find("${", from)) != std::string::npos) {
      const auto close = value.find('}', from + 2);
      if (close == std::string::npos) {
        throw config::ConfigError("participant profile '" + profile + "': property " + property.name() +
                                  " has an unterminated ${ in '" + value + "'");
      }
      const std::string var = value.substr(from + 2, close - from - 2);
      const char* env = std::getenv(var.c_str());
      if (env == nullptr || *env == '\0') {
        throw config::ConfigError("participant profile '" + profile + "': property " + property.name() +
                                  " needs the environment variable " + var + ", which is not set");
      }
      value.replace(from, close + 1 - from, env);
      from += std::string(env).size();
    }
  }
}
// A discovery-server client (set "field") takes the server's address from the site file
// (IPT_DS_ADDRESS, IPT_DS_PORT; exported by --site, or the environment), not from the XML: one
// profiles file serves every site. Missing, malformed or unroutable: a configuration error naming it.
void apply_discovery_server(fdds::DomainParticipantQos& qos, const std::string& profile) {
  auto& disc = qos.wire_protocol().builtin.discovery_config;
  if (disc.discoveryProtocol != eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT &&
      disc.discoveryProtocol != eprosima::fastrtps::rtps::DiscoveryProtocol_t::SUPER_CLIENT) {
    return;
  }
  const char* address = std::getenv("IPT_DS_ADDRESS");
  if (address == nullptr || *address == '\0') {
    throw config::ConfigError("participant profile '" + profile +
                              "' is a discovery-server client: the discovery server's address is not set "
                              "(IPT_DS_ADDRESS in the site file given with --site, or in the environment)");
  }
  if (const std::string e = site::ipv4_error(address); !e.empty()) {
    throw config::ConfigError("IPT_DS_ADDRESS (discovery server): " + e);
  }
  int port = 11811;
  if (const char* p = std::getenv("IPT_DS_PORT"); p != nullptr && *p != '\0') {
    char* end = nullptr;
    const long v = std::strtol(p, &end, 10);
    if (*end != '\0' || v < 1 || v > 65535) throw config::ConfigError(std::string("IPT_DS_PORT '") + p + "': expected 1..65535");
    port = static_cast<int>(v);
  }
  if (const std::string e = site::route_error(address, port); !e.empty()) {
    throw config::ConfigError(std::string("discovery server ") + address + ":" + std::to_string(port) +
                              " (IPT_DS_ADDRESS, IPT_DS_PORT) is unreachable from this host: " + e);
  }
  for (auto& server : disc.m_DiscoveryServers) {
    eprosima::fastrtps::rtps::LocatorList_t list;
    eprosima::fastrtps::rtps::Locator_t loc(static_cast<uint32_t>(port));
    eprosima::fastrtps::rtps::IPLocator::setIPv4(loc, address);
    list.push_back(loc);
    server.metatrafficUnicastLocatorList = list;
  }
  spdlog::debug("participant profile '{}': discovery server {}:{}", profile, address, port);
}
// Set when the program loads, before main: one value per process, new on every restart.
const std::int64_t g_incarnation_ns = ipt::time::now_ns();

}  // namespace

std::int64_t incarnation_ns() { return g_incarnation_ns; }

void load_profiles(const std::string& path) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (path.empty()) throw EntityError("no Fast DDS profiles file given (use --profiles FILE)");
  if (loaded.count(path) != 0) return;
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) !=
      ReturnCode_t::RETCODE_OK) {
    throw EntityError("cannot load Fast DDS profiles file '" + path + "'");
  }
  loaded.insert(path);
}

Participant::Participant(const std::string& profiles_path, int domain_id, const std::string& name,
                         const std::string& qos_set)
    : name_(name), profiles_path_(profiles_path), qos_set_(qos_set) {
  const std::string participant_profile = profile("ipt_participant");
  load_profiles(profiles_path);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw config::ConfigError("participant profile '" + participant_profile + "' is not in the profiles file " +
                              profiles_path + (qos_set.empty() ? std::string() : " (QoS set '" + qos_set + "')"));
  }
  expand_property_env(qos, participant_profile);
  apply_discovery_server(qos, participant_profile);
  qos.name(name);
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain_id), qos);
  if (participant_ == nullptr) {
    throw EntityError("cannot create participant '" + name + "' on domain " +
                      std::to_string(domain_id) + " with profile '" + participant_profile + "'");
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    factory->delete_participant(participant_);
    throw EntityError("cannot create publisher/subscriber of participant '" + name + "'");
  }
  spdlog::debug("participant '{}' on domain {} (profile {})", name, domain_id, participant_profile);
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  // Writers and readers are owned by their RAII wrappers and gone by now; remove the rest.
  if (participant_->delete_contained_entities() != ReturnCode_t::RETCODE_OK) {
    spdlog::warn("participant '{}': could not delete all contained entities", name_);
  }
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace ipt::dds
