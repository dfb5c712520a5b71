#pragma once
/// Thin Fast DDS helpers: a participant created only from the project's XML profile file, typed
/// writers and readers whose QoS come from named XML profiles, and the domain/profile lookup.
///
/// Threading: a Reader's DDS listener only copies samples into value types (a bounded queue) and
/// wakes a Notifier; the node's own thread takes them and does the work (docs/ARCHITECTURE.md, "DDS
/// rules": no control logic in listeners).
///
/// Lifetime: Writers and Readers keep a reference to their Participant and must be destroyed
/// before it (declare the Participant first).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "jointnet/dds/event_thread.hpp"
#include "jointnet/dds/impairment.hpp"
#include "jointnet/dds/security.hpp"
#include "jointnet/dds/teardown.hpp"
#include "jointnet/dds/topics.hpp"
#include "jointnet/error.hpp"

namespace jointnet::dds {

/// CLOCK_MONOTONIC in ns (the clock of every jointnet timestamp).
std::int64_t monotonic_ns() noexcept;

/// The QoS profile file to load. Order: `explicit_path` if not empty, else $JOINTNET_QOS_FILE if
/// set and not empty, else share/jointnet/qos/jointnet_qos.xml of the running executable's
/// installation or build tree (jointnet/paths.hpp).
/// Throws jointnet::Error naming the path (and where it came from) if it does not exist.
std::filesystem::path find_qos_file(const std::string& explicit_path = {});

/// The highest DDS domain id jointnet accepts. The RTPS port mapping allows 232, but every
/// participant of the project's profiles probes 64 initial peers (maxInitialPeersRange), whose
/// unicast ports 7400 + 250 d + 11 + 2 id exceed 65535 on domain 232 for ids above 62, and Fast
/// DDS 2.9 then calls exit(EXIT_FAILURE) (NetworkFactory.cpp) at the participant's creation.
inline constexpr int kMaxDomainId = 231;

/// The DDS domain id: `cli_domain` if given, else $JOINTNET_DOMAIN if set, else 0.
/// Throws ConfigError if the value is not an integer in [0, kMaxDomainId], naming where it came
/// from.
int resolve_domain(std::optional<int> cli_domain);

/// Name of the default participant profile in deploy/qos/jointnet_qos.xml (localhost only).
inline constexpr const char* kDefaultParticipantProfile = "jointnet_default";

/// What a Participant is made of.
struct ParticipantOptions {
  ParticipantOptions() = default;
  /// The common case, `{name, domain, qos_file, profile}`: no QoS variant, no impairment.
  ParticipantOptions(std::string name_, int domain_, std::string qos_file_ = {},
                     std::string profile_ = kDefaultParticipantProfile)
      : name(std::move(name_)),
        domain(domain_),
        qos_file(std::move(qos_file_)),
        profile(std::move(profile_)) {}

