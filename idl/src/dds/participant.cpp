#include "jointnet/dds/participant.hpp"
#include "jointnet/error.hpp"

#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/paths.hpp"

#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <sstream>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <memory>

namespace jointnet::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

/// Fast DDS 2.9.1's DomainParticipantFactory destructor, run among the static destructors at
/// process exit, sleeps 100 ms before it stops Fast DDS's log thread
/// (src/cpp/fastdds/domain/DomainParticipantFactory.cpp): every jointnet process that used DDS
/// took 100 ms longer to exit (a node's stop, a run's end, each step of a test). Every
/// jointnet::dds::Participant deletes its DomainParticipant itself, so nothing is left for that
/// destructor to wait for: an extra reference to the factory, never released, keeps it from
/// running, and an exit handler flushes Fast DDS's log instead, so no message it queued is lost.
/// (A participant still alive at exit is then not deleted by Fast DDS: none should be.)
void skip_the_factorys_exit_sleep(fdds::DomainParticipantFactory&) {
  static const bool done = [] {
    static auto* keep = new std::shared_ptr<fdds::DomainParticipantFactory>(
        fdds::DomainParticipantFactory::get_shared_instance());
    (void)keep;
    static const pid_t owner = ::getpid();
    // Not in a forked child that exits (e.g. a solver's exit()): it has no log thread to wait for.
    std::atexit([] {
      if (::getpid() == owner) fdds::Log::Flush();
    });
    return true;
  }();
  (void)done;
}

}  // namespace

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::filesystem::path find_qos_file(const std::string& explicit_path) {
  namespace fs = std::filesystem;
  auto check = [](const fs::path& p, const char* origin) {
    if (!fs::is_regular_file(p))
      throw ConfigError("QoS profile file " + p.string() + " (from " + origin +
                        ") does not exist or is not a regular file");
    return p;
  };
  if (!explicit_path.empty()) return check(explicit_path, "--qos-file");
  if (const char* env = std::getenv("JOINTNET_QOS_FILE"); env != nullptr && *env != '\0')
    return check(env, "$JOINTNET_QOS_FILE");
  return check(default_qos_file(), "share/jointnet/qos of this installation or build tree");
}

int resolve_domain(std::optional<int> cli_domain) {
  constexpr int kMaxDomain = kMaxDomainId;
  std::string origin = "--domain";
  long value = 0;
  if (cli_domain) {
    value = *cli_domain;
  } else if (const char* env = std::getenv("JOINTNET_DOMAIN"); env != nullptr && *env != '\0') {
    origin = "$JOINTNET_DOMAIN";
    char* end = nullptr;
    errno = 0;
    value = std::strtol(env, &end, 10);
    if (errno != 0 || end == env || *end != '\0')
      throw ConfigError("$JOINTNET_DOMAIN = '" + std::string(env) +
                        "' is not an integer (expected a DDS domain id 0.." +
                        std::to_string(kMaxDomain) + ")");
  } else {
    return 0;
  }
  if (value < 0 || value > kMaxDomain)
    throw ConfigError(origin + " = " + std::to_string(value) +
                      " is out of range (expected a DDS domain id 0.." +
                      std::to_string(kMaxDomain) + ")" +
                      (value == kMaxDomain + 1
                           ? ": on 232 the 64 initial peers every jointnet participant probes get "
                             "port numbers above 65535, and Fast DDS exits"
                           : ""));
  return static_cast<int>(value);
}

std::string resolve_qos_variant(const std::string& variant) {
  return variant == "reliable" ? std::string() : variant;
}

void Notifier::notify() noexcept {
  {
    std::lock_guard lock(mutex_);
    ++generation_;
  }
  cv_.notify_all();
}

std::uint64_t Notifier::generation() const noexcept {
  std::lock_guard lock(mutex_);
  return generation_;
}

std::uint64_t Notifier::wait_until(std::uint64_t seen,
                                   std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  cv_.wait_until(lock, deadline, [&] { return generation_ != seen; });
  return generation_;
}

