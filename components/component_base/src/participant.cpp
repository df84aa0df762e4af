#include "p3/dds/participant.h"

#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "p3/dds/log.h"
#include "p3/dds/pubsub.h"
#include "p3/dds/qos_check.h"
#include "p3/dds/security.h"
#include "p3/dds/spdp_serial.h"

namespace p3::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {
// Fast DDS 2.9 serializes XCDR1 only: an endpoint announcing representations without it (e.g.
// Cyclone's XCDR2-only writers) never exchanges a sample with this participant.
bool OffersXcdr1(const fdds::DataRepresentationQosPolicy& r) {
  return r.m_value.empty() || std::find(r.m_value.begin(), r.m_value.end(),
                                        fdds::XCDR_DATA_REPRESENTATION) != r.m_value.end();
}
std::string GuidText(const rtps::GUID_t& g) {
  std::ostringstream os;
  os << g;
  return os.str();
}
std::string PrefixText(const rtps::GuidPrefix_t& p) {
  std::ostringstream os;
  os << p;
  return os.str();
}
}  // namespace

class Participant::DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  explicit DiscoveryListener(Participant* owner) : owner_(owner) {}
  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    if (OffersXcdr1(info.info.m_qos.representation)) return;
    owner_->CountDiscovery("incompatible_writer", info.info.topicName().to_string(),
                           GuidText(info.info.guid()), "DATA_REPRESENTATION");
  }
  void on_participant_discovery(fdds::DomainParticipant*,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    using S = rtps::ParticipantDiscoveryInfo;
    const bool gone =
        info.status == S::REMOVED_PARTICIPANT || info.status == S::DROPPED_PARTICIPANT;
    owner_->NoteParticipant(PrefixText(info.info.m_guid.guidPrefix),
                            info.info.m_participantName.to_string(), gone);
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               rtps::ReaderDiscoveryInfo&& info) override {
    const bool gone = info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER;
    owner_->NoteReader(GuidText(info.info.guid()), info.info.topicName().to_string(),
                       PrefixText(info.info.guid().guidPrefix), gone);
    if (info.status != rtps::ReaderDiscoveryInfo::DISCOVERED_READER) return;
    if (OffersXcdr1(info.info.m_qos.representation)) return;
    owner_->CountDiscovery("incompatible_reader", info.info.topicName().to_string(),
                           GuidText(info.info.guid()), "DATA_REPRESENTATION");
  }

 private:
  Participant* owner_;
};

void Participant::CountDiscovery(const std::string& kind, const std::string& topic,
                                 const std::string& guid, const std::string& what) {
  std::lock_guard<std::mutex> lock(mutex_);
  // Only topics this process uses.
  bool ours = false;
  if (kind == "incompatible_writer") {
    for (ReaderBase* r : readers_) ours = ours || r->topic_name() == topic;
  } else {
    for (WriterBase* w : writers_) ours = ours || w->topic_name() == topic;
  }
  if (!ours) return;
  if (discovery_counters_[kind + "/" + topic + "/" + what]++ == 0) {
    P3_WARN(
        "%s: remote %s %s offers no XCDR1 data representation (%s); Fast DDS 2.9 speaks "
        "XCDR1 only, so no sample will flow between them; counted as %s/%s/%s",
        topic.c_str(), kind == "incompatible_writer" ? "writer" : "reader", guid.c_str(),
        what.c_str(), kind.c_str(), topic.c_str(), what.c_str());
  }
}

void Participant::NoteParticipant(const std::string& prefix, const std::string& name, bool gone) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (gone) {
    participant_names_.erase(prefix);
    for (auto it = remote_readers_.begin(); it != remote_readers_.end();)
      it = it->second.second == prefix ? remote_readers_.erase(it) : std::next(it);
  } else {
    participant_names_[prefix] = name;
  }
  discovery_cv_.notify_all();
}

void Participant::NoteReader(const std::string& guid, const std::string& topic,
                             const std::string& prefix, bool gone) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (gone) {
    remote_readers_.erase(guid);
  } else {
    remote_readers_[guid] = {topic, prefix};
  }
  discovery_cv_.notify_all();
}

std::string Participant::NameOfLocked(const std::string& prefix) const {
  const auto it = participant_names_.find(prefix);
  return it == participant_names_.end() || it->second.empty() ? prefix : it->second;
}

std::string Participant::DescribeReaders(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<std::string, int> names;
  for (const auto& [guid, r] : remote_readers_) {
    if (r.first == topic) ++names[NameOfLocked(r.second)];
  }
  if (names.empty()) return "none";
  std::string out;
  for (const auto& [name, n] : names) {
    out += (out.empty() ? "" : ", ") + name + (n > 1 ? " (x" + std::to_string(n) + ")" : "");
  }
  return out;
}

std::vector<std::string> Participant::WaitForReaderParticipants(
    const std::vector<std::string>& names, const std::vector<std::string>& topics,
    double timeout_s) const {
  std::unique_lock<std::mutex> lock(mutex_);
  auto missing = [&] {
    std::vector<std::string> out;
    for (const std::string& want : names) {
      bool found = false;
      for (const auto& [guid, r] : remote_readers_) {
        found = found || (NameOfLocked(r.second) == want &&
                          std::find(topics.begin(), topics.end(), r.first) != topics.end());
      }
      if (!found) out.push_back(want);
    }
    return out;
  };
  discovery_cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                         [&] { return missing().empty(); });
  return missing();
}

std::map<std::string, uint64_t> Participant::discovery_counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return discovery_counters_;
}