  std::string name =
      "jointnet";        ///< participant name as seen in discovery (e.g. "jointnet-agent-1")
  int domain = 0;        ///< DDS domain id (see resolve_domain)
  std::string qos_file;  ///< profile file; empty: find_qos_file()
  std::string profile = kDefaultParticipantProfile;  ///< participant profile name in the file
  /// If not empty: the participant profile to use when the file does not define `profile` (e.g.
  /// the designer node prefers jointnet_coordinator and falls back to jointnet_default). Empty:
  /// an undefined `profile` is an error.
  std::string fallback_profile;
  /// Loop QoS variant of the per-tick state/command endpoints (deploy/qos/jointnet_qos.xml, "Loop
  /// variants"): empty or "reliable": the state_*/command_* profiles (the default behaviour); V:
  /// loop_writer.V / loop_reader.V. A node gets it from --qos-variant (node::NodeOptions), never
  /// from the environment.
  std::string qos_variant;
  /// Delay/jitter/loss injected into this participant's Readers (impairment.hpp); off by default.
  ImpairmentSpec impairment;
  /// DDS-Security (security.hpp): the identity's files; empty (the default): security off. When
  /// set, the security properties are added to the profile's QoS.
  SecurityFiles security;
  /// Called from a DDS thread for every remote participant discovered (alive = true; also on a
  /// QoS change) or gone (alive = false), with its GUID (text) and name; from the participant's
  /// creation on, so none is missed. Must only copy and return (no logic in DDS listeners).
  using ParticipantEvent =
      std::function<void(const std::string& guid, const std::string& name, bool alive)>;
  ParticipantEvent on_participant;
  /// Lower Fast DDS's event thread of this participant to nice 19 (event_thread.hpp; not under a
  /// real-time policy); false (the default): leave it as Fast DDS starts it.
  bool lower_event_thread = false;
};

/// The loop QoS variant as the Participant uses it: `variant`, with "reliable" (the default
/// profiles' reliability) returned as "". No validation here (the Participant checks that the XML
/// defines the variant's profiles).
std::string resolve_qos_variant(const std::string& variant = {});

/// True for the per-tick loop topics (state and command, and topics derived from their traits),
/// whose endpoint profiles a QoS variant replaces.
template <class Traits>
inline constexpr bool kLoopTopic =
    std::is_base_of_v<StateTopic, Traits> || std::is_base_of_v<CommandTopic, Traits>;

/// The types keyed by joint id that travel on each joint's own topic (jointnet/j<i>/...): state,
/// command, gains, reference and agent status. Registered without their key (one DDS instance per
/// reader): the topic already names the joint, and with the key a peer writing forged joint ids
/// on a joint's topic made a reader instance per id until Fast DDS's default limit of 10 instances
/// per reader was full, after which the real joint's samples were refused for as long as the peer
/// lived (issue 12). Unkeyed, a forged sample arrives like any other and the node refuses and
/// counts it. The cost: one instance means one deadline, which a forger's samples also meet (the
/// plant's drive watchdog, fed only by accepted commands, is not affected). Every participant
/// registers them so, so all sides agree on the topic kind (NO_KEY) and match.
template <class Traits>
inline constexpr bool kJointKeyedTopic =
    std::is_base_of_v<StateTopic, Traits> || std::is_base_of_v<CommandTopic, Traits> ||
    std::is_base_of_v<GainsTopic, Traits> || std::is_base_of_v<ReferenceTopic, Traits> ||
    std::is_base_of_v<StatusTopic, Traits>;

/// Wakes a node's loop thread. notify() is called from DDS listener threads; the loop waits for a
/// generation change with a deadline (so it can also do periodic work).
class Notifier {
 public:
  void notify() noexcept;
  /// The current generation (increments on every notify()).
  std::uint64_t generation() const noexcept;
  /// Blocks until generation() != seen or `deadline` passes; returns generation().
  std::uint64_t wait_until(std::uint64_t seen, std::chrono::steady_clock::time_point deadline);

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
};

/// Selects joint `joint_id`'s own topic (joint_topic_name<Traits>(joint_id), topics.hpp) for a
/// Writer or Reader instead of the shared topic Traits::kName.
struct JointTopic {
  std::uint16_t joint_id = 0;  ///< 1..n
};

/// One DomainParticipant created from an XML profile, with one Publisher and one Subscriber.
/// The QoS file is loaded with DomainParticipantFactory::load_XML_profiles_file; the participant's
/// QoS is the named profile's (get_participant_qos_from_profile), with only its name set from
/// `options.name` and, with options.security, the DDS-Security properties added to its property
/// list. Never built from a hand-made DomainParticipantQos.
class Participant {
 public:
  /// Throws jointnet::Error naming the file / profile / domain when the file does not load,
  /// the profile (and options.fallback_profile, if set) does not exist, or the participant cannot
  /// be created. profile() says which profile was used. With options.security: throws
  /// ConfigError naming --secure, the identity and the file when a security file is missing or
  /// refused (diagnose_security_files, checked before Fast DDS sees the files, or after it
  /// refused them).
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant& native() noexcept { return *participant_; }
  int domain() const noexcept { return domain_; }
  const std::filesystem::path& qos_file() const noexcept { return qos_file_; }
  const std::string& profile() const noexcept { return profile_; }
  /// The impairment every Reader of this participant applies to the topics it selects.
  const ImpairmentSpec& impairment() const noexcept { return impairment_; }
  /// The loop QoS variant in use ("" = the default state_*/command_* profiles).
  const std::string& qos_variant() const noexcept { return variant_; }
  /// This participant's lease duration (its profile's leaseDuration) in ns: a remote
  /// participant that hears nothing from it for that long drops it; 0: infinite.
  std::int64_t lease_ns() const noexcept { return lease_ns_; }
  /// What was done to Fast DDS's event thread of this participant (options.lower_event_thread).
  const EventThreadReport& event_thread() const noexcept { return event_thread_; }
  /// CLOCK_MONOTONIC ns at which this participant first discovered (SPDP, before any endpoint
  /// matching) a remote participant named `name` (its ParticipantOptions::name); 0: not yet.
  /// Recorded by a participant listener that only stores the time; for discovery measurements.
  std::int64_t discovered_ns(const std::string& name) const;
  /// CLOCK_MONOTONIC ns at which this participant first discovered (SEDP) a remote writer
  /// (`writer`) or reader of topic `topic`, of any participant; 0: not yet.
  std::int64_t remote_endpoint_ns(const std::string& topic, bool writer) const;
  /// Waits until a remote writer of `writer_topic` and a remote reader of `reader_topic` were
  /// discovered (either name empty: not waited for); false if `deadline` passed first.
  bool wait_for_remote_endpoints(const std::string& writer_topic, const std::string& reader_topic,
                                 std::chrono::steady_clock::time_point deadline) const;