/// Stores when each remote participant, and each remote endpoint's topic, was first discovered
/// (nothing else: no logic in a DDS listener), and wakes waiters. Bounded: at most kMaxNames
/// names of each kind are kept.
class Participant::DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  explicit DiscoveryListener(ParticipantOptions::ParticipantEvent forward)
      : forward_(std::move(forward)) {}
  void on_participant_discovery(
      fdds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    if (info.status == Info::DISCOVERED_PARTICIPANT)
      record(participants_, info.info.m_participantName.to_string());
    if (!forward_) return;
    std::ostringstream guid;
    guid << info.info.m_guid;
    forward_(guid.str(), info.info.m_participantName.to_string(),
             info.status == Info::DISCOVERED_PARTICIPANT ||
                 info.status == Info::CHANGED_QOS_PARTICIPANT);
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER)
      record(readers_, info.info.topicName().to_string());
  }
  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER)
      record(writers_, info.info.topicName().to_string());
  }
  std::int64_t participant(const std::string& name) const { return first(participants_, name); }
  std::int64_t endpoint(const std::string& topic, bool writer) const {
    return first(writer ? writers_ : readers_, topic);
  }
  bool wait(const std::string& writer_topic, const std::string& reader_topic,
            std::chrono::steady_clock::time_point deadline) const {
    std::unique_lock lock(mutex_);
    return cv_.wait_until(lock, deadline, [&] {
      return (writer_topic.empty() || writers_.count(writer_topic) > 0) &&
             (reader_topic.empty() || readers_.count(reader_topic) > 0);
    });
  }

 private:
  using Firsts = std::map<std::string, std::int64_t>;
  const ParticipantOptions::ParticipantEvent forward_;
  void record(Firsts& to, std::string name) {
    const std::int64_t now = monotonic_ns();
    {
      std::lock_guard lock(mutex_);
      if (to.size() < kMaxNames) to.emplace(std::move(name), now);
    }
    cv_.notify_all();
  }
  std::int64_t first(const Firsts& from, const std::string& name) const {
    std::lock_guard lock(mutex_);
    const auto it = from.find(name);
    return it == from.end() ? 0 : it->second;
  }
  static constexpr std::size_t kMaxNames = 256;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  Firsts participants_, readers_, writers_;
};

std::int64_t Participant::discovered_ns(const std::string& name) const {
  return discovery_->participant(name);
}

std::int64_t Participant::remote_endpoint_ns(const std::string& topic, bool writer) const {
  return discovery_->endpoint(topic, writer);
}

bool Participant::wait_for_remote_endpoints(const std::string& writer_topic,
                                            const std::string& reader_topic,
                                            std::chrono::steady_clock::time_point deadline) const {
  return discovery_->wait(writer_topic, reader_topic, deadline);
}