namespace {
// load_XML_profiles_file adds profiles to a process-wide table: load each file once.
void LoadProfilesOnce(const std::string& file) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(file)) return;
  ValidateQosXml(file);  // Fast DDS accepts e.g. a negative depth without a word
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot load Fast DDS profiles from " + file);
  }
  loaded.insert(file);
}
// P3_DOMAIN_OFFSET (environment) shifts every domain id, modulo 232 (the highest id the
// default RTPS port mapping allows): concurrent test runs of several checkouts on one host
// then do not see each other. Unset: ids as given.
int EffectiveDomain(int domain) {
  const char* env = std::getenv("P3_DOMAIN_OFFSET");
  if (!env || !*env) return domain;
  return (domain + std::atoi(env)) % 232;
}
// DDS-Security (launch scripts --secure): with P3_SECURITY_DIR set, the participant gets the
// builtin plugins and the files of its identity (its name) from that PKI folder, checked
// first so that a bad file is named instead of Fast DDS's "Problem creating RTPSParticipant".
void ApplySecurity(const std::string& identity, fdds::DomainParticipantQos* qos) {
  const char* dir = std::getenv("P3_SECURITY_DIR");
  auto& props = qos->properties().properties();
  if (!dir || !*dir) {
    for (const auto& p : props) {
      if (p.name().rfind("dds.sec.", 0) == 0) {
        throw std::runtime_error("the participant profile enables DDS-Security (" + p.name() +
                                 ") but P3_SECURITY_DIR names no PKI folder (--secure DIR)");
      }
    }
    return;
  }
  const SecurityFiles files = SecurityFilesFor(dir, identity);
  const std::vector<std::string> problems = CheckSecurityFiles(files);
  if (!problems.empty()) {
    std::string what = "DDS-Security files of '" + identity + "' are not usable:";
    for (const auto& p : problems) what += "\n  " + p;
    throw std::runtime_error(what);
  }
  for (const auto& prop : SecurityProperties(files)) {
    props.erase(std::remove_if(props.begin(), props.end(),
                               [&](const eprosima::fastrtps::rtps::Property& p) {
                                 return p.name() == prop.first;
                               }),
                props.end());
    props.emplace_back(prop.first, prop.second);
  }
  P3_DEBUG("DDS-Security: identity %s from %s", identity.c_str(), dir);
  // Fast DDS 2.9's discovery race under security (spdp_serial.h); P3_SPDP_SERIAL=0 turns the
  // workaround off (to measure it).
  const char* serial = std::getenv("P3_SPDP_SERIAL");
  if (serial && std::string(serial) == "0") {
    P3_INFO("DDS-Security: SPDP reception not serialized (P3_SPDP_SERIAL=0)");
    return;
  }
  int shm_removed = 0;
  const int wrapped = SerializeSpdpReception(qos, &shm_removed);
  if (shm_removed > 0 && !qos->transport().use_builtin_transports &&
      qos->transport().user_transports.empty()) {
    throw std::runtime_error(
        "DDS-Security needs a UDP transport: secured participants drop shared memory (Fast DDS "
        "2.9 discovery race, p3/dds/spdp_serial.h); use a profile with UDP, e.g. "
        "participant_udp");
  }
  if (shm_removed > 0) {
    P3_INFO(
        "DDS-Security: shared memory off, UDP only (Fast DDS 2.9 discovery race, spdp_serial.h)");
  }
  P3_DEBUG("DDS-Security: SPDP reception serialized on %d transport(s)", wrapped);
}
}  // namespace

Participant::Participant(const NodeOptions& options)
    : listener_(new DiscoveryListener(this)),
      options_(options),
      qos_file_(ResolveQosFile(options.qos_file)) {
  LoadProfilesOnce(qos_file_);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options_.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("no participant profile '" + options_.participant_profile + "' in " +
                             qos_file_);
  }
  qos.name(options_.name);
  ApplySecurity(options_.name, &qos);
  // The listener gets discovery callbacks only; entity statuses stay with the entities.
  participant_ = factory->create_participant(EffectiveDomain(options_.domain), qos, listener_.get(),
                                             fdds::StatusMask::none());
  if (!participant_) {
    throw std::runtime_error("cannot create participant on domain " +
                             std::to_string(options_.domain));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw std::runtime_error("cannot create publisher/subscriber");
  P3_DEBUG("participant '%s' domain %d profile %s from %s", options_.name.c_str(), options_.domain,
           options_.participant_profile.c_str(), qos_file_.c_str());
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::Topic(const std::string& topic_name,
                                const std::function<fdds::TopicDataType*()>& make_type) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(topic_name);
  if (it != topics_.end()) return it->second;
  fdds::TypeSupport type(make_type());
  // Cyclone DDS 0.10 rejects endpoints that carry XTypes type information (PID 75 invalid).
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  std::string type_name = type.get_type_name();
  if (!participant_->find_type(type_name).empty()) {
    // already registered by another topic of the same type
  } else if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot register type " + type_name);
  }
  fdds::Topic* topic = participant_->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (!topic) throw std::runtime_error("cannot create topic " + topic_name);
  topics_[topic_name] = topic;
  return topic;
}

void Participant::Register(WriterBase* w) {
  std::lock_guard<std::mutex> lock(mutex_);
  writers_.push_back(w);
}
void Participant::Register(ReaderBase* r) {
  std::lock_guard<std::mutex> lock(mutex_);
  readers_.push_back(r);
}
void Participant::Unregister(WriterBase* w) {
  std::lock_guard<std::mutex> lock(mutex_);
  writers_.erase(std::remove(writers_.begin(), writers_.end(), w), writers_.end());
}
void Participant::Unregister(ReaderBase* r) {
  std::lock_guard<std::mutex> lock(mutex_);
  readers_.erase(std::remove(readers_.begin(), readers_.end(), r), readers_.end());
}
std::vector<WriterBase*> Participant::writers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return writers_;
}
std::vector<ReaderBase*> Participant::readers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return readers_;
}

}  // namespace p3::dds