  /// The endpoint profile a Writer (writer = true) or Reader of `Traits` is created with when
  /// asked for `requested`: with a QoS variant V set, a loop topic's (kLoopTopic) default profile
  /// (Traits::kWriterProfile / kReaderProfile) becomes loop_writer.V / loop_reader.V; any other
  /// topic or explicitly chosen profile is returned unchanged.
  template <class Traits>
  std::string endpoint_profile(const std::string& requested, bool writer) const {
    if constexpr (kLoopTopic<Traits>) {
      const char* base = writer ? Traits::kWriterProfile : Traits::kReaderProfile;
      if (!variant_.empty() && requested == base)
        return std::string(writer ? "loop_writer." : "loop_reader.") + variant_;
    }
    return requested;
  }

  /// The topic `name` of type `Traits` (created, and the type registered, on first use; default:
  /// the shared topic Traits::kName). Used by Writer/Reader.
  template <class Traits>
  eprosima::fastdds::dds::Topic* topic(const std::string& name = Traits::kName) {
    return topic_impl(
        name,
        [] {
          return static_cast<eprosima::fastdds::dds::TopicDataType*>(new typename Traits::PubSub());
        },
        kJointKeyedTopic<Traits> || (kLoopTopic<Traits> && loop_unkeyed_));
  }
  eprosima::fastdds::dds::Publisher* publisher() noexcept { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() noexcept { return subscriber_; }

 private:
  /// `unkeyed`: register the type without its key (kJointKeyedTopic, loop_unkeyed_).
  eprosima::fastdds::dds::Topic* topic_impl(const std::string& name,
                                            eprosima::fastdds::dds::TopicDataType* (*make)(),
                                            bool unkeyed = false);
  class DiscoveryListener;
  std::unique_ptr<DiscoveryListener> discovery_;  // outlives participant_ (deleted first)
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::map<std::string, eprosima::fastdds::dds::TypeSupport> types_;  // by type name
  std::mutex mutex_;
  int domain_ = 0;
  std::filesystem::path qos_file_;
  std::string profile_;
  std::string variant_;
  std::int64_t lease_ns_ = 0;
  EventThreadReport event_thread_;
  /// The variant's loop profiles use data sharing: Fast DDS 2.9 refuses data sharing for keyed
  /// types ("Data sharing cannot be used with keyed data types"), so the loop types (state,
  /// command) are registered without their key. Each per-joint topic carries one joint, so the
  /// key held no information there; every participant of the run uses the same variant, so all
  /// sides agree on the topic kind (NO_KEY) and match.
  bool loop_unkeyed_ = false;
  ImpairmentSpec impairment_;
};

namespace detail {
/// Waits on a matched count with a deadline; remembers when the first match came.
class MatchCounter {
 public:
  void set(int count) {
    {
      std::lock_guard lock(mutex_);
      count_ = count;
      if (count > 0 && first_ns_ == 0) first_ns_ = monotonic_ns();
    }
    cv_.notify_all();
  }
  int get() const {
    std::lock_guard lock(mutex_);
    return count_;
  }
  /// CLOCK_MONOTONIC ns of the first match (0: never matched).
  std::int64_t first_ns() const {
    std::lock_guard lock(mutex_);
    return first_ns_;
  }
  bool wait_for_at_least(int n, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return count_ >= n; });
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  int count_ = 0;
  std::int64_t first_ns_ = 0;
};
[[noreturn]] void throw_entity_error(const char* what, const std::string& topic,
                                     const std::string& profile, const Participant& participant);
}  // namespace detail

/// A typed DataWriter of topic `Traits` (jointnet/dds/topics.hpp), QoS from an XML profile.
template <class Traits>
class Writer {
 public:
  using Value = typename Traits::Value;
  /// Throws jointnet::Error (naming topic, profile and file) if the writer cannot be created.
  /// On the shared topic Traits::kName.
  explicit Writer(Participant& participant, const std::string& profile = Traits::kWriterProfile)
      : Writer(participant, std::string(Traits::kName), profile) {}
  /// On joint `joint.joint_id`'s own topic joint_topic_name<Traits>(joint_id).
  Writer(Participant& participant, JointTopic joint,
         const std::string& profile = Traits::kWriterProfile)
      : Writer(participant, joint_topic_name<Traits>(joint.joint_id), profile) {}
  /// On the topic `topic_name` (of type Traits).
  Writer(Participant& participant, const std::string& topic_name, const std::string& profile)
      : participant_(participant), topic_name_(topic_name) {
    const std::string chosen = participant.endpoint_profile<Traits>(profile, true);
    writer_ = participant.publisher()->create_datawriter_with_profile(
        participant.topic<Traits>(topic_name), chosen, &listener_,
        eprosima::fastdds::dds::StatusMask::publication_matched());
    if (writer_ == nullptr)
      detail::throw_entity_error("data writer", topic_name, chosen, participant);
  }
  ~Writer() {
    TeardownGuard guard;
    participant_.publisher()->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Converts and writes one sample. Returns false if DDS refused it.
  bool write(const Value& value) {
    to_msg(value, msg_);
    return writer_->write(&msg_);
  }
  /// Number of matched readers.
  int matched() const { return listener_.matched.get(); }
  /// CLOCK_MONOTONIC ns at which the first reader matched (0: none yet).
  std::int64_t first_matched_ns() const { return listener_.matched.first_ns(); }
  /// Waits until at least `n` readers are matched; false on timeout.
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) {
    return listener_.matched.wait_for_at_least(n, timeout);
  }
  /// Waits until every matched reader acknowledged every sample written so far (RELIABLE
  /// writers; a BEST_EFFORT writer returns true at once). False on timeout. Blocks the caller.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    const auto s = std::chrono::duration_cast<std::chrono::seconds>(timeout);
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout - s);
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
               static_cast<std::int32_t>(s.count()), static_cast<std::uint32_t>(ns.count()))) ==
           ReturnCode_t::RETCODE_OK;
  }
  /// The DDS topic name this writer publishes on.
  const std::string& topic_name() const noexcept { return topic_name_; }
  eprosima::fastdds::dds::DataWriter& native() noexcept { return *writer_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataWriterListener {
    void on_publication_matched(
        eprosima::fastdds::dds::DataWriter*,
        const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
      matched.set(s.current_count);
    }
    detail::MatchCounter matched;
  };
  Participant& participant_;
  std::string topic_name_;
  Listener listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  typename Traits::Msg msg_;
};