Participant::Participant(const ParticipantOptions& options)
    : discovery_(std::make_unique<DiscoveryListener>(options.on_participant)),
      domain_(options.domain),
      qos_file_(find_qos_file(options.qos_file)),
      profile_(options.profile.empty() ? kDefaultParticipantProfile : options.profile),
      variant_(resolve_qos_variant(options.qos_variant)),
      impairment_(options.impairment) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  skip_the_factorys_exit_sleep(*factory);
  if (factory->load_XML_profiles_file(qos_file_.string()) != ReturnCode_t::RETCODE_OK)
    throw ConfigError("QoS profile file " + qos_file_.string() +
                      " could not be loaded (Fast DDS rejected the XML; see its log above)");
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(profile_, qos) != ReturnCode_t::RETCODE_OK) {
    if (options.fallback_profile.empty() ||
        factory->get_participant_qos_from_profile(options.fallback_profile, qos) !=
            ReturnCode_t::RETCODE_OK)
      throw ConfigError("QoS profile file " + qos_file_.string() + " has no participant profile '" +
                        profile_ + "'" +
                        (options.fallback_profile.empty()
                             ? std::string()
                             : " nor '" + options.fallback_profile + "'"));
    profile_ = options.fallback_profile;
  }
  qos.name(options.name);            // the only field not taken from the profile
  if (options.security.enabled()) {  // added to the profile's properties, never a hand-made QoS
    check_security_files(options.security);
    // Checked before Fast DDS sees them: its own refusal is only in its log.
    if (const std::string why = diagnose_security_files(options.security); !why.empty())
      throw ConfigError(security_refusal(options.security, why));
    for (const auto& [name, value] : security_properties(options.security))
      qos.properties().properties().emplace_back(name, value);
  }
  {
    // Never take a shared-memory port a dead process left: live senders may still map its old
    // segment (Fast DDS 2.9.1; see DeadShmPortGuard). Held only while the participant is made.
    const DeadShmPortGuard dead_ports(domain_);
    const std::vector<pid_t> threads_before =
        options.lower_event_thread ? process_threads() : std::vector<pid_t>{};
    participant_ =
        factory->create_participant(domain_, qos, discovery_.get(), fdds::StatusMask::none());
    if (participant_ != nullptr && options.lower_event_thread)
      event_thread_ = lower_event_threads(threads_before);
    else
      event_thread_.note = "not asked to lower it";
  }
  if (participant_ != nullptr) {
    const auto& lease = qos.wire_protocol().builtin.discovery_config.leaseDuration;
    lease_ns_ = lease == eprosima::fastrtps::c_TimeInfinite
                    ? 0
                    : std::int64_t{lease.seconds} * 1'000'000'000 + lease.nanosec;
  }
  if (participant_ == nullptr && options.security.enabled())
    throw ConfigError(security_refusal(options.security, {}));
  if (participant_ == nullptr)
    throw Error(ExitCode::kError, "could not create a DDS participant on domain " +
                                      std::to_string(domain_) + " with profile '" + profile_ +
                                      "' of " + qos_file_.string());
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw Error(ExitCode::kError, "could not create the DDS publisher/subscriber of participant '" +
                                      options.name + "'");
  }
  if (!variant_.empty()) {  // the variant must name loop profiles of this file
    fdds::DataWriterQos wq;
    fdds::DataReaderQos rq;
    const std::string w = "loop_writer." + variant_, r = "loop_reader." + variant_;
    if (publisher_->get_datawriter_qos_from_profile(w, wq) != ReturnCode_t::RETCODE_OK ||
        subscriber_->get_datareader_qos_from_profile(r, rq) != ReturnCode_t::RETCODE_OK) {
      participant_->delete_contained_entities();
      factory->delete_participant(participant_);
      participant_ = nullptr;
      throw ConfigError("QoS variant '" + variant_ + "' (--qos-variant): " + qos_file_.string() +
                        " has no profiles " + w + " / " + r +
                        " (expected reliable, best_effort, datasharing or "
                        "datasharing_best_effort)");
    }
    loop_unkeyed_ = wq.data_sharing().kind() != fdds::OFF;
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  TeardownGuard guard;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::topic_impl(const std::string& name, fdds::TopicDataType* (*make)(),
                                     bool unkeyed) {
  std::lock_guard lock(mutex_);
  if (auto it = topics_.find(name); it != topics_.end()) return it->second;
  fdds::TypeSupport type(make());
  const std::string type_name = type.get_type_name();
  if (types_.find(type_name) == types_.end()) {  // one registration per type, many topics
    // Announce no TypeObject/TypeInformation in discovery. Otherwise Fast DDS 2.9 rebuilds every
    // remote endpoint's COMPLETE TypeObject into a DynamicType on its receive threads
    // (PDP::check_and_notify_type_discovery), concurrently, and TypeObjectFactory crashes
    // (SIGSEGV in DynamicType::get_all_members, seen in jointnet-plant). Nothing needs them:
    // per-joint topics replaced the content filters that evaluated on the TypeObject.
    type->auto_fill_type_object(false);
    type->auto_fill_type_information(false);
    if (unkeyed) type->m_isGetKeyDefined = false;  // data-sharing loop variant (loop_unkeyed_)
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
      throw Error(ExitCode::kError,
                  "could not register the DDS type " + type_name + " of topic " + name);
    types_.emplace(type_name, type);
  }
  fdds::Topic* topic = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) throw Error(ExitCode::kError, "could not create DDS topic " + name);
  topics_.emplace(name, topic);
  return topic;
}

namespace detail {
void throw_entity_error(const char* what, const std::string& topic, const std::string& profile,
                        const Participant& participant) {
  std::ostringstream os;
  os << "could not create the " << what << " of topic " << topic << " with profile '" << profile
     << "' (is it defined in " << participant.qos_file().string() << "?)";
  throw Error(ExitCode::kError, os.str());
}
}  // namespace detail

}  // namespace jointnet::dds