/// A sample as the node's thread receives it: the value and when the listener took it.
template <class Value>
struct Received {
  Value value;
  std::int64_t receive_ns = 0;  ///< CLOCK_MONOTONIC ns when the DDS listener took the sample
};

/// What a Reader's DDS listener saw of the health of its writers (counted in the listener,
/// read by the node's thread with atomic loads: no lock, no allocation).
struct ReaderHealth {
  /// DDS requested-deadline misses so far (the profile's deadline passed without a sample; Fast
  /// DDS counts one per deadline period while the writer stays silent). 0 without a deadline.
  /// On a joint's own topic, of that joint's instance only (not of a forged joint id's).
  std::uint64_t deadline_misses = 0;
  std::int64_t last_deadline_miss_ns = 0;  ///< CLOCK_MONOTONIC ns of the last miss (0: none)
  /// Matched writers lost (unmatched: their participant's lease expired or they were deleted).
  std::uint64_t writers_lost = 0;
  std::int64_t last_writer_lost_ns = 0;  ///< CLOCK_MONOTONIC ns of the last loss (0: none)
  /// Writers whose DDS liveliness was lost (on_liveliness_changed, alive count going down).
  std::uint64_t liveliness_lost = 0;
  int alive_writers = 0;  ///< alive writers as of the last liveliness change
};

/// What a ReaderHook decided about one sample.
enum class Delivery : std::uint8_t {
  kQueueAndWake,  ///< queue it and wake the reader's notifiers (what a Reader without a hook does)
  kConsumed       ///< the hook handled it: not queued, no wake-up
};

/// Sees each valid sample of a Reader in the thread that delivers it (the receiving
/// participant's transport thread, the impairment line's thread, or, between two participants of
/// one process, the writing thread), before it is queued, and decides its Delivery. It lets a
/// node take a thread hand-off off its critical path (issue 14): the agent computes and writes
/// its command in the hook. It must be thread-safe against the node's own thread and must not
/// block on anything the delivering thread serves; it may be called concurrently for different
/// readers.
template <class Value>
class ReaderHook {
 public:
  virtual Delivery on_sample(Received<Value>& sample) noexcept = 0;

 protected:
  ~ReaderHook() = default;
};

/// A typed DataReader of topic `Traits` (the shared topic, or one joint's own topic), QoS from an
/// XML profile. Its listener copies each valid sample into a bounded queue of `capacity`
/// (preallocated; when full the oldest is dropped and counted) and notifies `notifier`, unless a
/// ReaderHook (set_hook) decides otherwise.
template <class Traits>
class Reader {
 public:
  using Value = typename Traits::Value;
  /// Throws jointnet::Error (naming topic, profile and file) if the reader cannot be created.
  /// On the shared topic Traits::kName.
  explicit Reader(Participant& participant, Notifier* notifier = nullptr,
                  const std::string& profile = Traits::kReaderProfile, std::size_t capacity = 64)
      : Reader(participant, std::string(Traits::kName), notifier, profile, capacity) {}
  /// On joint `joint.joint_id`'s own topic joint_topic_name<Traits>(joint_id).
  Reader(Participant& participant, JointTopic joint, Notifier* notifier = nullptr,
         const std::string& profile = Traits::kReaderProfile, std::size_t capacity = 64)
      : Reader(participant, joint_topic_name<Traits>(joint.joint_id), notifier, profile, capacity,
               joint.joint_id) {}
  /// On the topic `topic_name` (of type Traits). With `own_joint` > 0 (a joint's own topic),
  /// only that joint's instance counts for the deadline (ReaderHealth::deadline_misses).
  Reader(Participant& participant, const std::string& topic_name, Notifier* notifier,
         const std::string& profile, std::size_t capacity, std::uint16_t own_joint = 0)
      : participant_(participant),
        topic_name_(topic_name),
        own_joint_(own_joint),
        listener_(*this),
        notifier_(notifier),
        queue_(capacity == 0 ? 1 : capacity) {
    if (participant.impairment().applies_to(topic_name))  // else: no line, no thread, no cost
      impair_ = std::make_unique<DelayLine<Value>>(
          participant.impairment(), topic_name,
          [this](Value&& v, std::int64_t release_ns) { push(std::move(v), release_ns); });
    const std::string chosen = participant.endpoint_profile<Traits>(profile, false);
    reader_ = participant.subscriber()->create_datareader_with_profile(
        participant.topic<Traits>(topic_name), chosen, &listener_,
        eprosima::fastdds::dds::StatusMask::data_available()
            << eprosima::fastdds::dds::StatusMask::subscription_matched()
            << eprosima::fastdds::dds::StatusMask::requested_deadline_missed()
            << eprosima::fastdds::dds::StatusMask::liveliness_changed());
    if (reader_ == nullptr)
      detail::throw_entity_error("data reader", topic_name, chosen, participant);
  }
  ~Reader() {
    TeardownGuard guard;
    participant_.subscriber()->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes the oldest queued sample into `out`; false if none. Thread-safe.
  bool take(Received<Value>& out) {
    std::lock_guard lock(mutex_);
    if (size_ == 0) return false;
    out = std::move(queue_[head_]);
    head_ = (head_ + 1) % queue_.size();
    --size_;
    return true;
  }
  /// Waits until a sample is queued (or `timeout`), then takes it. For tools and tests.
  bool take_wait(Received<Value>& out, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const std::uint64_t seen = own_.generation();
      if (take(out)) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      own_.wait_until(seen, deadline);
    }
  }
  /// From now on every sample goes through `hook` first (nullptr: none). Samples queued before
  /// stay queued. The hook must outlive the reader or be unset before it goes.
  void set_hook(ReaderHook<Value>* hook) noexcept { hook_.store(hook, std::memory_order_release); }
  /// Samples dropped because the queue was full.
  std::uint64_t overflows() const noexcept { return overflows_.load(); }
  /// True if this reader's samples pass through an impairment DelayLine (impairment.hpp).
  bool impaired() const noexcept { return impair_ != nullptr; }
  /// The impairment counters (all zero when not impaired).
  ImpairmentCounts impairment_counts() const noexcept {
    return impair_ ? impair_->counts() : ImpairmentCounts{};
  }
  /// Number of matched writers.
  int matched() const { return listener_.matched.get(); }
  /// CLOCK_MONOTONIC ns at which the first writer matched (0: none yet).
  std::int64_t first_matched_ns() const { return listener_.matched.first_ns(); }
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) {
    return listener_.matched.wait_for_at_least(n, timeout);
  }
  /// Deadline misses, lost writers and liveliness as the listener counted them. Real-time safe
  /// (atomic loads). The notifier is woken on each of these events too.
  ReaderHealth health() const noexcept {
    ReaderHealth h;
    h.deadline_misses = listener_.deadline_misses.load(std::memory_order_relaxed);
    h.last_deadline_miss_ns = listener_.last_deadline_miss_ns.load(std::memory_order_relaxed);
    h.writers_lost = listener_.writers_lost.load(std::memory_order_relaxed);
    h.last_writer_lost_ns = listener_.last_writer_lost_ns.load(std::memory_order_relaxed);
    h.liveliness_lost = listener_.liveliness_lost.load(std::memory_order_relaxed);
    h.alive_writers = listener_.alive_writers.load(std::memory_order_relaxed);
    return h;
  }
  /// The DDS topic name this reader subscribes to.
  const std::string& topic_name() const noexcept { return topic_name_; }
  eprosima::fastdds::dds::DataReader& native() noexcept { return *reader_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    explicit Listener(Reader& r) : owner(r) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        if constexpr (requires { msg.joint_id(); }) {
          if (owner.own_joint_ != 0 && !own_known.load(std::memory_order_relaxed) &&
              msg.joint_id() == owner.own_joint_) {
            own_instance = info.instance_handle;  // written once, before own_known
            own_known.store(true, std::memory_order_release);
          }
        }
        if (owner.impair_)
          owner.impair_->submit(from_msg(msg), monotonic_ns());
        else
          owner.push(from_msg(msg), monotonic_ns());
      }
    }
    void on_subscription_matched(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
      matched.set(s.current_count);
      if (s.current_count_change < 0) {
        writers_lost.fetch_add(static_cast<std::uint64_t>(-s.current_count_change));
        last_writer_lost_ns.store(monotonic_ns());
        owner.wake();
      }
    }
    // Counted only; the node's thread decides what a miss or a lost writer means. On a joint's
    // own topic, a sample with another key (a forged or misrouted joint id, which the node
    // refuses and counts) makes a DDS instance of its own, and Fast DDS reports that instance's
    // deadline as missed every period for as long as the reader lives: one sample from a
    // hostile peer would make the node see a silent peer 200 times a second (a wake-up, a
    // status) forever. Only the own joint's instance counts.
    void on_requested_deadline_missed(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) override {
      if (owner.own_joint_ != 0 &&
          !(own_known.load(std::memory_order_acquire) && s.last_instance_handle == own_instance))
        return;
      deadline_misses.fetch_add(1);
      last_deadline_miss_ns.store(monotonic_ns());
      owner.wake();
    }
    void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::LivelinessChangedStatus& s) override {
      alive_writers.store(s.alive_count);
      if (s.alive_count_change < 0) {
        liveliness_lost.fetch_add(static_cast<std::uint64_t>(-s.alive_count_change));
        owner.wake();
      }
    }
    Reader& owner;
    typename Traits::Msg msg;
    detail::MatchCounter matched;
    std::atomic<std::uint64_t> deadline_misses{0}, writers_lost{0}, liveliness_lost{0};
    std::atomic<std::int64_t> last_deadline_miss_ns{0}, last_writer_lost_ns{0};
    std::atomic<int> alive_writers{0};
    // The own joint's DDS instance, learnt from its first sample (own_joint_ > 0 only).
    eprosima::fastdds::dds::InstanceHandle_t own_instance;
    std::atomic<bool> own_known{false};
  };

  /// Wakes whoever waits on this reader (its own notifier and the node's).
  void wake() noexcept {
    own_.notify();
    if (notifier_ != nullptr) notifier_->notify();
  }

  void push(Value&& value, std::int64_t receive_ns) {
    if (ReaderHook<Value>* hook = hook_.load(std::memory_order_acquire); hook != nullptr) {
      Received<Value> sample{std::move(value), receive_ns};
      if (hook->on_sample(sample) == Delivery::kConsumed) return;
      value = std::move(sample.value);
    }
    {
      std::lock_guard lock(mutex_);
      if (size_ == queue_.size()) {  // full: drop the oldest
        head_ = (head_ + 1) % queue_.size();
        --size_;
        overflows_.fetch_add(1);
      }
      Received<Value>& slot = queue_[(head_ + size_) % queue_.size()];
      slot.value = std::move(value);
      slot.receive_ns = receive_ns;
      ++size_;
    }
    wake();
  }

  Participant& participant_;
  std::string topic_name_;
  std::uint16_t own_joint_;  // 1..n on a joint's own topic, 0 on a shared one
  Listener listener_;
  Notifier* notifier_;
  Notifier own_;
  std::mutex mutex_;
  std::vector<Received<Value>> queue_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::atomic<std::uint64_t> overflows_{0};
  std::atomic<ReaderHook<Value>*> hook_{nullptr};
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  // Last: destroyed (its timer thread joined) first, while the queue it pushes into still exists;
  // ~Reader deletes the DDS reader before that, so no listener submits during destruction.
  std::unique_ptr<DelayLine<Value>> impair_;
};

/// What JointWriters and JointReaders share: one endpoint per joint 1..n (index joint − 1).
template <class Endpoint>
class JointEndpoints {
 public:
  int joints() const noexcept { return static_cast<int>(endpoints_.size()); }
  /// Joint `joint_id`'s endpoint (1..n; throws std::out_of_range otherwise).
  Endpoint& at(std::uint16_t joint_id) { return *endpoints_.at(joint_id - 1u); }
  /// Matched remote endpoints summed over the joints.
  int matched() const {
    int sum = 0;
    for (const auto& e : endpoints_) sum += e->matched();
    return sum;
  }
  /// Number of joints whose endpoint has at least one match.
  int joints_matched() const {
    int count = 0;
    for (const auto& e : endpoints_) count += e->matched() > 0 ? 1 : 0;
    return count;
  }
  /// Waits until every joint's endpoint has at least one match; false on timeout.
  bool wait_for_every_joint(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (auto& e : endpoints_) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (!e->wait_for_matched(1, std::max(left, std::chrono::milliseconds(0)))) return false;
    }
    return true;
  }

 protected:
  /// Throws ConfigError naming `what` if n < 1.
  static void check_joints(const char* what, int n) {
    if (n < 1)
      throw ConfigError(std::string(what) + ": " + std::to_string(n) + " joints (expected >= 1)");
  }
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
};

/// One Writer per joint 1..n, each on its joint's own topic; write() routes a sample by its
/// joint_id. For the plant (states), the designer (gains) and the launcher (references).
template <class Traits>
class JointWriters : public JointEndpoints<Writer<Traits>> {
 public:
  using Value = typename Traits::Value;
  /// Throws ConfigError if n < 1, jointnet::Error as Writer does.
  JointWriters(Participant& participant, int n,
               const std::string& profile = Traits::kWriterProfile) {
    this->check_joints("JointWriters", n);
    for (int i = 1; i <= n; ++i)
      this->endpoints_.push_back(std::make_unique<Writer<Traits>>(
          participant, JointTopic{static_cast<std::uint16_t>(i)}, profile));
  }
  /// Writes `value` on joint value.joint_id's topic; false if that joint is not 1..n or DDS
  /// refused the sample.
  bool write(const Value& value) {
    if (value.joint_id < 1 || value.joint_id > this->endpoints_.size()) return false;
    return this->endpoints_[value.joint_id - 1u]->write(value);
  }
};

/// One Reader per joint 1..n, each on its joint's own topic, all waking the same Notifier. For
/// the plant (commands, status) and the designer (status).
template <class Traits>
class JointReaders : public JointEndpoints<Reader<Traits>> {
 public:
  using Value = typename Traits::Value;
  /// Throws ConfigError if n < 1, jointnet::Error as Reader does.
  JointReaders(Participant& participant, int n, Notifier* notifier = nullptr,
               const std::string& profile = Traits::kReaderProfile, std::size_t capacity = 64) {
    this->check_joints("JointReaders", n);
    for (int i = 1; i <= n; ++i)
      this->endpoints_.push_back(std::make_unique<Reader<Traits>>(
          participant, JointTopic{static_cast<std::uint16_t>(i)}, notifier, profile, capacity));
  }
  /// Takes one queued sample of any joint's topic (round robin over the joints); `topic_joint`
  /// (if not null) is the joint whose topic it came from, which a well-behaved writer makes
  /// equal to value.joint_id. False if no joint has a sample queued.
  bool take(Received<Value>& out, std::uint16_t* topic_joint = nullptr) {
    const std::size_t n = this->endpoints_.size();
    for (std::size_t step = 0; step < n; ++step) {
      const std::size_t i = (next_ + step) % n;
      if (this->endpoints_[i]->take(out)) {
        next_ = (i + 1) % n;
        if (topic_joint != nullptr) *topic_joint = static_cast<std::uint16_t>(i + 1);
        return true;
      }
    }
    return false;
  }
  /// Joint `joint_id`'s reader health (1..n; throws std::out_of_range otherwise).
  ReaderHealth health(std::uint16_t joint_id) const {
    return this->endpoints_.at(joint_id - 1u)->health();
  }
  /// Samples dropped because a joint's queue was full, summed.
  std::uint64_t overflows() const noexcept {
    std::uint64_t sum = 0;
    for (const auto& r : this->endpoints_) sum += r->overflows();
    return sum;
  }

 private:
  std::size_t next_ = 0;
};

}  // namespace jointnet::dds
